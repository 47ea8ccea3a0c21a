"""Stale and missing data (realtime mode): zero effort, nothing published, once-logged transitions.

- tracker: no fresh state/v_d pair for ``max_input_age`` -> zero effort
  (flagged ``stale_input`` in the diagnostics), a pair older than that is
  not used; each stale period is logged once and counted (``stale_events``);
- stabilizer: a state older than ``max_state_age`` gives no v_d at all;
- plant: no command for ``command_timeout`` -> zero effort is applied;
- in lockstep (stamps are simulated time) the age checks are off.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from nh_adaptive_tracker.tracker_node import TrackerNode
from nh_kinematic_stabilizer.stabilizer_node import StabilizerNode
from nh_kinematics.ros_messages import stamp_ns
from nh_plant.plant_node import PlantNode
from reliability_helpers import FakeRobot, Float64MultiArray, InProcess

X0 = [1.0, 1.0, 0.5]
MAX_AGE = 0.1
SLACK = 0.06  # scheduling of this single-threaded test process on a loaded machine


def _feed_pairs(g: InProcess, fake: FakeRobot, seconds: float) -> float:
    """Fresh state + v_d pairs at ~200 Hz; returns the wall time of the last one."""
    end = time.monotonic() + seconds
    last = time.time()
    while time.monotonic() < end:
        stamp = time.time_ns()
        fake.send_state(X0, [0.0, 0.0], stamp)
        fake.send_vd([0.2, 0.0], stamp)
        last = time.time()
        g.spin_for(0.005)
    return last


def _zero(data) -> bool:
    return all(a == 0.0 for a in data)


def test_tracker_zero_effort_when_inputs_stop(domain_id: int, capfd) -> None:
    params = ["system:=two_wheel", "mode:=realtime", f"max_input_age:={MAX_AGE}",
              "stale_check_rate:=100.0"]
    with InProcess(domain_id, params) as g:
        fake = g.add(FakeRobot("two_wheel"))
        trk = g.add(TrackerNode())
        assert g.spin_until(lambda: trk.effort_pub.get_subscription_count() >= 1
                            and fake.js_pub.get_subscription_count() >= 1
                            and fake.vd_pub.get_subscription_count() >= 1, 10)
        for period in (1, 2):
            last = _feed_pairs(g, fake, 0.3)
            g.spin_for(0.01)
            assert fake.commands and not _zero(fake.commands[-1].msg.data), "no tracking"
            n = len(fake.commands)
            assert g.spin_until(lambda n=n: any(_zero(r.msg.data) for r in fake.commands[n:]),
                                2), "no zero effort after the inputs stopped"
            first_zero = next(r for r in fake.commands[n:] if _zero(r.msg.data))
            delay = first_zero.wall - last
            assert delay <= MAX_AGE + 1.0 / 100 + SLACK, f"zero effort only after {delay:.3f} s"
            assert delay >= MAX_AGE * 0.9, f"zero effort too early ({delay:.3f} s)"
            g.spin_for(0.3)  # stays stale: zero effort again and again, one event
            later = fake.commands[fake.commands.index(first_zero):]
            assert len(later) >= 10 and all(_zero(r.msg.data) for r in later)
            assert trk.stale_events == period
            assert any(r.msg.stale_input for r in fake.diagnostics)
        # A pair that is already too old when it arrives (newer than the last used
        # one, but stamped 0.3 s ago) is not used.
        calls = trk.old_pairs
        old = trk.sampled.last_stamp + 1000
        assert time.time_ns() - old > 2 * MAX_AGE * 1e9
        fake.send_state(X0, [0.0, 0.0], old)
        fake.send_vd([0.2, 0.0], old)
        assert g.spin_until(lambda: trk.old_pairs == calls + 1, 2)
        g.spin_for(0.05)
        assert _zero(fake.commands[-1].msg.data)
    err = capfd.readouterr().err
    assert err.count("publishing zero effort (stale event") == 2  # once per stale period
    assert err.count("fresh state and desired velocity again") == 1


def test_stabilizer_publishes_nothing_from_stale_state(domain_id: int, capfd) -> None:
    params = ["system:=two_wheel", "mode:=realtime", f"max_state_age:={MAX_AGE}"]
    with InProcess(domain_id, params) as g:
        fake = g.add(FakeRobot("two_wheel"))
        stab = g.add(StabilizerNode())
        assert g.spin_until(lambda: stab.pub.get_subscription_count() >= 1
                            and fake.js_pub.get_subscription_count() >= 1, 10)
        fresh = fake.send_state(X0, [0.0, 0.0])
        assert g.spin_until(lambda: fake.v_d_for(fresh), 5)
        # States newer than the last one but stamped 0.3 s ago (a backlog, a slow link).
        g.spin_for(0.3)
        olds = [fake.send_state(X0, [0.0, 0.0], fresh + k * 1_000_000) for k in (1, 2, 3)]
        assert g.spin_until(lambda: stab.stale == 3, 5)
        g.spin_for(0.05)
        assert not any(fake.v_d_for(s) for s in olds), "v_d published from a stale state"
        assert stab.stale_events == 1
        fresh = fake.send_state(X0, [0.0, 0.0])
        assert g.spin_until(lambda: fake.v_d_for(fresh), 5), "no v_d once state is fresh again"
        g.spin_for(0.3)
        fake.send_state(X0, [0.0, 0.0], fresh + 1_000_000)
        assert g.spin_until(lambda: stab.stale_events == 2, 5)
    err = capfd.readouterr().err
    assert err.count("publishing nothing until fresh state arrives") == 2
    assert err.count("fresh state again") == 1


def _publish_commands(g: InProcess, fake: FakeRobot, seconds: float) -> tuple[float, int, float]:
    """Effort commands [5, 5] every ~10 ms for ``seconds``: (wall time of the last one,
    how many, the longest wall gap between two of them)."""
    end = time.monotonic() + seconds
    count, longest, previous = 0, 0.0, None
    while time.monotonic() < end:
        fake.cmd_pub.publish(Float64MultiArray(data=[5.0, 5.0]))
        last = time.time()
        count += 1
        if previous is not None:
            longest = max(longest, last - previous)
        previous = last
        g.spin_for(0.01)
    return last, count, longest


def _states_around(fake: FakeRobot, wall: float, n: int = 6) -> str:
    """The last ``n`` states as (stamp - wall in ms, effort): what a failure saw."""
    return ", ".join(f"({(stamp_ns(r.msg.header.stamp) / 1e9 - wall) * 1e3:+.1f} ms, "
                     f"{list(r.msg.effort)})" for r in fake.states[-n:])


def test_plant_applies_zero_effort_when_commands_stop(domain_id: int, capfd) -> None:
    timeout = 0.1
    params = ["system:=two_wheel", "mode:=realtime", "expected_subscribers:=0",
              "startup_delay:=0.0", "t_final:=0.0", f"command_timeout:={timeout}"]
    with InProcess(domain_id, params) as g:
        fake = g.add(FakeRobot("two_wheel"))
        plant = g.add(PlantNode())
        assert g.spin_until(lambda: plant.started and fake.cmd_pub.get_subscription_count() >= 1
                            and fake.states, 10)
        for _period in (1, 2):
            # A burst of commands every ~10 ms; where the machine held this process longer
            # than the timeout between two of them, the plant rightly timed out inside the
            # burst: the premise of the check below failed, so the burst is sent again.
            for _attempt in range(5):
                received, timeouts = plant.commands_received, plant.timeouts
                last, count, longest = _publish_commands(g, fake, 0.3)
                if longest < 0.8 * timeout:
                    break
            else:
                pytest.fail(f"5 bursts of commands each stalled > {0.8 * timeout} s (last: "
                            f"{longest * 1e3:.1f} ms): the machine is too loaded to test")
            # Event, not a fixed wait: the first state the plant stamps after the last
            # command (well inside the timeout) must carry that command.
            assert g.spin_until(lambda last=last: stamp_ns(fake.states[-1].msg.header.stamp) / 1e9
                                > last, 5), "no state after the last command"
            after = next(r for r in fake.states
                         if stamp_ns(r.msg.header.stamp) / 1e9 > last)
            assert list(after.msg.effort) == [5.0, 5.0], (
                f"command not applied: {count} commands published (longest gap "
                f"{longest * 1e3:.1f} ms), {plant.commands_received - received} received, "
                f"{plant.timeouts - timeouts} timeouts, {plant.missed_deadlines} missed "
                f"deadlines; states (stamp - last command, effort): "
                f"{_states_around(fake, last)}")
            n = len(fake.states)
            assert g.spin_until(lambda n=n: any(_zero(r.msg.effort) for r in fake.states[n:]),
                                2), "plant kept applying the last command"
            first = next(r for r in fake.states[n:] if _zero(r.msg.effort))
            delay = stamp_ns(first.msg.header.stamp) / 1e9 - last
            assert delay <= timeout + 2 * plant.dt + SLACK, f"zero effort after {delay:.3f} s"
            g.spin_for(0.2)
            assert all(_zero(r.msg.effort) for r in fake.states[fake.states.index(first):])
            assert plant.timeouts == timeouts + 1
        summary = plant.summary()
        assert summary["command_timeouts"] == plant.timeouts >= 2
        assert summary["zero_effort_steps"] > 0
        # the silence between the bursts (a timeout, then 0.2 s) as the plant saw it
        assert summary["longest_command_gap_ms"] >= 1e3 * (timeout + 0.2), summary
        assert np.isfinite(summary["max_applied_effort"])
    err = capfd.readouterr().err
    # every timeout is logged once, and every one but the last was followed by commands
    assert err.count("applying zero effort (timeout") == plant.timeouts
    assert err.count("effort commands resumed") == plant.timeouts - 1


def test_age_checks_are_off_in_lockstep(domain_id: int) -> None:
    params = ["system:=two_wheel", "mode:=lockstep", "max_input_age:=0.1",
              "max_state_age:=0.1"]
    with InProcess(domain_id, params) as g:
        trk = g.add(TrackerNode())
        stab = g.add(StabilizerNode())
        assert not trk.check_age and not stab.check_age
        # No stale timer publishing unsolicited zero efforts (only the publisher watch's).
        assert [t for t in trk.timers if t is not trk.publisher_watch.timer] == []
