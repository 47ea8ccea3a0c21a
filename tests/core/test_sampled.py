"""The nodes' per-sample logic without middleware (``sampled.py`` of both controllers).

The nodes and the offline re-run share these classes, so their rules are
tested here directly: the law's time origin, the singular and invalid-state
outputs, stamp order, the effort clip with frozen adaptation, the non-finite
guard.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from nh_adaptive_tracker.sampled import SampledTracker
from nh_adaptive_tracker.tracker import TrackerGains, make_tracker
from nh_kinematic_stabilizer.laws import default_law_name
from nh_kinematic_stabilizer.sampled import (
    STATUS_INVALID_STATE,
    STATUS_OK,
    STATUS_SINGULAR,
    SampledStabilizer,
)
from nh_kinematic_stabilizer.stabilizer import KinematicStabilizer

from nh_kinematics import make_system

MS = 1_000_000


def _stabilizer(name: str = "two_wheel", margin: float = 1e-3) -> SampledStabilizer:
    system = make_system(name)
    return SampledStabilizer(KinematicStabilizer(
        system, law=default_law_name(system.chained_dim), eps=1e-3, singular_margin=margin))


def test_law_time_starts_at_the_first_stamp_and_restarts() -> None:
    s = _stabilizer()
    x, v = np.array([1.0, 1.0, 0.5]), np.array([0.1, 0.0])
    first = s.step(7_000 * MS, x, v)
    direct = s.core.compute(0.0, x, v)
    assert first.status == STATUS_OK and first.stamp_ns == 7_000 * MS
    np.testing.assert_array_equal(first.v_d, direct.v_d)
    later = s.step(7_500 * MS, x, v)
    np.testing.assert_array_equal(later.v_d, s.core.compute(0.5, x, v).v_d)
    s.restart()
    again = s.step(9_000 * MS, x, v)  # t = 0 again
    np.testing.assert_array_equal(again.v_d, direct.v_d)


def test_singular_and_non_finite_states_give_zero_with_a_reason() -> None:
    s = _stabilizer("car", margin=0.05)
    near = s.step(0, np.array([0.5, 0.2, 0.5 * math.pi - 0.02, 0.0]), np.zeros(2))
    assert near.status == STATUS_SINGULAR and near.rho == -1.0 and not near.inside
    assert not near.v_d.any() and not near.vdot_d.any() and near.reason
    s.core = SimpleNamespace(compute=lambda t, x, v: SimpleNamespace(
        v_d=np.array([math.nan, 0.0]), vdot_d=np.zeros(2), rho=1.0, inside_ball=False,
        z=np.zeros(4)))
    bad = s.step(MS, np.array([0.5, 0.2, 0.3, 0.0]), np.zeros(2))
    assert bad.status == STATUS_INVALID_STATE and not bad.v_d.any()


def _tracker(limit: float) -> SampledTracker:
    system = make_system("two_wheel")
    core = make_tracker("adaptive", system.r, TrackerGains(k=100.0), 0.002)
    return SampledTracker(system, core, effort_limit=limit, anti_windup=True)


def test_pairs_must_move_forward() -> None:
    t = _tracker(1000.0)
    assert t.accept(5) and not t.accept(5) and not t.accept(4) and t.accept(6)
    t.reset()
    assert t.accept(1)


def test_saturated_efforts_are_clipped_and_freeze_the_adaptation() -> None:
    t = _tracker(limit=1.0)
    x, v = np.array([1.0, 1.0, 0.5]), np.zeros(2)
    v_d, vdot_d = np.array([1.0, 0.5]), np.zeros(2)
    first = t.step(1, x, v, v_d, vdot_d)  # k e alone is 100x the limit
    assert first.saturated and np.max(np.abs(first.effort)) == 1.0
    f_before = t.core.f.copy()
    second = t.step(2, x, v, v_d, vdot_d)
    np.testing.assert_array_equal(t.core.f, f_before)  # frozen while saturated
    assert second.saturated
    np.testing.assert_array_equal(second.tracking_error, v_d - v)


def test_non_finite_effort_resets_and_commands_zero() -> None:
    t = _tracker(limit=1000.0)
    x, v = np.array([1.0, 1.0, 0.5]), np.zeros(2)
    t.step(1, x, v, np.array([0.1, 0.0]), np.zeros(2))
    update = t.core.update
    t.core.update = lambda *a, **k: np.array([math.inf, 0.0])  # an overflowed adaptation
    cmd = t.step(2, x, v, np.array([0.1, 0.0]), np.zeros(2))
    assert cmd.reset and not cmd.effort.any() and not cmd.force.any()
    assert not t.core.f.any() and not t.saturated  # started over
    t.core.update = update
    assert not t.step(3, x, v, np.array([0.1, 0.0]), np.zeros(2)).reset


# ----------------------------------------------------------- state input (ros_messages)
def _state_msgs(system, x, stamp: int, v=None):
    """A JointState / Odometry pair for ``x`` at ``stamp`` (duck-typed, no ROS)."""
    from nh_kinematics.ros_interface import encode_state
    from nh_kinematics.ros_messages import fill_joint_state, fill_odometry, set_stamp

    def header():
        return SimpleNamespace(stamp=SimpleNamespace(sec=0, nanosec=0), frame_id="")

    def vec():
        return SimpleNamespace(x=0.0, y=0.0, z=0.0)

    v = np.zeros(system.r) if v is None else np.asarray(v, dtype=float)
    state = encode_state(system, np.asarray(x, dtype=float), v)
    js = SimpleNamespace(header=header(), name=[], position=[], velocity=[], effort=[])
    od = SimpleNamespace(
        header=header(), child_frame_id="",
        pose=SimpleNamespace(pose=SimpleNamespace(
            position=vec(), orientation=SimpleNamespace(x=0.0, y=0.0, z=0.0, w=1.0))),
        twist=SimpleNamespace(twist=SimpleNamespace(linear=vec(), angular=vec())))
    fill_joint_state(js, system, state, np.zeros(system.p))
    fill_odometry(od, system, state)
    set_stamp(js.header.stamp, stamp)
    set_stamp(od.header.stamp, stamp)
    return js, od


class _Clocks:
    """A ROS clock (ns) and a monotonic wall clock (s) the test moves by hand."""

    def __init__(self) -> None:
        self.ros_ns = 1_000_000 * MS  # 1000 s
        self.wall = 100.0

    def advance(self, seconds: float) -> None:
        self.ros_ns += int(seconds * 1e9)
        self.wall += seconds


def _input(clocks: _Clocks, **kw):
    from nh_kinematics.ros_messages import StateInput

    system = make_system("two_wheel")
    kw.setdefault("envelope", ([1e3, 1e3, 1e4], [1e3, 1e3]))
    return system, StateInput(system, time_jump_s=1.0, clock=lambda: clocks.ros_ns,
                              wall=lambda: clocks.wall, **kw)


def _feed(inp, system, x, stamp, v=None):
    """Both halves of a state; returns (state or None, jumped, rejection reasons)."""
    reasons: list[str] = []
    js, od = _state_msgs(system, x, stamp, v)
    out = None
    jumped = False
    for add, msg in ((inp.add_joint_state, js), (inp.add_odometry, od)):
        state, j = inp.feed(add, msg, lambda reason, detail: reasons.append(reason))
        out, jumped = state or out, jumped or j
    return out, jumped, reasons


def test_stamps_far_from_the_local_clock_are_rejected_before_pairing() -> None:
    clocks = _Clocks()
    system, inp = _input(clocks, max_clock_offset_s=0.5, time_jump_confirm_s=0.5)
    x = [1.0, 1.0, 0.5]
    assert _feed(inp, system, x, clocks.ros_ns)[0] is not None
    for k in range(200):  # fakes alternating with the real stamps: never a jump
        clocks.advance(0.002)
        hostile = [clocks.ros_ns + 10**15, clocks.ros_ns - 3600 * 10**9, -5 * 10**9, 0,
                   clocks.ros_ns + 600 * MS, clocks.ros_ns - 600 * MS]
        state, jumped, reasons = _feed(inp, system, [5.0, 5.0, 3.0], hostile[k % len(hostile)])
        assert state is None and not jumped and reasons == ["stamp_off_clock"] * 2
        state, jumped, reasons = _feed(inp, system, x, clocks.ros_ns)
        assert state is not None and not jumped and not reasons
    assert inp.time_jumps == 0 and inp.rejected["stamp_off_clock"] == 400
    # Within the bound: an ordinary stamp, judged by the order and jump rules.
    clocks.advance(0.002)
    assert _feed(inp, system, x, clocks.ros_ns + 400 * MS)[0] is not None


@pytest.mark.parametrize("node", ["kinematic_stabilizer", "adaptive_tracker"])
def test_both_controllers_build_their_input_from_the_shipped_parameters(node) -> None:
    """``StateInput.from_parameters`` with each controller's schema defaults: the clock
    check only in realtime mode, the envelope and jump settings as declared."""
    from nh_kinematics.ros_messages import StateInput
    from nh_node_tools.schema import load_schema

    values = {s.name: s.default("two_wheel") for s in load_schema(node).for_system("two_wheel")}
    system = make_system("two_wheel")
    clocks = _Clocks()
    for mode, checks_clock in (("lockstep", False), ("realtime", True)):
        inp = StateInput.from_parameters(system, {**values, "mode": mode},
                                         clock=lambda: clocks.ros_ns, notice=print)
        assert (inp.clock is not None) is checks_clock, mode
        assert inp.max_clock_offset_ns == (
            int(values["max_clock_offset"] * 1e9) if checks_clock else 0)
        assert inp.time_jump_ns == int(values["time_jump"] * 1e9)
        assert inp.time_jump_confirm_s == values["time_jump_confirm"]
        assert inp.envelope is not None and len(inp.envelope[0]) == system.n


def test_a_jump_needs_the_old_time_base_quiet_for_time_jump_confirm() -> None:
    clocks = _Clocks()
    system, inp = _input(clocks, time_jump_confirm_s=0.5)  # lockstep: no clock check
    x = [1.0, 1.0, 0.5]
    t = 20_000 * MS
    for _ in range(10):
        clocks.advance(0.002)
        t += 2 * MS
        assert _feed(inp, system, x, t)[0] is not None
    # Fake stamps (another time base) interleaved with the live one: rejected, no reset.
    for k in range(100):
        clocks.advance(0.001)
        state, jumped, reasons = _feed(inp, system, x, 10**15 if k % 2 else 0)
        assert state is None and not jumped
        assert set(reasons) <= {"time_jump_unconfirmed", "stamp_not_increasing"}
        clocks.advance(0.001)
        t += 2 * MS
        assert _feed(inp, system, x, t)[0] is not None
    assert inp.time_jumps == 0 and inp.rejected["time_jump_unconfirmed"] > 100
    # The live base stops (plant restarted, bag replayed): the new base, once the old one
    # has been quiet for 0.5 s, is a time jump.
    clocks.advance(0.3)
    assert _feed(inp, system, x, 5_000 * MS)[2] == ["time_jump_unconfirmed"] * 2
    clocks.advance(0.3)
    state, jumped, reasons = _feed(inp, system, x, 5_002 * MS)
    assert state is not None and jumped and not reasons and inp.time_jumps == 1
    # ... and that base is now the live one: the old stamps are a jump back, rejected.
    clocks.advance(0.002)
    assert _feed(inp, system, x, t + 2 * MS)[2] == ["time_jump_unconfirmed"] * 2


def test_states_outside_the_envelope_are_rejected_before_the_math() -> None:
    clocks = _Clocks()
    system, inp = _input(clocks)
    t = 0
    for x, v in (([1e308, 0.0, 0.0], None), ([0.0, -2e3, 0.0], None),
                 ([0.0, 0.0, 0.0], [0.0, 1e308]), ([0.0, 0.0, 0.0], [-1e4, 0.0])):
        t += 2 * MS
        state, _, reasons = _feed(inp, system, x, t, v)
        assert state is None and reasons == ["outside_envelope"], (x, v, reasons)
    t += 2 * MS
    assert _feed(inp, system, [999.0, -999.0, 3.0], t, [999.0, -999.0])[0] is not None
    assert inp.rejected["outside_envelope"] == 4 and inp.time_jumps == 0


# ------------------------------------------------------------------- batches
# The in-process simulator runs the same classes on a batch of starts: each start
# must get exactly what a class of its own would give it (clip, freeze, guard).


def test_a_batch_tracker_equals_one_tracker_per_start() -> None:
    rng = np.random.default_rng(7)
    system = make_system("two_wheel")
    b, limit = 4, 3.0
    batch = SampledTracker(system, make_tracker("adaptive", 2, TrackerGains(k=20.0), 0.002,
                                                batch_shape=(b,)), limit)
    singles = [_tracker(limit) for _ in range(b)]
    for s in singles:
        s.core = make_tracker("adaptive", 2, TrackerGains(k=20.0), 0.002)
    saw_mixed = False
    for k in range(60):
        x = rng.uniform(-1.0, 1.0, (b, 3))
        v, v_d, vdot_d = (rng.normal(scale=0.1, size=(b, 2)) for _ in range(3))
        v_d[k % b] *= 30.0  # one start at a time far from its target: it saturates
        cmd = batch.step(k, x, v, v_d, vdot_d)
        one = [s.step(k, x[i], v[i], v_d[i], vdot_d[i]) for i, s in enumerate(singles)]
        np.testing.assert_allclose(cmd.effort, [c.effort for c in one], rtol=0, atol=1e-12)
        np.testing.assert_array_equal(cmd.saturated, [c.saturated for c in one])
        saw_mixed |= bool(cmd.saturated.any() and not cmd.saturated.all())
        assert np.all(np.abs(cmd.effort) <= limit)
    assert saw_mixed  # the per-start freeze was exercised
    np.testing.assert_allclose(batch.core.norms()[2], [s.core.norms()[2] for s in singles],
                               rtol=1e-12)


def test_a_non_finite_force_resets_only_its_start() -> None:
    system = make_system("two_wheel")
    core = make_tracker("adaptive", 2, TrackerGains(k=10.0), 0.002, batch_shape=(3,))
    t = SampledTracker(system, core, effort_limit=1e3)
    x, v = np.zeros((3, 3)), np.zeros((3, 2))
    v_d, a = np.full((3, 2), 0.5), np.ones((3, 2))
    for k in range(3):
        t.step(k, x, v, v_d, a)
    core._theta[..., 1] = np.inf  # start 1's adaptation overflowed
    cmd = t.step(3, x, v, v_d, a)
    np.testing.assert_array_equal(cmd.reset, [False, True, False])
    assert np.all(np.isfinite(cmd.effort)) and not cmd.effort[1].any()
    assert not core.theta[1].any() and core.theta[0].any() and core.theta[2].any()


def test_a_batch_stabilizer_equals_one_per_start_and_flags_bad_starts() -> None:
    rng = np.random.default_rng(3)
    batch = _stabilizer("two_wheel")
    singles = [_stabilizer("two_wheel") for _ in range(5)]
    x = rng.uniform(-1.0, 1.0, (5, 3))
    v = rng.normal(scale=0.1, size=(5, 2))
    for k in range(3):
        out = batch.step(k * 2 * MS, x, v)
        for i, s in enumerate(singles):
            one = s.step(k * 2 * MS, x[i], v[i])
            np.testing.assert_allclose(out.v_d[i], one.v_d, rtol=0, atol=1e-14)
            np.testing.assert_allclose(out.vdot_d[i], one.vdot_d, rtol=0, atol=1e-13)
            assert out.rho[i] == one.rho and out.status[i] == one.status == STATUS_OK
    v_d = np.zeros((2, 2))
    v_d[1, 0] = math.nan
    batch.core = SimpleNamespace(compute=lambda t, x, v: SimpleNamespace(
        v_d=v_d, vdot_d=np.zeros((2, 2)), rho=np.ones(2), inside_ball=np.zeros(2, bool),
        z=np.zeros((2, 3))))
    bad = batch.step(10 * MS, np.zeros((2, 3)), np.zeros((2, 2)))
    np.testing.assert_array_equal(bad.status, [STATUS_OK, STATUS_INVALID_STATE])
    assert np.all(np.isfinite(bad.v_d)) and "starts [1]" in bad.reason
