"""Every subscription validates its input: bad messages are rejected, counted, logged, unused.

The real node classes run in this process against a fake robot. For each
kind of bad input (non-finite values, wrong lengths, missing/duplicate
joint names, wrong frames, non-unit quaternions, stamps that
repeat or go backwards, v_d for another system, commands of the wrong
length, malformed bytes) the test checks that the node counts it under the
right reason, logs it naming the problem (rate-limited), and that it never
reaches the math (the core's compute/update is not called and nothing is
published for it). A reordered joint list is accepted and mapped by name;
joints the system does not use (a caster) are ignored and reported once.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from cyclonedds._clayer import ddspy_write
from nh_adaptive_tracker.tracker_node import TrackerNode
from nh_kinematic_stabilizer.stabilizer_node import StabilizerNode
from nh_kinematics.ros_messages import stamp_ns
from nh_node_tools.node_tools import decode_errors
from nh_plant.plant_node import PlantNode
from reliability_helpers import (
    FakeRobot,
    Float64MultiArray,
    InProcess,
    garbage_command,
    garbage_joint_state,
)

X0 = [1.0, 1.0, 0.5]
V0 = [0.1, 0.05]
MS = 1_000_000


def _spy(obj, name: str) -> list:
    """Record the arguments of every call of ``obj.name`` (still calling it)."""
    calls: list = []
    original = getattr(obj, name)

    def wrapper(*args, **kwargs):
        calls.append(args)
        return original(*args, **kwargs)

    setattr(obj, name, wrapper)
    return calls


def _reorder(js) -> None:
    js.name = list(reversed(js.name))
    js.position = list(reversed(js.position))
    js.velocity = list(reversed(js.velocity))
    js.effort = list(reversed(js.effort))


def _extra_joint(js) -> None:
    js.name = [*js.name, "caster_joint"]
    js.position, js.velocity = [*js.position, 0.0], [*js.velocity, 0.0]
    js.effort = [*js.effort, 0.0]


def _missing_joint(js) -> None:
    js.name, js.position, js.velocity = js.name[:1], js.position[:1], js.velocity[:1]
    js.effort = js.effort[:1]


def _duplicate_joint(js) -> None:
    js.name = [js.name[0], js.name[0]]


def _nan_position(js) -> None:
    js.position = [math.nan, js.position[1]]


def _short_velocity(js) -> None:
    js.velocity = js.velocity[:1]


def _bad_effort_length(js) -> None:
    js.effort = [0.0, 0.0, 0.0]


BAD_JOINT_STATES = [
    ("non_finite", _nan_position),
    ("joint_state_length", _short_velocity),
    ("joint_state_length", _bad_effort_length),
    ("joint_state_names", _missing_joint),
    ("joint_state_names", _duplicate_joint),
]


def _frame(od) -> None:
    od.header.frame_id = "map"


def _child_frame(od) -> None:
    od.child_frame_id = "base_footprint"


def _quaternion(od) -> None:
    od.pose.pose.orientation.w = 0.5


def _inf_twist(od) -> None:
    od.twist.twist.angular.z = math.inf


BAD_ODOMETRY = [("frame", _frame), ("frame", _child_frame), ("quaternion", _quaternion),
                ("non_finite", _inf_twist)]


def _wait_matched(g: InProcess, *pubs) -> None:
    assert g.spin_until(lambda: all(p.get_subscription_count() >= 1 for p in pubs), 10), (
        "nodes did not discover each other")


def test_stabilizer_rejects_bad_state_messages(domain_id: int, capfd) -> None:
    with InProcess(domain_id, ["system:=two_wheel"]) as g:
        fake = g.add(FakeRobot("two_wheel"))
        stab = g.add(StabilizerNode())
        calls = _spy(stab.stabilizer, "compute")
        _wait_matched(g, fake.js_pub, fake.odom_pub, stab.pub)
        t = time.time_ns()

        def send(stamp, js_edit=None, od_edit=None):
            js, od = fake.state_msgs(X0, V0, stamp)
            if js_edit:
                js_edit(js)
            if od_edit:
                od_edit(od)
            fake.js_pub.publish(js)
            fake.odom_pub.publish(od)

        send(t)
        assert g.spin_until(lambda: fake.v_d_for(t), 5), "no v_d for a valid state"
        x_ref, v_ref = calls[-1][1].copy(), calls[-1][2].copy()
        n_calls = len(calls)
        stamp = t
        cases = ([(r, e, None) for r, e in BAD_JOINT_STATES]
                 + [(r, None, e) for r, e in BAD_ODOMETRY])
        for reason, js_edit, od_edit in cases:
            stamp += MS
            before = stab.input.rejected[reason]
            send(stamp, js_edit, od_edit)
            assert g.spin_until(lambda r=reason, b=before: stab.input.rejected[r] > b, 5), reason
            g.spin_for(0.05)
            assert not fake.v_d_for(stamp), f"{reason}: a v_d was published for a bad state"
            assert len(calls) == n_calls, f"{reason}: the bad state reached the law"

        # Stamps: repeated (the last used one) and backwards are rejected.
        for stamp_bad, what in ((t, "repeated"), (t - 5 * MS, "backwards")):
            before = stab.input.rejected["stamp_not_increasing"]
            send(stamp_bad)
            assert g.spin_until(
                lambda b=before: stab.input.rejected["stamp_not_increasing"] >= b + 2, 5), what
            assert len(calls) == n_calls, f"{what} stamp reached the law"

        # A reordered joint list is accepted and mapped by name.
        stamp += MS
        send(stamp, _reorder)
        assert g.spin_until(lambda: fake.v_d_for(stamp), 5), "reordered joints were refused"
        np.testing.assert_allclose(calls[-1][1], x_ref, atol=1e-12)
        np.testing.assert_allclose(calls[-1][2], v_ref, atol=1e-12)

        # Joints the system does not use (a caster) are ignored, reported once.
        for _ in range(2):
            stamp += MS
            send(stamp, _extra_joint)
            assert g.spin_until(lambda s=stamp: fake.v_d_for(s), 5), "an extra joint was refused"
            np.testing.assert_allclose(calls[-1][1], x_ref, atol=1e-12)
        assert stab.input.ignored_joints == {"caster_joint"}

        # Malformed bytes on /joint_states: dropped and counted, the node keeps working.
        for _ in range(2):
            assert ddspy_write(fake.js_pub._ref, garbage_joint_state()) == 0
        assert g.spin_until(lambda: decode_errors(stab) >= 2, 5), "garbage was not counted"
        stamp += MS
        send(stamp)
        assert g.spin_until(lambda: fake.v_d_for(stamp), 5), "node stopped working after garbage"
    err = capfd.readouterr().err
    for reason in ("non_finite", "joint_state_length", "joint_state_names", "frame",
                   "quaternion", "stamp_not_increasing"):
        assert f"rejected message [{reason}]" in err, reason
    assert err.count("ignoring joints ['caster_joint']") == 1
    assert "dropped a malformed JointState sample on /joint_states" in err


def test_rejection_log_is_rate_limited(domain_id: int, capfd) -> None:
    with InProcess(domain_id, ["system:=two_wheel"]) as g:
        fake = g.add(FakeRobot("two_wheel"))
        stab = g.add(StabilizerNode())
        _wait_matched(g, fake.js_pub, stab.pub)
        t = time.time_ns()
        for k in range(50):
            js, _ = fake.state_msgs(X0, V0, t + k * MS)
            _nan_position(js)
            fake.js_pub.publish(js)
        assert g.spin_until(lambda: stab.input.rejected["non_finite"] == 50, 5)
        g.spin_for(1.1)
        js, _ = fake.state_msgs(X0, V0, t + 60 * MS)
        _nan_position(js)
        fake.js_pub.publish(js)
        assert g.spin_until(lambda: stab.input.rejected["non_finite"] == 51, 5)
    lines = [ln for ln in capfd.readouterr().err.splitlines() if "[non_finite]" in ln]
    assert len(lines) == 2, lines  # one per second, not one per message
    assert "(49 more since the last report)" in lines[1]


def test_tracker_rejects_bad_state_and_desired_velocity(domain_id: int, capfd) -> None:
    with InProcess(domain_id, ["system:=two_wheel"]) as g:
        fake = g.add(FakeRobot("two_wheel"))
        trk = g.add(TrackerNode())
        calls = _spy(trk.tracker, "update")
        _wait_matched(g, fake.js_pub, fake.vd_pub, trk.effort_pub, trk.diag_pub)
        t = time.time_ns()
        fake.send_state(X0, V0, t)
        fake.send_vd([0.2, 0.0], t)
        assert g.spin_until(lambda: fake.diagnostics, 5), "no command for a valid pair"
        n_calls, n_cmds = len(calls), len(fake.commands)
        stamp = t
        vd_cases = [
            ("desired_velocity_length", dict(v_d=[0.2])),
            ("non_finite", dict(v_d=[math.nan, 0.0])),
            ("system", dict(system="car")),
            ("frame", dict(frame="odom")),
        ]
        for reason, kw in vd_cases:
            stamp += MS
            before = trk.rejected_by[reason]
            fake.send_state(X0, V0, stamp)
            msg = fake.vd_msg(kw.pop("v_d", [0.2, 0.0]), stamp, **kw)
            fake.vd_pub.publish(msg)
            assert g.spin_until(lambda r=reason, b=before: trk.rejected_by[r] > b, 5), reason
            g.spin_for(0.05)
            assert len(calls) == n_calls, f"{reason}: a bad v_d reached the tracker law"
        # Stamps of v_d that repeat the last used pair or go backwards.
        for bad in (t, t - 3 * MS):
            before = trk.rejected_by["stamp_not_increasing"]
            fake.send_vd([0.2, 0.0], bad)
            assert g.spin_until(
                lambda b=before: trk.rejected_by["stamp_not_increasing"] > b, 5)
        # Bad state messages (the same checks as the stabilizer's).
        for reason, edit in BAD_JOINT_STATES[:2]:
            stamp += MS
            before = trk.state_input.rejected[reason]
            js, od = fake.state_msgs(X0, V0, stamp)
            edit(js)
            fake.js_pub.publish(js)
            fake.odom_pub.publish(od)
            fake.send_vd([0.2, 0.0], stamp)
            assert g.spin_until(lambda r=reason, b=before: trk.state_input.rejected[r] > b, 5)
        g.spin_for(0.05)
        assert len(calls) == n_calls and len(fake.commands) == n_cmds
        # The count is in the diagnostics of the next good sample.
        rejected = trk.rejected
        assert rejected >= len(vd_cases) + 4
        stamp += MS
        fake.send_state(X0, V0, stamp)
        fake.send_vd([0.2, 0.0], stamp)
        assert g.spin_until(lambda: stamp_ns(fake.diagnostics[-1].msg.header.stamp) == stamp, 5)
        assert fake.diagnostics[-1].msg.rejected_messages == rejected
        assert len(fake.commands) == n_cmds + 1
    err = capfd.readouterr().err
    for reason in ("desired_velocity_length", "non_finite", "system", "frame",
                   "stamp_not_increasing", "joint_state_length"):
        assert f"rejected message [{reason}]" in err, reason


def test_plant_rejects_bad_commands_and_waits_for_a_valid_one(domain_id: int, capfd) -> None:
    params = ["system:=two_wheel", "mode:=lockstep", "expected_subscribers:=0",
              "startup_delay:=0.0"]
    with InProcess(domain_id, params) as g:
        fake = g.add(FakeRobot("two_wheel"))
        plant = g.add(PlantNode())
        _wait_matched(g, fake.cmd_pub)
        assert g.spin_until(lambda: plant.started and fake.states, 10), "plant did not start"
        assert plant.k == 0
        bad = [("command_length", [1.0]), ("command_length", [1.0, 2.0, 3.0]),
               ("non_finite", [math.nan, 0.0]), ("non_finite", [0.0, -math.inf])]
        for reason, data in bad:
            before = plant.rejected_by[reason]
            fake.cmd_pub.publish(Float64MultiArray(data=data))
            assert g.spin_until(lambda r=reason, b=before: plant.rejected_by[r] > b, 5), reason
        assert ddspy_write(fake.cmd_pub._ref, garbage_command()) == 0
        assert g.spin_until(lambda: decode_errors(plant) == 1, 5), "garbage not counted"
        g.spin_for(0.1)
        assert plant.k == 0, "an invalid command advanced the lockstep plant"
        assert np.all(plant.applied == 0.0)
        fake.cmd_pub.publish(Float64MultiArray(data=[1.0, -1.0]))
        assert g.spin_until(lambda: plant.k == 1, 5), "a valid command was not applied"
        np.testing.assert_allclose(plant.applied, [1.0, -1.0])
        assert plant.rejected_commands == len(bad)
        summary = plant.summary()
        assert summary["rejected"] == {"command_length": 2, "non_finite": 2}
        assert summary["decode_errors"] == 1
    err = capfd.readouterr().err
    assert "rejected message [command_length]: effort command has 1 entries, expected 2" in err
    assert "rejected message [non_finite]" in err


@pytest.mark.parametrize("system", ["car", "hopping", "space"])
def test_reordered_joints_accepted_for_every_system(system: str, domain_id: int) -> None:
    x0 = {"car": [1.0, 0.5, 0.3, 0.1], "hopping": [0.5, -0.5, 1.5],
          "space": [0.3, 0.4, 1.0]}[system]
    from nh_kinematics.ros_messages import StateInput

    from nh_kinematics import make_system

    fake_sys = make_system(system)
    a, b = StateInput(fake_sys), StateInput(fake_sys)
    robot = FakeRobot.__new__(FakeRobot)  # message building only, no node
    robot.system = fake_sys
    js, od = robot.state_msgs(x0, [0.2, -0.1], 10 * MS)
    a.add_odometry(od)
    ref = a.add_joint_state(js)
    _reorder(js)
    b.add_odometry(od)
    got = b.add_joint_state(js)
    np.testing.assert_allclose(got.x, ref.x, atol=1e-12)
    np.testing.assert_allclose(got.v, ref.v, atol=1e-12)
