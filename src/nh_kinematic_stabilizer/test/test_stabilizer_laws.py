"""Chained-form laws and the kinematic stabilizer: homogeneity, derivatives,
smoothing, saturation, convergence and bad input.

Size: one test module per public class pair (laws + the stabilizer built on
them), sharing the state samplers of ``_core_helpers``; each section is a
property of the formulas in laws.py/stabilizer.py's docstrings.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from _core_helpers import CASE_IDS, SYSTEM_CASES, build, d5, rk4, sample_states, xdot_of
from nh_kinematic_stabilizer.laws import (
    LAW_NAMES,
    ChainedLaw,
    default_law_name,
    make_law,
)
from nh_kinematic_stabilizer.stabilizer import KinematicStabilizer, smooth_clip, smoothstep
from nh_kinematics.errors import NhInputError, SingularStateError

from nh_kinematics import chained_vector_field, make_system

SEED = 7

RHO_LAWS = [
    ("rho_exponential", {}),
    ("rho_exponential_4", {}),
    ("rho_exponential_4", {"delta": 0.0}),  # the literal candidate of method.md
]
#: a gentler, slower member of the four-state family (issue #15's car law search)
GENTLE_4 = ("rho_exponential_4", {"omega": 0.4, "k1": 0.5, "alpha": 1.0,
                                  "k2": 3.0, "k3": 3.0, "k4": 1.0})
ALL_LAWS = [*RHO_LAWS, ("smooth_time_varying", {}), GENTLE_4]
LAW_IDS = ["rho3", "rho4", "rho4-delta0", "smooth9", "rho4-gentle-omega"]


def _law(spec: tuple[str, dict[str, float]]) -> ChainedLaw:
    return make_law(spec[0], **spec[1])


def _dilate(law: ChainedLaw, z: np.ndarray, lam: float | np.ndarray) -> np.ndarray:
    return z * np.asarray(lam)[..., None] ** np.array(law.dilation, float)


def _random_z(law: ChainedLaw, rng: np.random.Generator, n: int) -> np.ndarray:
    """Points with rho spread over 1e-3 .. 10 in random directions."""
    u = rng.normal(size=(n, law.chained_dim))
    u = _dilate(law, u, 1.0 / law.rho(u))  # rho(u) = 1
    return _dilate(law, u, np.logspace(-3, 1, n))


# ----------------------------------------------------------------- homogeneity
@pytest.mark.parametrize("spec", RHO_LAWS, ids=LAW_IDS[:3])
def test_rho_laws_are_degree_one_and_closed_loop_degree_zero(spec) -> None:
    """w(t, D_l z) = l w(t, z) (degree one) and f(t, D_l z) = D_l f(t, z) (degree zero)."""
    law = _law(spec)
    rng = np.random.default_rng(SEED)
    z = _random_z(law, rng, 200)
    t = rng.uniform(0, 20, size=200)
    lam = np.exp(rng.uniform(-4, 4, size=200))
    zl = _dilate(law, z, lam)
    np.testing.assert_allclose(law.rho(zl), lam * law.rho(z), rtol=1e-13)
    np.testing.assert_allclose(
        law.evaluate(t, zl), lam[:, None] * law.evaluate(t, z), rtol=1e-11, atol=1e-300
    )
    f, fl = law.closed_loop(t, z), law.closed_loop(t, zl)
    np.testing.assert_allclose(fl, _dilate(law, f, lam), rtol=1e-11, atol=1e-300)


def test_smooth_law_is_not_homogeneous() -> None:
    """Control: the same check rejects law (9), so it can fail."""
    law = make_law("smooth_time_varying")
    z = np.array([0.3, -0.2, 0.5])
    lam = 3.0
    assert not np.allclose(law.evaluate(1.0, _dilate(law, z, lam)), lam * law.evaluate(1.0, z))


def _closed_loop_rk4(
    law: ChainedLaw, z0: np.ndarray, T: float, dt: float, t0: float = 0.0, sample_every: int = 0
) -> tuple[np.ndarray, list[np.ndarray]]:
    samples: list[np.ndarray] = [law.rho(z0)]
    count = [0]

    def rec(t: float, z: np.ndarray) -> None:
        count[0] += 1
        if sample_every and count[0] % sample_every == 0:
            samples.append(law.rho(z))

    z = rk4(lambda t, z: law.closed_loop(t, z), t0, z0, dt, int(round(T / dt)), rec)
    return z, samples


@pytest.mark.parametrize("spec", RHO_LAWS, ids=LAW_IDS[:3])
def test_dilated_start_gives_dilated_trajectory(spec) -> None:
    law = _law(spec)
    rng = np.random.default_rng(SEED + 1)
    z0 = _random_z(law, rng, 6)
    lam = np.array([1e-3, 0.1, 0.7, 2.0, 25.0, 1e3])
    zT, _ = _closed_loop_rk4(law, z0, 8.0, 2e-3, t0=0.4)
    zTl, _ = _closed_loop_rk4(law, _dilate(law, z0, lam), 8.0, 2e-3, t0=0.4)
    scale = _dilate(law, np.ones_like(z0), lam) * law.rho(z0)[:, None] ** np.array(law.dilation)
    err = np.abs(zTl - _dilate(law, zT, lam)) / scale
    assert err.max() < 1e-10


# ----------------------------------------------------------------- jacobians
@pytest.mark.parametrize("spec", ALL_LAWS, ids=LAW_IDS)
def test_law_jacobians_match_finite_differences(spec) -> None:
    law = _law(spec)
    rng = np.random.default_rng(SEED + 2)
    z = _random_z(law, rng, 400)
    t = rng.uniform(0, 10, size=len(z))
    # stencils away from the origin and from w1 = 0 (the kink of |w1| when delta = 0,
    # a curvature of scale delta*rho otherwise; checked against mpmath separately)
    keep = (law.rho(z) > 0.05) & (np.abs(law.evaluate(t, z)[:, 0]) > 0.3 * law.rho(z))
    z, t = z[keep], t[keep]
    assert len(z) > 50
    J, dt = law.jacobian(t, z)
    eye = np.eye(law.chained_dim)
    for j in range(law.chained_dim):
        h = 1e-4 * law.rho(z)[:, None] ** law.dilation[j]  # step in the coordinate's scale
        fd = d5(lambda s, j=j, h=h: law.evaluate(t, z + s * h * eye[j]), 1.0) / h
        np.testing.assert_allclose(J[..., j], fd, rtol=1e-7, atol=1e-8 * np.abs(fd).max())
        fdr = d5(lambda s, j=j, h=h: law.rho(z + s * h * eye[j])[:, None], 1.0) / h
        np.testing.assert_allclose(law.rho_gradient(z)[:, j], fdr[:, 0], rtol=1e-7, atol=1e-10)
    fd_t = d5(lambda s: law.evaluate(t + s, z), 1e-3)
    np.testing.assert_allclose(dt, fd_t, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("spec", ALL_LAWS, ids=LAW_IDS)
def test_laws_at_origin_are_zero_and_finite(spec) -> None:
    law = _law(spec)
    z0 = np.zeros(law.chained_dim)
    for t in (0.0, 1.3, np.array([0.0, 2.0, 4.0])):
        w = law.evaluate(t, z0)
        J, dt = law.jacobian(t, z0)
        assert np.all(w == 0.0) and np.all(np.isfinite(J)) and np.all(dt == 0.0)
    assert law.rho(z0) == 0.0 and np.all(law.rho_gradient(z0) == 0.0)
    tiny = _dilate(law, np.ones(law.chained_dim), 1e-30)
    assert np.all(np.isfinite(law.evaluate(0.7, tiny)))


# ------------------------------------------------------------ vdot_d vs FD
def _stab_cases():
    for case, cid in zip(SYSTEM_CASES, CASE_IDS, strict=True):
        names = (
            ["rho_exponential", "smooth_time_varying"]
            if case[0] != "car"
            else ["rho_exponential_4"]
        )
        for ln in names:
            yield pytest.param(case, ln, id=f"{cid}-{ln}")
    yield pytest.param(SYSTEM_CASES[2], "rho_exponential_4:0", id="car-paper-delta0")


def _make_stab(case, law_name: str, **kw) -> KinematicStabilizer:
    sysm = build(case)
    if law_name.endswith(":0"):
        return KinematicStabilizer(sysm, make_law(law_name[:-2], delta=0.0), **kw)
    return KinematicStabilizer(sysm, law_name, **kw)


def _fd_vdot(
    stab: KinematicStabilizer, t: np.ndarray, x: np.ndarray, v: np.ndarray, h: float
) -> np.ndarray:
    """Central difference of v_d(t, x) along (t + s, x + s R(x) v) (4th order)."""
    xd = xdot_of(stab.system, x, v)
    return d5(lambda s: stab.compute(t + s, x + s * xd, v).v_d, h)


def _rel_err(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(a - b).max(-1) / np.maximum(np.abs(b).max(-1), 1e-12)


@pytest.mark.parametrize(("case", "law_name"), list(_stab_cases()))
def test_vdot_matches_finite_differences_outside_ball(case, law_name: str) -> None:
    stab = _make_stab(case, law_name)
    rng = np.random.default_rng(SEED + 3)
    x = sample_states(stab.system, rng, 60, scale=0.8)
    v = rng.normal(size=(60, 2))
    t = rng.uniform(0, 10, size=60)
    out = stab.compute(t, x, v)
    keep = out.rho > 10 * stab.eps
    assert keep.sum() > 50
    fd = _fd_vdot(stab, t, x, v, 1e-4)
    assert np.all(np.isfinite(out.vdot_d))
    err = _rel_err(out.vdot_d[keep], fd[keep])
    assert err.max() < 1e-6, err.max()


@pytest.mark.parametrize(("case", "law_name"), list(_stab_cases()))
def test_vdot_matches_finite_differences_in_smoothing_shell(case, law_name: str) -> None:
    """eps chosen so that eps/2 < rho < eps: s and s' are both active."""
    rng = np.random.default_rng(SEED + 4)
    sysm = build(case)
    x = sample_states(sysm, rng, 20, scale=0.05)
    v = rng.normal(size=(20, 2))
    t = rng.uniform(0, 10, size=20)
    base = _make_stab(case, law_name, eps=1e-3)
    rho = base.compute(t, x, v).rho
    for i in range(len(x)):
        stab = _make_stab(case, law_name, eps=float(rho[i]) / rng.uniform(0.55, 0.95))
        out = stab.compute(t[i], x[i], v[i])
        assert out.inside_ball and 0.0 < np.abs(out.v_d).max()
        h = 1e-5 * stab.eps
        fd = _fd_vdot(stab, t[i], x[i], v[i] * 1.0, h / max(1.0, float(np.abs(v[i]).max())))
        assert _rel_err(out.vdot_d, fd) < 1e-6


def test_vdot_with_active_z2_saturation() -> None:
    """Hopping with a short leg and space robot near th2 limits: saturation engaged."""
    rng = np.random.default_rng(SEED + 5)
    for name, xs in (
        ("hopping", [[2.5, 1.0, 0.4], [-3.0, -1.0, 0.6], [1.0, 2.0, 0.3]]),
        ("space", [[2.0, 1.0, 0.3], [-2.0, 1.0, 2.8], [1.5, -1.0, 0.25]]),
    ):
        stab = KinematicStabilizer(make_system(name))
        x = np.array(xs)
        v = rng.normal(size=(3, 2))
        saturated = 0
        for t in np.linspace(0, 6, 13):
            tt = np.full(3, t)
            out = stab.compute(tt, x, v)
            w_raw = stab.law.evaluate(tt, out.z)
            saturated += int(np.count_nonzero(np.abs(out.w[:, 1] - w_raw[:, 1]) > 1e-3))
            fd = _fd_vdot(stab, tt, x, v, 1e-4)
            assert np.all(_rel_err(out.vdot_d, fd) < 1e-6)
        assert saturated >= 5, name  # the saturation really was engaged


# ----------------------------------------------------------------- smoothing
def test_smoothstep_is_c2_blend() -> None:
    eps = 2e-3
    rho = np.linspace(0, 2 * eps, 4001)
    s, ds = smoothstep(rho, eps)
    assert np.all(s[rho <= eps / 2] == 0.0) and np.all(s[rho >= eps] == 1.0)
    assert np.all(np.diff(s) >= 0.0)
    inner = (rho > 0.52 * eps) & (rho < 0.98 * eps)
    h = 1e-9
    fd = (smoothstep(rho + h, eps)[0] - smoothstep(rho - h, eps)[0]) / (2 * h)
    np.testing.assert_allclose(ds[inner], fd[inner], rtol=1e-5)
    # C^1 / C^2 at the joins: s' and s'' vanish there
    for edge in (eps / 2, eps):
        assert smoothstep(np.array(edge), eps)[1] == 0.0
        dsp = smoothstep(np.array(edge + 1e-7 * eps), eps)[1]
        dsm = smoothstep(np.array(edge - 1e-7 * eps), eps)[1]
        assert abs(dsp) + abs(dsm) < 1e-8 / eps


@pytest.mark.parametrize("name", ["two_wheel", "car", "hopping", "space"])
def test_smoothing_regions(name: str) -> None:
    sysm = make_system(name)
    stab = KinematicStabilizer(sysm, eps=1e-2)
    rng = np.random.default_rng(SEED + 6)
    x = np.concatenate([sample_states(sysm, rng, 40, scale=sc) for sc in np.logspace(-9, -1, 10)])
    v = rng.normal(size=(400, 2))
    out = stab.compute(1.7, x, v)
    w_star = stab.chained_input(1.7, out.z)
    v_star = (sysm.chained_input_matrix(x) @ w_star[..., None])[..., 0]
    outside = out.rho > stab.eps
    inner = out.rho <= stab.eps / 2
    assert outside.any() and inner.any()
    np.testing.assert_allclose(out.v_d[outside], v_star[outside], rtol=1e-14, atol=1e-15)
    assert np.all(out.v_d[inner] == 0.0) and np.all(out.vdot_d[inner] == 0.0)
    assert np.array_equal(out.inside_ball, out.rho <= stab.eps)
    # continuity: along a ray through the shell, v_d changes by O(step)
    z_dir = sysm.goal + 0.5 * (x[0] - sysm.goal)
    xs = sysm.goal + np.linspace(0, 1, 2001)[:, None] * (z_dir - sysm.goal)
    vd = stab.compute(1.7, xs, np.zeros(2)).v_d
    jumps = np.abs(np.diff(vd, axis=0)).max()
    assert jumps < 50 * np.abs(vd).max() / 2000 + 1e-12


def test_w_output_reproduces_v_d() -> None:
    sysm = make_system("car")
    stab = KinematicStabilizer(sysm)
    rng = np.random.default_rng(SEED + 7)
    x = sample_states(sysm, rng, 20)
    out = stab.compute(0.5, x, rng.normal(size=(20, 2)))
    np.testing.assert_allclose(sysm.velocity_from_chained(x, out.w), out.v_d, rtol=1e-13)


# ----------------------------------------------------------------- saturation
def test_smooth_clip() -> None:
    lo, hi, sl, sh = -0.1, 0.3, 0.05, 0.15
    tau = np.linspace(-2, 2, 40001)
    c, dc = smooth_clip(tau, lo, hi, sl, sh)
    band = (tau >= lo + sl) & (tau <= hi - sh)
    assert np.all(c[band] == tau[band])
    # strictly inside mathematically; tanh rounds to 1 only 19 soft-widths past the band
    assert np.all((c >= lo) & (c <= hi)) and np.all(np.diff(c) >= 0)
    near = np.abs(tau) < 0.5
    assert np.all((c[near] > lo) & (c[near] < hi))
    h = 1e-7
    fd = (smooth_clip(tau + h, lo, hi, sl, sh)[0] - smooth_clip(tau - h, lo, hi, sl, sh)[0]) / (
        2 * h
    )
    np.testing.assert_allclose(dc, fd, atol=1e-6)
    # scalar path agrees with the array path
    for tv in (-1.0, -0.07, 0.0, 0.2, 0.9):
        cs, ds = smooth_clip(np.float64(tv), lo, hi, sl, sh)
        ca, da = smooth_clip(np.array([tv]), lo, hi, sl, sh)
        assert cs == pytest.approx(ca[0], abs=1e-15) and ds == pytest.approx(da[0], abs=1e-15)
    assert smooth_clip(np.array([5.0]), -math.inf, math.inf, 1.0, 1.0)[0][0] == 5.0


@pytest.mark.parametrize(
    ("name", "x0"),
    [
        ("space", [1.0, 0.5, 1.0]),
        ("space", [-2.0, 1.5, 2.5]),
        ("space", [3.0, -2.0, 0.3]),
        ("hopping", [3.0, 1.0, 0.5]),
        ("hopping", [-4.0, 2.0, 0.2]),
    ],
)
def test_saturation_keeps_chart_and_converges(name: str, x0: list[float]) -> None:
    """Kinematic closed loop xdot = R v_d from large starts: z2 stays in its interval."""
    sysm = make_system(name)
    stab = KinematicStabilizer(sysm, eps=1e-9)
    lo, hi = stab.z2_interval
    z2_seen: list[float] = []
    margin_seen: list[float] = []

    def f(t: float, x: np.ndarray) -> np.ndarray:
        out = stab.compute(t, x, np.zeros(2))
        z2_seen.append(float(out.z[1]))
        margin_seen.append(float(sysm.chart_margin(x)))
        return xdot_of(sysm, x, out.v_d)

    x0a = np.array(x0)
    rho0 = float(stab.compute(0.0, x0a, np.zeros(2)).rho)
    xT = rk4(f, 0.0, x0a, 0.02, 3000)
    rhoT = float(stab.compute(60.0, xT, np.zeros(2)).rho)
    z2_start = float(sysm.chained_coordinates(x0a)[1])
    assert max(z2_seen) <= max(hi, z2_start) + 1e-12 and min(z2_seen) >= lo - 1e-12
    assert min(margin_seen) > 0.05
    assert rhoT < 0.05 * rho0


# ----------------------------------------------------------------- convergence
def _rates(
    law: ChainedLaw,
    n: int = 40,
    T: float = 60.0,
    dt: float = 0.01,
    window: tuple[float, float] = (20.0, 60.0),
    rho_max: float = 10.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """40 seeded starts with rho0 log-spaced in [1e-3, rho_max]; rate = -slope of log rho
    (least squares over ``window``); also the overshoot max rho / rho0 and rho(T)/rho0."""
    rng = np.random.default_rng(SEED + 8)
    u = rng.normal(size=(n, law.chained_dim))
    z0 = _dilate(law, _dilate(law, u, 1.0 / law.rho(u)), np.logspace(-3, math.log10(rho_max), n))
    every = 10
    _, samples = _closed_loop_rk4(law, z0, T, dt, sample_every=every)
    rho = np.array(samples)  # [time, start]
    ts = np.arange(len(samples)) * dt * every
    sel = (ts >= window[0]) & (ts <= window[1])
    slope = np.polyfit(ts[sel], np.log(rho[sel]), 1)[0]
    return -slope, rho.max(0) / rho[0], rho[-1] / rho[0]


RATE_EXPECT = {"rho_exponential": 0.12, "rho_exponential_4": 0.17}


@pytest.mark.parametrize("spec", RHO_LAWS, ids=LAW_IDS[:3])
def test_rho_exponential_rate_is_uniform(spec) -> None:
    law = _law(spec)
    rate, overshoot, final = _rates(law)
    med = float(np.median(rate))
    assert np.all(np.abs(rate / med - 1.0) < 0.2), (rate.min(), rate.max())
    assert med == pytest.approx(RATE_EXPECT[spec[0]], rel=0.1)  # 0.1205 and 0.169-0.172
    assert np.all(final < 1e-2)
    assert overshoot.max() < (1.3 if spec[0] == "rho_exponential" else 3.2)  # 1.198, 2.84


def test_smooth_law_is_much_slower() -> None:
    """Same 40 starts (rho0 in [1e-3, 1]): after 60 s law (9) is far behind law (10)."""
    fast, slow = make_law("rho_exponential"), make_law("smooth_time_varying")
    _, _, final_fast = _rates(fast, rho_max=1.0)
    _, _, final_slow = _rates(slow, rho_max=1.0)
    big = np.logspace(-3, 0, 40) >= 0.1
    assert np.median(final_slow[big]) > 20 * np.median(final_fast[big])
    assert np.all(final_fast < 1e-2)


def test_smooth_law_is_only_local() -> None:
    """Law (9) escapes in finite time from a moderate start; (10) from the same start decays."""
    z0 = np.array([2.06264314, -0.0217713, -5.06498282])  # rho0 = 2.57
    slow, fast = make_law("smooth_time_varying"), make_law("rho_exponential")
    z, t, dt = z0.copy(), 0.0, 1e-3
    while t < 2.0 and slow.rho(z) < 1e3:
        z = rk4(lambda t, z: slow.closed_loop(t, z), t, z, dt, 1)
        t += dt
    assert slow.rho(z) >= 1e3 and t < 1.0
    zf = rk4(lambda t, z: fast.closed_loop(t, z), 0.0, z0, 1e-2, 2000)
    assert fast.rho(zf) < 0.2 * fast.rho(z0)


@pytest.mark.parametrize("case", SYSTEM_CASES, ids=CASE_IDS)
def test_system_closed_loop_follows_chained_closed_loop(case) -> None:
    """xdot = R(x) v_d exactly: z(x(t)) equals the chained closed loop from z(x0)."""
    sysm = build(case)
    stab = KinematicStabilizer(sysm, eps=1e-12)
    rng = np.random.default_rng(SEED + 9)
    x0 = sample_states(sysm, rng, 8, scale=0.1)
    zero = np.zeros((8, 2))
    xT = rk4(lambda t, x: xdot_of(sysm, x, stab.compute(t, x, zero).v_d), 0.0, x0, 0.01, 1000)
    # reference: the chained form driven by the same (z2-saturated) law, w** = chained_input
    zT = rk4(
        lambda t, z: chained_vector_field(z, stab.chained_input(t, z)),
        0.0,
        sysm.chained_coordinates(x0),
        0.01,
        1000,
    )
    rho0 = stab.law.rho(sysm.chained_coordinates(x0))
    np.testing.assert_allclose(sysm.chained_coordinates(xT), zT, atol=1e-7 * float(rho0.max()))
    assert np.all(stab.law.rho(zT) < 0.6 * rho0)


# ----------------------------------------------------------------- bad input
def test_stabilizer_rejects_bad_configuration() -> None:
    sysm = make_system("two_wheel")
    for eps in (0.0, -1e-3, float("nan"), float("inf")):
        with pytest.raises(NhInputError, match="eps="):
            KinematicStabilizer(sysm, eps=eps)
    with pytest.raises(NhInputError, match="singular_margin"):
        KinematicStabilizer(sysm, singular_margin=-1.0)
    with pytest.raises(NhInputError, match="chained_dim 4, the system needs 3"):
        KinematicStabilizer(sysm, law="rho_exponential_4")
    with pytest.raises(NhInputError, match="unknown law 'fast'"):
        KinematicStabilizer(sysm, law="fast")
    with pytest.raises(NhInputError, match="Hurwitz"):
        make_law("rho_exponential_4", k2=1.0, k3=1.0, k4=6.0)
    with pytest.raises(NhInputError, match="alpha"):
        make_law("rho_exponential_4", alpha=-1.0)
    with pytest.raises(NhInputError, match="bad parameters"):
        make_law("rho_exponential", k1=2.0)
    assert default_law_name(3) == "rho_exponential" and default_law_name(4) == "rho_exponential_4"
    assert set(LAW_NAMES) == {"rho_exponential", "smooth_time_varying", "rho_exponential_4"}
    with pytest.raises(NhInputError):
        default_law_name(5)


@pytest.mark.parametrize(
    ("name", "x", "match"),
    [
        ("car", (0.0, 0.0, math.pi / 2, 0.0), "theta=1.5707963"),
        ("car", (0.0, 0.0, 0.0, -math.pi / 2), "phi=-1.5707963"),
        ("hopping", (0.0, 0.0, 0.0), "r=0"),
        ("hopping", (0.0, 0.0, 5e-4), "r=0.0005"),  # inside singular_margin
        ("space", (0.0, 0.0, 0.0), "th2=0"),
        ("space", (0.0, 0.0, math.pi), "th2=3.1415927"),
    ],
)
def test_compute_raises_on_singular_states(name: str, x: tuple[float, ...], match: str) -> None:
    stab = KinematicStabilizer(make_system(name))
    with pytest.raises(SingularStateError, match=rf"{name}: {match}"):
        stab.compute(0.0, x, np.zeros(2))


def test_compute_rejects_malformed_input() -> None:
    stab = KinematicStabilizer(make_system("hopping"))
    with pytest.raises(NhInputError, match="x has length 2, expected 3"):
        stab.compute(0.0, [1.0, 2.0], [0.0, 0.0])
    with pytest.raises(NhInputError, match="v must be finite"):
        stab.compute(0.0, [0.0, 0.0, 1.0], [np.nan, 0.0])
    with pytest.raises(NhInputError, match="t must be finite"):
        stab.compute(float("nan"), [0.0, 0.0, 1.0], [0.0, 0.0])
    with pytest.raises(NhInputError, match="z has length 2"):
        make_law("rho_exponential").evaluate(0.0, [1.0, 2.0])


def test_batch_and_time_broadcasting() -> None:
    sysm = make_system("space")
    stab = KinematicStabilizer(sysm)
    rng = np.random.default_rng(SEED + 10)
    x = sample_states(sysm, rng, 6).reshape(2, 3, 3)
    v = rng.normal(size=(2, 3, 2))
    t = rng.uniform(0, 5, size=(2, 3))
    out = stab.compute(t, x, v)
    assert out.v_d.shape == (2, 3, 2) and out.rho.shape == (2, 3) and out.z.shape == (2, 3, 3)
    for i in np.ndindex(2, 3):
        one = stab.compute(float(t[i]), x[i], v[i])
        for a, b in zip(one, out, strict=True):
            np.testing.assert_allclose(a, b[i], rtol=1e-13, atol=1e-15)
    # one state, many times
    many = stab.compute(np.array([0.0, 1.0, 2.0]), x[0, 0], v[0, 0])
    assert many.v_d.shape == (3, 2)
    np.testing.assert_allclose(many.v_d[1], stab.compute(1.0, x[0, 0], v[0, 0]).v_d, rtol=1e-14)


@pytest.mark.parametrize(("case", "law_name"), list(_stab_cases()))
def test_one_state_path_equals_the_batch_path(case, law_name: str) -> None:
    """compute is written once by component: Python floats with ``math`` for one state,
    numpy for a batch.  Rows of a batch over every region (outside the ball, the
    smoothing shell, the inner ball, the goal itself, a time scale) equal one state."""
    rng = np.random.default_rng(SEED + 12)
    for scale, eps, time_scale in ((0.8, 1e-3, 1.0), (0.05, 0.05, 2.0), (1e-3, 0.5, 1.0)):
        stab = _make_stab(case, law_name, eps=eps, time_scale=time_scale)
        x = sample_states(stab.system, rng, 12, scale=scale)
        x[0] = stab.system.goal
        v = rng.normal(size=(12, 2))
        t = rng.uniform(0, 10, size=12)
        out = stab.compute(t, x, v)
        parts = stab.system.chained_parts(x[1], v[1])
        assert all(type(c) is float for c in (*parts.z, *parts.w))  # the math path
        for i in range(12):
            one = stab.compute(float(t[i]), x[i], v[i])
            for name, a, b in zip(one._fields, one, out, strict=True):
                np.testing.assert_allclose(a, b[i], rtol=1e-12, atol=1e-14, err_msg=name)


def test_one_state_at_the_chart_edge_behaves_like_a_batch() -> None:
    """Python floats raise where numpy gives inf (rdot / (2 mu r^2) at a leg r = 1e-170,
    inside the chart r > 0 when no singular margin is asked): the one-state path then
    falls back to numpy, so the node sees the same non-finite output as a batch (and its
    guard answers STATUS_INVALID_STATE)."""
    stab = KinematicStabilizer(make_system("hopping"), singular_margin=0.0, z2_margin=0.0)
    x, v = np.array([0.0, 0.0, 1e-170]), np.array([0.3, 1.0])
    with np.errstate(all="ignore"):
        one = stab.compute(0.5, x, v)
        many = stab.compute(0.5, x[None], v[None])
    for name, a, b in zip(one._fields, one, many, strict=True):
        np.testing.assert_array_equal(np.isfinite(a), np.isfinite(b[0]), err_msg=name)
    assert not np.all(np.isfinite(one.vdot_d))


def test_four_state_omega_is_the_time_scale() -> None:
    """With delta = 0, omega with (k1, alpha) scaled by it is the stabilizer's time scale a:
    ``w(t, z; a k1, a alpha, omega = a) = a w(a t, z; k1, alpha, 1)``, with Jacobians.
    (With delta > 0 the regulariser delta rho of |w1|_d is not scaled: w2 differs.)"""
    a = 0.3
    base = make_law("rho_exponential_4", delta=0.0)
    fast = make_law("rho_exponential_4", k1=a * base.k1, alpha=a * base.alpha, omega=a,
                    delta=0.0)
    soft = make_law("rho_exponential_4", k1=a * base.k1, alpha=a * base.alpha, omega=a)
    rng = np.random.default_rng(SEED + 11)
    z = _random_z(base, rng, 50)
    t = rng.uniform(0, 30, size=len(z))
    np.testing.assert_allclose(fast.evaluate(t, z), a * base.evaluate(a * t, z), rtol=1e-13,
                               atol=1e-15)
    # w1 differs only through delta^12 rho^12 inside rbar
    np.testing.assert_allclose(soft.evaluate(t, z)[:, 0], fast.evaluate(t, z)[:, 0], rtol=1e-6)
    assert np.abs(soft.evaluate(t, z)[:, 1] - fast.evaluate(t, z)[:, 1]).max() > 1e-3
    (Jf, dtf), (Jb, dtb) = fast.jacobian(t, z), base.jacobian(a * t, z)
    np.testing.assert_allclose(Jf, a * Jb, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(dtf, a * a * dtb, rtol=1e-12, atol=1e-14)
    sysm = make_system("car")
    x = np.array([0.8, -0.5, 0.3, 0.2])
    v = np.array([0.2, -0.1])
    via_scale = KinematicStabilizer(sysm, base, time_scale=a).compute(7.0, x, v)
    via_omega = KinematicStabilizer(sysm, fast).compute(7.0, x, v)
    np.testing.assert_allclose(via_omega.v_d, via_scale.v_d, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(via_omega.vdot_d, via_scale.vdot_d, rtol=1e-12, atol=1e-15)
