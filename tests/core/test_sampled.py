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
