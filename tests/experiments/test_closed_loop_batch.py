"""The batched closed loop: per-start parameters, keyed disturbances, freeze, stats.

simulate_batch must equal a loop of single simulate() runs to rounding (the
batch tracker sums the force in another order), whatever else shares the batch.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from nh_adaptive_tracker.tracker import AdaptiveTracker, TrackerGains
from nh_experiments.batch import simulate_batch
from nh_experiments.closed_loop import ClosedLoopConfig, PerStart, simulate
from nh_kinematics.errors import NhInputError
from nh_plant.disturbance import KeyedGaussianDisturbance
from nh_plant.errors import PlantSingularStateError

from nh_experiments import closed_loop as cl
from nh_experiments import freeze_guard
from nh_experiments import paper_disturbance as pd

STARTS = {
    "two_wheel": np.array([[1.0, 0.5, 0.3], [-0.7, 0.9, -1.2], [0.2, -1.5, 2.0]]),
    "car": np.array([[1.0, 0.5, 0.3, 0.0], [-0.8, 0.3, -0.4, 0.2]]),
    "hopping": np.array([[0.5, -0.5, 1.5], [-0.3, 0.6, 2.6]]),
    "space": np.array([[0.3, 0.3, 1.0], [-0.4, -0.6, 1.9]]),
}
HOPPING_PAIR = np.array([[-0.3, 0.6, 2.6], [0.05, -0.05, 2.1]])


def test_batch_tracker_equals_single_tracker() -> None:
    rng = np.random.default_rng(0)
    gains = TrackerGains(k=30.0, sigma=0.2, beta=7.0)
    b, r = 5, 2
    batch = AdaptiveTracker.per_start(r, gains.k, gains.sigma, gains.beta, 0.002, b)
    singles = [AdaptiveTracker(r, gains, 0.002) for _ in range(b)]
    for _ in range(20):
        v, vd, ad = (rng.normal(size=(b, r)) for _ in range(3))
        F = batch.update(v, vd, ad)
        for i, trk in enumerate(singles):
            np.testing.assert_allclose(F[i], trk.update(v[i], vd[i], ad[i]), rtol=1e-13,
                                       atol=1e-13)
    np.testing.assert_allclose(batch.norms()[2][0], singles[0].norms()[2], rtol=1e-13)


def test_batch_tracker_per_start_freeze() -> None:
    rng = np.random.default_rng(1)
    batch = AdaptiveTracker.per_start(2, 10.0, 0.1, 10.0, 0.002, 2)
    for _ in range(3):
        batch.update(*(rng.normal(size=(2, 2)) for _ in range(3)))
    f_before = batch.f.copy()  # [B, r]
    batch.update(*(rng.normal(size=(2, 2)) for _ in range(3)), freeze=np.array([True, False]))
    assert np.array_equal(batch.f[0], f_before[0])
    assert not np.array_equal(batch.f[1], f_before[1])


@pytest.mark.parametrize("system", list(STARTS))
def test_batch_equals_single_runs(system: str) -> None:
    cfg = ClosedLoopConfig(system=system, x0=STARTS[system][0], t_final=2.0,
                           gains=TrackerGains(k=100.0), record_every=10)
    res = simulate_batch(cfg, STARTS[system])
    for i, x0 in enumerate(STARTS[system]):
        one = simulate(ClosedLoopConfig(**{**cfg.__dict__, "x0": x0}))
        np.testing.assert_allclose(res.x[:, i], one.x, rtol=0, atol=1e-9)
        np.testing.assert_allclose(res.force[:, i], one.force, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(res.force_peak[i], one.force_peak, rtol=1e-9)
        np.testing.assert_allclose(res.effort_rms[i], one.effort_rms, rtol=1e-9)
    assert np.all(np.isinf(res.failed_at))


def test_per_start_gains_and_eps_equal_separate_batches() -> None:
    starts = STARTS["two_wheel"][:2]
    cfg = ClosedLoopConfig(system="two_wheel", x0=starts[0], t_final=1.0, record_every=25)
    ps = PerStart(k=np.array([10.0, 10.0, 100.0, 100.0]), beta=np.array([10.0, 10.0, 30.0, 30.0]),
                  eps=np.array([1e-3, 1e-3, 5e-1, 5e-1]))
    mixed = simulate_batch(cfg, np.tile(starts, (2, 1)), ps)
    a = simulate_batch(cfg, starts)
    other = {**cfg.__dict__, "gains": TrackerGains(k=100.0, beta=30.0), "eps": 5e-1}
    b = simulate_batch(ClosedLoopConfig(**other), starts)
    np.testing.assert_allclose(mixed.x[:, :2], a.x, atol=1e-12)
    np.testing.assert_allclose(mixed.x[:, 2:], b.x, atol=1e-12)


def test_keyed_disturbance_does_not_depend_on_the_batch() -> None:
    d3 = KeyedGaussianDisturbance(1.0, 0.5, 3, seed=4, keys=np.array([0, 1, 2]), block=7)
    d1 = KeyedGaussianDisturbance(1.0, 0.5, 1, seed=4, keys=np.array([2]), block=5)
    seq3 = np.array([d3.value(k) for k in range(20)])
    seq1 = np.array([d1.value(k) for k in range(20)])
    np.testing.assert_array_equal(seq3[:, 2], seq1[:, 0])
    assert not np.allclose(seq3[:, 0], seq3[:, 1])
    np.testing.assert_array_equal(d3.value(3), seq3[3])  # going back restarts the streams
    np.testing.assert_allclose(seq3.mean(axis=(0, 1)), 1.0, atol=0.3)


def test_paper_disturbance_per_start_matches_the_single_definition() -> None:
    starts = STARTS["two_wheel"][:2]
    cfg = ClosedLoopConfig(system="two_wheel", x0=starts[0], t_final=1.0, record_every=50)
    ps, f_max = pd.paper_disturbance_per_start(cfg, starts)
    for i, x0 in enumerate(starts):
        one = pd.max_undisturbed_control_force(ClosedLoopConfig(**{**cfg.__dict__, "x0": x0}))
        assert f_max[i] == pytest.approx(one, rel=1e-9)
    np.testing.assert_allclose(ps.disturbance_bias, 0.5 * f_max)
    np.testing.assert_allclose(ps.disturbance_std, 0.1 * f_max)
    disturbed = simulate_batch(cfg, starts, ps)
    clean = simulate_batch(cfg, starts)
    assert np.max(np.abs(disturbed.x - clean.x)) > 1e-3


def test_freeze_stops_a_start_near_the_singular_set(monkeypatch) -> None:
    # pretend r < 1.85 is singular for the hopping robot: start 0 (r: 2.6 -> 1.74
    # within 3 s) gets there, start 1 (r stays in [1.93, 2.1]) does not
    monkeypatch.setattr(freeze_guard, "FREEZE_MARGIN", 1.85)
    starts = HOPPING_PAIR
    cfg = ClosedLoopConfig(system="hopping", x0=starts[0], t_final=3.0,
                           gains=TrackerGains(k=100.0), record_every=10)
    res = simulate_batch(cfg, starts, on_singular="freeze")
    assert math.isfinite(res.failed_at[0]) and math.isinf(res.failed_at[1])
    k = int(round(res.failed_at[0] / (cfg.dt * cfg.record_every)))
    assert np.all(res.x[k + 1:, 0] == res.x[k + 1, 0])  # held
    monkeypatch.setattr(freeze_guard, "FREEZE_MARGIN", 0.05)
    solo = simulate_batch(cfg, starts[1:])
    np.testing.assert_allclose(res.x[:, 1], solo.x[:, 0], atol=1e-12)


def test_freeze_survives_a_failing_plant_step(monkeypatch) -> None:
    """A plant step that raises for one start kills only that start."""
    real = cl.make_plant

    class Fragile:
        def __init__(self, plant):
            self._p = plant

        def __getattr__(self, name):
            return getattr(self._p, name)

        def step(self, x, v, T, **kw):
            xn, vn = self._p.step(x, v, T, **kw)
            if np.any(np.asarray(xn)[..., 2] < 1.85):
                raise PlantSingularStateError("hopping: r below the test's limit")
            return xn, vn

    monkeypatch.setattr(cl, "make_plant", lambda *a, **k: Fragile(real(*a, **k)))
    cfg = ClosedLoopConfig(system="hopping", x0=HOPPING_PAIR[0], t_final=3.0,
                           gains=TrackerGains(k=100.0), record_every=10)
    with pytest.raises(PlantSingularStateError):
        simulate_batch(cfg, HOPPING_PAIR)
    res = simulate_batch(cfg, HOPPING_PAIR, on_singular="freeze")
    assert math.isfinite(res.failed_at[0]) and math.isinf(res.failed_at[1])
    assert np.min(res.x[:, 0, 2]) >= 1.85


@pytest.mark.parametrize(
    "overrides",
    [
        {"stabilizer": "polar"},
        {"tracker": "kinematic_ideal"},
        {"tracker": "proportional"},
        {"tracker": "computed_torque", "model_params": {"m": 13.0, "J": 7.0}},
        {"law": "smooth_time_varying"},
    ],
    ids=["polar", "kinematic_ideal", "proportional", "computed_torque", "smooth_law"],
)
def test_batch_equals_single_for_the_baselines(overrides) -> None:
    starts = STARTS["two_wheel"]
    cfg = ClosedLoopConfig(system="two_wheel", x0=starts[0], t_final=1.0,
                           gains=TrackerGains(k=100.0), record_every=10, **overrides)
    res = simulate_batch(cfg, starts)
    for i, x0 in enumerate(starts):
        one = simulate(ClosedLoopConfig(**{**cfg.__dict__, "x0": x0}))
        np.testing.assert_allclose(res.x[:, i], one.x, rtol=0, atol=1e-9)


def test_proportional_equals_adaptive_with_zero_beta() -> None:
    starts = STARTS["two_wheel"]
    cfg = ClosedLoopConfig(system="two_wheel", x0=starts[0], t_final=1.0,
                           gains=TrackerGains(k=100.0), record_every=10)
    prop = simulate_batch(ClosedLoopConfig(**{**cfg.__dict__, "tracker": "proportional"}), starts)
    zero = simulate_batch(cfg, starts, PerStart(beta=np.zeros(len(starts))))
    np.testing.assert_allclose(zero.x, prop.x, atol=1e-12)


def test_max_undisturbed_control_force_is_the_peak_over_all_force_components() -> None:
    """Issue #15: one definition everywhere -- peak |F_i| over samples and components."""
    for system in ("two_wheel", "hopping"):
        x0 = STARTS[system][0]
        cfg = ClosedLoopConfig(system=system, x0=x0, t_final=1.0, record_every=1)
        res = simulate(cfg)
        peak = float(np.max(np.abs(res.force)))
        assert pd.max_undisturbed_control_force(cfg) == pytest.approx(peak, rel=1e-12)
        assert float(pd.disturbance_scale(res)) == pytest.approx(peak, rel=1e-12)


def test_freeze_fails_a_start_whose_v_d_is_not_finite_and_raise_mode_raises() -> None:
    """A non-finite stabilizer output of one start (zeroed by the sampled stabilizer)
    fails that start in freeze mode, as a non-finite force does; without the guard the
    run stops with an error naming the start."""
    from types import SimpleNamespace

    from nh_experiments.freeze_guard import FreezeGuard

    x0 = STARTS["two_wheel"][:2]
    cfg = ClosedLoopConfig(system="two_wheel", x0=x0[0], gains=TrackerGains(k=100.0))

    def broken(t, x, v):  # start 1's output is not finite
        v_d = np.zeros((2, 2))
        v_d[1] = np.nan
        return SimpleNamespace(v_d=v_d, vdot_d=np.zeros((2, 2)), rho=np.ones(2),
                               inside_ball=np.zeros(2, bool), z=np.zeros((2, 3)))

    loop = cl.ClosedLoop(cfg, batch_shape=(2,))
    loop.sampled_stabilizer.core = SimpleNamespace(compute=broken)
    with pytest.raises(NhInputError, match=r"starts \[1\]"):
        loop.control(0, x0, np.zeros((2, 2)))
    loop = cl.ClosedLoop(cfg, batch_shape=(2,))
    guard = FreezeGuard(loop, x0)
    loop.sampled_stabilizer.core = SimpleNamespace(compute=broken)
    guard.before(0, 0.0, x0, np.zeros((2, 2)))
    desired, cmd = loop.control(0, x0, np.zeros((2, 2)))
    np.testing.assert_array_equal(guard.alive, [True, False])
    assert guard.failed_at[1] == 0.0 and np.all(np.isfinite(cmd.effort))
