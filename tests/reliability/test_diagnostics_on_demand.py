"""The tracker's ``~/diagnostics`` is a debug topic: built and published only while
something subscribes to it (the ROS idiom), while efforts go out for every pair."""

from __future__ import annotations

from nh_adaptive_tracker.tracker_node import TrackerNode
from nh_kinematics.ros_messages import stamp_ns
from reliability_helpers import FakeRobot, InProcess

X0 = [1.0, 1.0, 0.5]
STEP_NS = 2_000_000


def _send_pairs(g: InProcess, fake: FakeRobot, first: int, count: int) -> None:
    for k in range(first, first + count):  # one pair at a time, as a lockstep graph sends
        stamp = 1_000_000_000 + k * STEP_NS
        fake.send_state(X0, [0.0, 0.0], stamp)
        fake.send_vd([0.2, 0.0], stamp)
        assert g.spin_until(lambda k=k: len(fake.commands) > k, 10), (
            f"{len(fake.commands)} commands after pair {k}")


def test_diagnostics_only_while_subscribed(domain_id: int) -> None:
    with InProcess(domain_id, ["system:=two_wheel", "mode:=lockstep"]) as g:
        fake = g.add(FakeRobot("two_wheel", listen=("commands",)))
        trk = g.add(TrackerNode())
        assert g.spin_until(lambda: trk.effort_pub.get_subscription_count() >= 1
                            and fake.js_pub.get_subscription_count() >= 1
                            and fake.vd_pub.get_subscription_count() >= 1, 10)
        _send_pairs(g, fake, 0, 20)
        assert trk.commands == 20 and trk.diagnostics_published == 0

        viewer = g.add(FakeRobot("two_wheel", name="viewer", publish=False,
                                 listen=("diagnostics",)))
        assert g.spin_until(lambda: trk.diag_pub.get_subscription_count() >= 1, 10)
        _send_pairs(g, fake, 20, 30)
        assert g.spin_until(lambda: len(viewer.diagnostics) >= 30, 10), len(viewer.diagnostics)
        assert trk.diagnostics_published == 30 == len(viewer.diagnostics)
        first = stamp_ns(viewer.diagnostics[0].msg.header.stamp)
        assert first == 1_000_000_000 + 20 * STEP_NS  # from the first pair after it joined
        assert all(not r.msg.stale_input and r.msg.law == "adaptive"
                   for r in viewer.diagnostics)
