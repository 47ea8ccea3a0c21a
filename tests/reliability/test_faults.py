"""Faults with real processes: SIGKILL and restart of each node, time jumps, message loss.

Realtime mode, the shipped two_wheel params (command_timeout, max_input_age
and max_state_age 0.2 s). A monitor in this process records /joint_states
(the plant reports the efforts it applied), /desired_velocity (rho) and the
tracker's diagnostics (every command it publishes, zero ones included).

Criteria:
- safe while a node is down: every applied and commanded effort is finite
  and within effort_limit throughout; zero effort is applied (tracker or
  stabilizer killed) or commanded (plant killed) within the timeout plus
  ``SLACK`` of the kill;
- recovery, by events rather than a fixed wait (a restart takes 1.5-2.6 s on a loaded
  2-core machine, and rho is not monotone after it: the robot coasted while the node was
  down, so rho first rises, then falls fast, and may swing up again): once the restarted
  node is back in the loop (the plant applies a non-zero effort again), rho falls below
  ``RECOVERED_FRACTION`` of its peak since the restart and below its first value after
  the restart (plant restart: the robot starting over from x0), within
  ``RECOVERY_TIMEOUT``;
- a plant restart is a time jump for the controllers: both count it, and the
  tracker's adaptive elements restart from zero instead of carrying over.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable

import numpy as np
import pytest
from nh_adaptive_tracker.tracker_node import TrackerNode
from nh_bringup.graph_supervisor import run_graph
from nh_kinematic_stabilizer.stabilizer_node import StabilizerNode
from nh_kinematics.ros_messages import stamp_ns
from reliability_helpers import FakeRobot, InProcess, monitored_graph, shipped_graph_run

PRE, DOWN = 3.0, 1.0
TIMEOUT = 0.2  # command_timeout = max_input_age = max_state_age in the shipped YAMLs
SLACK = 0.15  # detection runs at 50-100 Hz on a shared, loaded 2-core machine
LIMIT = 1000.0
# The nominal loop's rho falls 40-70 % in any 5 s (the in-process simulator, shipped
# two_wheel params); after a restart it fell from its peak to 0.08-0.2 of it within
# 2.5 s of the node being back (8 runs beside a CPU hog).
RECOVERED_FRACTION = 0.5
BACK_TIMEOUT = RECOVERY_TIMEOUT = 30.0  # bounds for a stall, not expected durations


def _zero(values) -> bool:
    return all(a == 0.0 for a in values)


def _rho_series(mon: FakeRobot) -> tuple[np.ndarray, np.ndarray]:
    pts = [(r.wall, r.msg.rho) for r in mon.v_d if r.msg.status == 0]
    arr = np.array(pts) if pts else np.zeros((0, 2))
    return arr[:, 0], arr[:, 1]


def _back_in_loop(mon: FakeRobot, since: float) -> float | None:
    """Wall time of the first state after ``since`` whose applied effort is not zero."""
    return next((r.wall for r in mon.states if r.wall > since and not _zero(r.msg.effort)),
                None)


def _recovery(mon: FakeRobot, t_restart: float, t_back: float | None) -> dict:
    """rho since the restart: its first value, its peak, the target (RECOVERED_FRACTION of
    the peak, and below the first value) and whether a sample after ``t_back`` reached it."""
    t, rho = _rho_series(mon)
    since = rho[t > t_restart]
    if not since.size or t_back is None:
        return {"recovered": False, "samples": int(since.size)}
    first, peak = float(since[0]), float(since.max())
    target = min(first, RECOVERED_FRACTION * peak)
    after = rho[t > t_back]
    return {"recovered": bool(after.size and after.min() <= target), "first": first,
            "peak": peak, "target": target, "lowest": float(after.min()) if after.size else None}


def _every(seconds: float, predicate: Callable[[], bool]) -> Callable[[], bool]:
    """``predicate`` asked at most every ``seconds`` (it scans every sample so far; asked
    between every two callbacks it would slow the monitor down)."""
    asked = [-math.inf]

    def ask() -> bool:
        now = time.monotonic()
        if now - asked[0] < seconds:
            return False
        asked[0] = now
        return predicate()

    return ask


def _rho_marks(mon: FakeRobot, t0: float) -> str:
    """rho every 0.5 s from ``t0`` (what a failure prints)."""
    t, rho = _rho_series(mon)
    marks = [rho[i] for i in np.searchsorted(t, t0 + np.arange(0.0, t[-1] - t0, 0.5))
             if i < rho.size] if t.size else []
    return " ".join(f"{m:.2f}" for m in marks)


def _check_efforts(mon: FakeRobot) -> None:
    applied = [list(r.msg.effort) for r in mon.states]
    commanded = [list(r.msg.effort) for r in mon.diagnostics]
    for name, series in (("applied", applied), ("commanded", commanded)):
        bad = [v for v in series if not all(math.isfinite(a) and abs(a) <= LIMIT for a in v)]
        assert not bad, f"{name} efforts not finite or beyond +-{LIMIT}: {bad[:3]}"
    assert applied and commanded


@pytest.mark.parametrize("victim", ["adaptive_tracker", "kinematic_stabilizer", "plant"])
def test_kill_and_restart(victim: str, domain_id: int, tmp_path) -> None:
    with monitored_graph(tmp_path, domain_id) as (graph, g, mon):
        g.spin_for(PRE)
        assert all(graph.alive().values()), graph.alive()
        n_states, n_diag = len(mon.states), len(mon.diagnostics)
        t_kill = time.time()
        graph.kill(victim)
        g.spin_for(DOWN)
        assert all(graph.alive().values()), f"a node died with {victim}: {graph.alive()}"
        t_restart = time.time()
        graph.start(victim)
        back = g.spin_until(_every(0.05, lambda: _back_in_loop(mon, t_restart) is not None),
                            BACK_TIMEOUT)
        t_back = _back_in_loop(mon, t_restart)
        g.spin_until(_every(0.05, lambda: _recovery(mon, t_restart, t_back)["recovered"]),
                     RECOVERY_TIMEOUT)
        g.spin_for(0.5)  # the graph goes on running after the recovery
        assert all(graph.alive().values()), graph.alive()
    assert back, (f"{victim} restarted: no non-zero effort applied within {BACK_TIMEOUT} s "
                  f"(rho every 0.5 s since the restart: {_rho_marks(mon, t_restart)})")
    _check_efforts(mon)

    # Safe while down.
    if victim == "plant":
        zeros = [r for r in mon.diagnostics[n_diag:] if r.msg.stale_input]
        assert zeros, "tracker never went stale with the plant dead"
        delay = zeros[0].wall - t_kill
        assert _zero(zeros[0].msg.effort)
        print(f"\n{victim} killed: zero effort commanded after {delay:.3f} s")
        assert delay <= TIMEOUT + SLACK, f"zero effort commanded {delay:.3f} s after the kill"
    else:
        down = [r for r in mon.states[n_states:] if stamp_ns(r.msg.header.stamp) / 1e9 > t_kill]
        first = next((r for r in down if _zero(r.msg.effort)), None)
        assert first is not None, "the plant kept applying non-zero effort"
        delay = stamp_ns(first.msg.header.stamp) / 1e9 - t_kill
        print(f"\n{victim} killed: zero effort applied after {delay:.3f} s")
        assert delay <= TIMEOUT + SLACK, f"zero effort applied {delay:.3f} s after the kill"
        later = [r for r in down if t_kill + TIMEOUT + SLACK
                 < stamp_ns(r.msg.header.stamp) / 1e9 < t_restart]
        assert later and all(_zero(r.msg.effort) for r in later), "non-zero effort while down"

    # Recovery: rho falling again once the restarted node is back.
    t, rho = _rho_series(mon)
    pre = rho[(t > t_kill - PRE + 1.0) & (t < t_kill)]
    rec = _recovery(mon, t_restart, t_back)
    print(f"rho: {pre[0]:.3f} -> {pre[-1]:.3f} before the kill; {victim} back in the loop "
          f"{t_back - t_restart:.2f} s after its restart; since the restart {rec}")
    assert rec["recovered"], (
        f"rho did not recover within {RECOVERY_TIMEOUT} s of {victim} being back ({rec}; "
        f"rho every 0.5 s since the restart: {_rho_marks(mon, t_restart)})")
    assert pre[-1] < pre[0], "no convergence before the fault either"
    summary = {n: graph.summary_of(n, "time_jumps") if n != "plant" else graph.summary_of(
        n, "max_applied_effort", "exit_code", "command_timeouts") for n in graph.children}
    if victim == "plant":
        # Restarted plant: stamps jump by > time_jump (1 s) -> controllers reset.
        assert summary["adaptive_tracker"]["time_jumps"] >= 1, summary["adaptive_tracker"]
        assert summary["kinematic_stabilizer"]["time_jumps"] >= 1
        assert "time jump in state stamps" in graph.log("adaptive_tracker")
        after = [r.msg for r in mon.diagnostics
                 if not r.msg.stale_input and r.wall > t_restart]
        assert after and after[0].f_norm == 0.0 and after[0].a_norm == 0.0, (
            "adaptive elements carried over the time jump")
        before = [r.msg for r in mon.diagnostics[:n_diag] if not r.msg.stale_input]
        assert before[-1].f_norm > 0.0
    plant = summary["plant"]
    assert plant["max_applied_effort"] <= LIMIT and plant["exit_code"] == 0
    if victim == "adaptive_tracker":
        assert plant["command_timeouts"] >= 1
    if victim == "kinematic_stabilizer":
        assert summary["adaptive_tracker"]["stale_events"] >= 1 or plant["command_timeouts"] >= 1


def test_replayed_stamps_reset_the_controllers(domain_id: int, capfd) -> None:
    """A bag replayed into running controllers: stamps jump back 10 s -> reset, no step."""
    with InProcess(domain_id, ["system:=two_wheel", "mode:=lockstep"]) as g:
        fake = g.add(FakeRobot("two_wheel"))
        stab = g.add(StabilizerNode())
        trk = g.add(TrackerNode())
        assert g.spin_until(lambda: fake.js_pub.get_subscription_count() >= 2
                            and trk.diag_pub.get_subscription_count() >= 1, 10)
        t0 = 20_000_000_000
        x, v = np.array([1.0, 1.0, 0.5]), np.zeros(2)

        def run(start: int, steps: int) -> None:
            for k in range(steps):
                stamp = start + k * 2_000_000
                fake.send_state(x, v, stamp)
                g.spin_until(lambda s=stamp: fake.diagnostics
                             and stamp_ns(fake.diagnostics[-1].msg.header.stamp) == s, 2)

        run(t0, 200)
        # The replay starts after the live stream stopped for longer than time_jump_confirm
        # (0.5 s): a jump while the old time base is still live is rejected, not a reset.
        g.spin_for(0.6)
        norms_before = fake.diagnostics[-1].msg.f_norm
        peak_before = max(abs(a) for r in fake.diagnostics for a in r.msg.effort)
        n = len(fake.diagnostics)
        run(t0 - 10_000_000_000, 50)  # the replay: 10 s back
        after = fake.diagnostics[n:]
    assert norms_before > 0.0
    assert stab.input.time_jumps == 1 and trk.state_input.time_jumps == 1
    assert trk.time_jump_resets == 1
    assert after[0].msg.f_norm == 0.0 and after[0].msg.b_norm == 0.0
    peak_after = max(abs(a) for r in after for a in r.msg.effort)
    assert peak_after <= 1.01 * peak_before, "the time jump produced an effort step"
    err = capfd.readouterr().err
    assert "time jump in state stamps (jump 1): adaptive elements reset" in err
    assert "restarting the law's time origin" in err


def test_message_loss_realtime_best_effort_degrades_gracefully(domain_id: int, tmp_path) -> None:
    overrides = ["system:=two_wheel", "mode:=realtime", "t_final:=8.0",
                 "qos_reliability:=best_effort", "drop_probability:=0.2", "drop_seed:=7"]
    run = shipped_graph_run("two_wheel", tmp_path, domain_id, overrides, timeout=90.0)
    code, summary = run_graph(run)
    assert code == 0, json.dumps(summary, indent=1)
    plant = summary["nodes"]["plant"]
    stab = summary["nodes"]["kinematic_stabilizer"]
    trk = summary["nodes"]["adaptive_tracker"]
    sent = 2 * plant["states_published"]
    assert 0.15 < plant["states_dropped"] / sent < 0.25
    assert stab["unpaired"] > 0 and trk["unpaired"] > 0  # loss is seen and counted
    assert plant["max_applied_effort"] <= LIMIT and trk["peak_effort"] <= LIMIT
    # Converging: x0 = (1, 1, 0.5) has rho ~1.4; nominal at 8 s is ~0.45.
    assert stab["last_rho"] < 0.7, stab["last_rho"]
    assert summary["final_distance"] < 0.8 * math.dist([1.0, 1.0, 0.5], [0.0, 0.0, 0.0])


def test_lockstep_message_loss_is_reported_not_hung(domain_id: int, tmp_path, capsys) -> None:
    overrides = ["system:=two_wheel", "mode:=lockstep", "t_final:=5.0",
                 "drop_probability:=0.01", "lockstep_timeout:=1.5"]
    run = shipped_graph_run("two_wheel", tmp_path, domain_id, overrides, timeout=60.0)
    started = time.monotonic()
    code, summary = run_graph(run)
    wall = time.monotonic() - started
    assert code != 0
    assert summary["failure"] == "node 'plant' died (exit code 3)", summary.get("failure")
    assert wall < 30.0, f"took {wall:.1f} s: the loss should be reported within lockstep_timeout"
    log = (tmp_path / "plant.log").read_text()
    assert "no effort command for step" in log and "a message was lost" in log
    err = capsys.readouterr().err
    assert "FAILED: node 'plant' died (exit code 3)" in err and "no effort command for step" in err
    plant = summary["nodes"]["plant"]
    assert plant["states_dropped"] >= 1 and plant["exit_code"] == 3
