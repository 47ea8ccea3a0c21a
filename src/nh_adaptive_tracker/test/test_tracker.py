"""Adaptive tracker (12): discretisation, tracking quality, ablations, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from nh_adaptive_tracker.tracker import (
    AdaptiveTracker,
    ComputedTorqueTracker,
    ProportionalTracker,
    TrackerGains,
    kron_velocity,
    make_tracker,
)
from nh_kinematics.errors import NhInputError

DT = 0.002


def test_kron_velocity_matches_numpy_kron() -> None:
    rng = np.random.default_rng(0)
    v, vd = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_allclose(kron_velocity(v, vd), np.kron(v, vd), rtol=0, atol=1e-15)
    batch_v, batch_vd = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    out = kron_velocity(batch_v, batch_vd)
    for i in range(5):
        np.testing.assert_allclose(out[i], np.kron(batch_v[i], batch_vd[i]), atol=1e-15)


def test_trapezoidal_adaptation_matches_exact_solution_for_constant_error() -> None:
    """f' = -sigma f + beta e with e constant: f(t) = beta e / sigma (1 - exp(-sigma t))."""
    gains = TrackerGains(k=10.0, sigma=0.1, beta=10.0)
    trk = AdaptiveTracker(2, gains, DT)
    v = np.zeros(2)
    v_d = np.array([0.3, -0.2])  # e = v_d - v constant
    vdot_d = np.array([1.0, 2.0])
    steps = 5000
    for _ in range(steps + 1):
        trk.update(v, v_d, vdot_d)
    t = steps * DT
    scale = gains.beta / gains.sigma * (1.0 - np.exp(-gains.sigma * t))
    np.testing.assert_allclose(trk.f, scale * v_d, rtol=1e-6)
    np.testing.assert_allclose(trk.A, scale * np.outer(v_d, vdot_d), rtol=1e-6)
    np.testing.assert_allclose(trk.B, scale * np.outer(v_d, kron_velocity(v, v_d)), atol=1e-12)


def test_first_sample_force_is_pure_feedback_and_elements_start_at_zero() -> None:
    trk = AdaptiveTracker(2, TrackerGains(), DT)
    e = np.array([0.5, -1.0])
    F = trk.update(np.zeros(2), e, np.array([3.0, 4.0]))
    np.testing.assert_allclose(F, 10.0 * e)
    assert trk.norms() == (0.0, 0.0, 0.0)
    F2 = trk.update(np.zeros(2), e, np.array([3.0, 4.0]))
    assert np.all(np.abs(F2) > np.abs(F))  # adaptation has started to add feed-forward


class _ToyPlant:
    """A 2-DOF mechanical system with configuration-dependent inertia (test-only model).

    H(q) = [[a + b cos q2, c], [c, d]], Coriolis from Christoffel symbols, gravity-like
    constant G. The trackers under test never see it (except computed torque).
    """

    a, b, c, d = 4.0, 1.0, 0.5, 1.5
    G = np.array([3.0, -2.0])

    def reduced_model(self, q, v):
        c2, s2 = np.cos(q[1]), np.sin(q[1])
        H = np.array([[self.a + self.b * c2, self.c], [self.c, self.d]])
        # dH/dq2 = [[-b s2, 0], [0, 0]]; Coriolis c_i = sum_jk Gamma_ijk v_j v_k.
        cor = np.array([-self.b * s2 * v[0] * v[1], 0.5 * self.b * s2 * v[0] ** 2])
        return H, cor, self.G

    def simulate(self, tracker, v_ref, t_end=20.0, substeps=4):
        q, v = np.zeros(2), np.zeros(2)
        errors = []
        t = 0.0
        h = DT / substeps
        while t < t_end - 1e-12:
            vd, vdd = v_ref(t)
            F = tracker.update(v, vd, vdd, x=q)
            errors.append(np.linalg.norm(vd - v))

            def deriv(q_, v_, F=F):
                H, cor, G = self.reduced_model(q_, v_)
                return v_, np.linalg.solve(H, F - cor - G)

            for _ in range(substeps):  # RK4 with the force held (ZOH)
                k1 = deriv(q, v)
                k2 = deriv(q + h / 2 * k1[0], v + h / 2 * k1[1])
                k3 = deriv(q + h / 2 * k2[0], v + h / 2 * k2[1])
                k4 = deriv(q + h * k3[0], v + h * k3[1])
                q = q + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
                v = v + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
            t += DT
        return np.array(errors)


def _reference(t):
    vd = np.array([np.sin(t), 0.5 * np.cos(0.7 * t)])
    vdd = np.array([np.cos(t), -0.35 * np.sin(0.7 * t)])
    return vd, vdd


def test_adaptive_tracker_beats_proportional_on_unknown_plant() -> None:
    plant = _ToyPlant()
    err_adaptive = plant.simulate(AdaptiveTracker(2, TrackerGains(), DT), _reference)
    err_p = plant.simulate(ProportionalTracker(2, TrackerGains(), DT), _reference)
    err_ct = plant.simulate(ComputedTorqueTracker(2, plant, TrackerGains(), DT), _reference)
    tail = slice(-2500, None)  # last 5 s
    rms = {k: float(np.sqrt(np.mean(e[tail] ** 2))) for k, e in
           {"adaptive": err_adaptive, "p": err_p, "ct": err_ct}.items()}
    # The adaptive law learns the constant bias G and the feed-forward: clearly
    # better than pure feedback, and bounded (Lemma 3).
    assert rms["adaptive"] < 0.5 * rms["p"], rms
    assert np.all(np.isfinite(err_adaptive)) and err_adaptive.max() < 1.0
    # Exact computed torque is limited only by the 2 ms zero-order hold.
    assert rms["ct"] < 1e-3 and rms["ct"] < 0.05 * rms["adaptive"], rms


def test_larger_beta_tracks_tighter() -> None:
    """Lemma 3: the ultimate error ball shrinks as beta grows."""
    plant = _ToyPlant()
    tail = slice(-2500, None)
    rms = []
    for beta in (3.0, 30.0):
        err = plant.simulate(AdaptiveTracker(2, TrackerGains(beta=beta), DT), _reference)
        rms.append(float(np.sqrt(np.mean(err[tail] ** 2))))
    assert rms[1] < 0.5 * rms[0], rms


def test_batched_tracker_equals_loop_of_single_trackers() -> None:
    rng = np.random.default_rng(3)
    n_batch, steps = 6, 50
    batched = AdaptiveTracker(2, TrackerGains(), DT, batch_shape=(n_batch,))
    singles = [AdaptiveTracker(2, TrackerGains(), DT) for _ in range(n_batch)]
    for _ in range(steps):
        v, vd, vdd = (rng.normal(size=(n_batch, 2)) for _ in range(3))
        out = batched.update(v, vd, vdd)
        for i, trk in enumerate(singles):
            np.testing.assert_allclose(out[i], trk.update(v[i], vd[i], vdd[i]), atol=1e-13)


@pytest.mark.parametrize("r", [1, 2, 3])
def test_one_state_code_equals_the_batch_path(r: int) -> None:
    """The generated one-state law (12) and the numpy batch path are the same operations:
    force, Theta and norms agree to rounding through freezes and a reset, and the
    integer, list and float32 inputs the general path converts are taken too."""
    rng = np.random.default_rng(r)
    gains = TrackerGains(k=30.0, sigma=0.2, beta=7.0)
    one = AdaptiveTracker(r, gains, DT)
    batch = AdaptiveTracker(r, gains, DT, batch_shape=(1,))
    for k in range(120):
        v, vd, ad = (rng.normal(scale=3.0, size=r) for _ in range(3))
        hold = k % 11 in (4, 5)
        if k == 60:
            one.reset()
            batch.reset()
        F = one.update(v, vd, ad, freeze=hold)
        Fb = batch.update(v[None], vd[None], ad[None], freeze=np.array([hold]))
        assert F.shape == (r,) and F.dtype == np.float64
        np.testing.assert_allclose(F, Fb[0], rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(one.theta, batch.theta[0], rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(one.norms(), [n[0] for n in batch.norms()], rtol=1e-13)
    as_lists = AdaptiveTracker(r, gains, DT)
    as_arrays = AdaptiveTracker(r, gains, DT)
    for _ in range(3):
        ints = rng.integers(-3, 4, size=(3, r))
        np.testing.assert_array_equal(as_lists.update(*(list(a) for a in ints)),
                                      as_arrays.update(*ints.astype(float)))


def test_freeze_holds_adaptive_elements() -> None:
    trk = AdaptiveTracker(2, TrackerGains(), DT)
    args = (np.zeros(2), np.ones(2), np.ones(2))
    trk.update(*args)
    trk.update(*args)
    f_before = trk.f.copy()
    trk.update(*args, freeze=True)
    np.testing.assert_array_equal(trk.f, f_before)
    trk.update(*args)
    assert np.all(trk.f > f_before)
    trk.reset()
    assert trk.norms() == (0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"k": 0.0}, "gain k"),
        ({"sigma": -1.0}, "gain sigma"),
        ({"beta": float("nan")}, "gain beta"),
    ],
)
def test_bad_gains_are_refused(kwargs, match) -> None:
    with pytest.raises(NhInputError, match=match):
        TrackerGains(**kwargs)


def test_bad_inputs_are_refused_with_named_quantity() -> None:
    with pytest.raises(NhInputError, match="sample period"):
        AdaptiveTracker(2, TrackerGains(), dt=0.0)
    trk = AdaptiveTracker(2, TrackerGains(), DT)
    with pytest.raises(NhInputError, match="v_d has shape"):
        trk.update(np.zeros(2), np.zeros(3), np.zeros(2))
    with pytest.raises(NhInputError, match="vdot_d contains non-finite"):
        trk.update(np.zeros(2), np.zeros(2), np.array([np.inf, 0.0]))
    with pytest.raises(NhInputError, match="unknown tracker law"):
        make_tracker("pid", 2)
    with pytest.raises(NhInputError, match="needs a model"):
        make_tracker("computed_torque", 2)
