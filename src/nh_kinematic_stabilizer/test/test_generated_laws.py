"""The generated law code (_generated_laws.py) is current, and its scalar (math)
and batched (numpy) paths agree with each other and with the hand-derived laws
that preceded them (_hand_laws.py), including the z = 0 and 0/0 conventions."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from _hand_laws import HAND_LAWS
from nh_kinematic_stabilizer.laws import ChainedLaw, LawTerms, RhoExponential4, make_law

from nh_kinematic_stabilizer import _generated_laws

ROOT = Path(__file__).resolve().parents[3]  # the repository: tools/generate_laws.py

SPECS = [
    ("smooth_time_varying", {}),
    ("rho_exponential", {}),
    ("rho_exponential_4", {}),
    ("rho_exponential_4", {"delta": 0.0}),
    ("rho_exponential_4", {"omega": 0.4, "k1": 0.5, "alpha": 1.0, "k2": 3.0, "k3": 3.0,
                           "k4": 1.0, "delta": 0.3}),
]
IDS = ["smooth9", "rho3", "rho4", "rho4-delta0", "rho4-gentle"]


def _generator():
    spec = importlib.util.spec_from_file_location("generate_laws", ROOT / "tools/generate_laws.py")
    mod = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(mod)
    return mod


def test_generated_module_is_current() -> None:
    """Regenerate in memory: the committed file must be exactly what the generator writes."""
    # The generator is sympy (python3-sympy, a test_depend); the other tests here are not.
    pytest.importorskip("sympy")
    gen = _generator()
    text = Path(_generated_laws.__file__).read_text()
    assert gen.generate() == text, (
        "_generated_laws.py is stale: run ./nh python tools/generate_laws.py")
    assert "DO NOT EDIT" in text.splitlines()[0]


def _pair(spec) -> tuple[ChainedLaw, ChainedLaw]:
    name, params = spec
    return make_law(name, **params), HAND_LAWS[name](**params)


def _states(law: ChainedLaw, rng: np.random.Generator, n: int) -> np.ndarray:
    """Random directions with rho over 1e-3 .. 10, plus special points."""
    u = rng.normal(size=(n, law.chained_dim))
    lam = (1.0 / law.rho(u)) * np.logspace(-3, 1, n)
    z = u * lam[:, None] ** np.array(law.dilation, float)
    d = law.chained_dim
    special = np.zeros((4, d))
    special[1, 0] = 0.7  # only z1: rbar = 0 when delta = 0
    special[2, 1:] = [0.3, 0.2, 0.1][: d - 1]  # z1 = 0: w1 = 0 at t = 0
    special[3, d - 1] = -0.4
    return np.concatenate([z, special])


def _assert_terms(a: LawTerms, b: LawTerms, rtol: float = 1e-12) -> None:
    for x, y, what in zip(a, b, LawTerms._fields, strict=True):
        x, y = np.asarray(x), np.asarray(y)
        assert x.shape == y.shape, what
        assert np.all(np.isfinite(x)), what
        scale = np.abs(y).max() if y.size else 1.0
        np.testing.assert_allclose(x, y, rtol=rtol, atol=1e-14 * max(scale, 1.0), err_msg=what)


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_scalar_batched_and_hand_derived_agree(spec) -> None:
    law, hand = _pair(spec)
    rng = np.random.default_rng(11)
    z = _states(law, rng, 300)
    t = rng.uniform(0.0, 20.0, size=len(z))
    t[-4:] = 0.0
    batched = law.evaluate_full(t, z)
    _assert_terms(batched, hand.evaluate_full(t, z))
    err = np.abs(law.evaluate(t, z) - batched.w)  # rounding only, relative to rho's scale
    assert np.all(err <= 1e-13 * np.abs(batched.w) + 1e-15 * batched.rho[:, None])
    np.testing.assert_allclose(law.rho(z), batched.rho, rtol=1e-15)
    for i in range(len(z)):
        one = law.evaluate_full(float(t[i]), z[i])  # the scalar math path
        _assert_terms(one, LawTerms(*(np.asarray(f)[i] for f in batched)))
        np.testing.assert_allclose(law.evaluate(float(t[i]), z[i]), one.w, rtol=1e-13,
                                   atol=1e-15 * float(one.rho))
        assert law.rho(z[i]) == pytest.approx(float(one.rho), rel=1e-15, abs=0.0)


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_origin_convention(spec) -> None:
    """z = 0: w = 0, dw/dt = 0, drho = 0 and dw/dz the smooth linear part, both paths."""
    law, hand = _pair(spec)
    z0 = np.zeros(law.chained_dim)
    for t in (0.0, 1.3):
        one = law.evaluate_full(t, z0)
        many = law.evaluate_full(np.array([t, t]), np.zeros((2, law.chained_dim)))
        ref = hand.evaluate_full(t, z0)
        for terms in (one, LawTerms(*(np.asarray(f)[0] for f in many))):
            assert np.all(terms.w == 0.0) and np.all(terms.dw_dt == 0.0)
            assert terms.rho == 0.0 and np.all(terms.drho_dz == 0.0)
            np.testing.assert_array_equal(terms.dw_dz, ref.dw_dz)


def test_scalar_path_types_and_independent_buffers() -> None:
    """One state gives the same shapes and dtypes as before; the stabilizer edits
    w, dw/dz and dw/dt in place, which must not touch one another."""
    law = make_law("rho_exponential_4")
    terms = law.evaluate_full(0.4, np.array([0.3, -0.2, 0.5, 0.1]))
    assert [np.shape(f) for f in terms] == [(2,), (2, 4), (2,), (), (4,)]
    assert all(np.asarray(f).dtype == np.float64 for f in terms)
    before = [np.array(f, copy=True) for f in terms]
    terms.w[1] = 99.0
    terms.dw_dz[1, :] *= 2.0
    terms.dw_dt[1] = -99.0
    np.testing.assert_array_equal(terms.rho, before[3])
    np.testing.assert_array_equal(terms.drho_dz, before[4])
    np.testing.assert_array_equal(terms.dw_dz[0], before[1][0])
    np.testing.assert_array_equal(terms.w[0], before[0][0])


def test_array_coefficients_take_the_batched_path() -> None:
    """Per-start coefficient arrays (the car law search): one law per row of z."""

    class PerStart(RhoExponential4):
        def __init__(self) -> None:
            super().__init__()
            self.k1 = np.array([1.0, 0.5])
            self.omega = np.array([1.0, 0.4])

    law = PerStart()
    z = np.array([[0.3, -0.2, 0.5, 0.1], [0.3, -0.2, 0.5, 0.1]])
    got = law.evaluate_full(1.1, z)
    assert got.w.shape == (2, 2)
    for i, (k1, om) in enumerate(((1.0, 1.0), (0.5, 0.4))):
        ref = make_law("rho_exponential_4", k1=k1, omega=om).evaluate_full(1.1, z[i])
        np.testing.assert_allclose(got.w[i], ref.w, rtol=1e-14)
        np.testing.assert_allclose(got.dw_dz[i], ref.dw_dz, rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_extreme_scales_do_not_raise(spec) -> None:
    """The scalar path overflows to inf like numpy (no OverflowError from a float
    ``**``): at rho = 1e-30 or 1e30 it returns, and agrees with numpy where both are
    finite (which entries overflow may differ: the evaluation orders differ)."""
    law, _ = _pair(spec)
    u = np.array([0.3, -0.2, 0.5, 0.1][: law.chained_dim])
    with np.errstate(all="ignore"):
        for lam in (1e-30, 1e30):
            z = u * lam ** np.array(law.dilation, float)
            one = law.evaluate_full(0.7, z)
            many = law.evaluate_full(np.array([0.7]), z[None])
            for a, b in zip(one, many, strict=True):
                a, b = np.asarray(a), np.asarray(b)[0]
                both = np.isfinite(a) & np.isfinite(b)
                np.testing.assert_allclose(a[both], b[both], rtol=1e-12)


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_rates_along_the_motion(spec) -> None:
    """The generated ``rate`` code (the stabilizer's path) equals the hand-derived
    Jacobians contracted with the chained field (ChainedLaw's default ``_rate_parts``),
    one state and batched, and a central difference of w and rho along the motion
    ``(t, z) -> (t + h, z + h f(z, m))``."""
    law, hand = _pair(spec)
    rng = np.random.default_rng(5)
    d = law.chained_dim
    z = _states(law, rng, 200)[:-4]  # away from z = 0, where the law is not differentiable
    z = z[law.rho(z) > 1e-2]
    m = rng.normal(size=(len(z), 2))
    t = rng.uniform(0.0, 20.0, size=len(z))
    zs, ms = [z[:, k] for k in range(d)], [m[:, 0], m[:, 1]]
    batched = np.array(law._rate_parts(t, zs, ms))
    np.testing.assert_allclose(batched, np.array(hand._rate_parts(t, zs, ms)), rtol=1e-11,
                               atol=1e-13 * np.abs(batched).max())
    for i in range(0, len(z), 7):
        one = law._rate_parts(float(t[i]), z[i].tolist(), m[i].tolist())
        assert all(type(v) is float for v in one)
        np.testing.assert_allclose(one, batched[:, i], rtol=1e-12, atol=1e-14)
        field = np.array([m[i, 0], m[i, 1], *(z[i, 1:-1] * m[i, 0])])
        h = 1e-6 * float(law.rho(z[i]))

        def at(s: float, i: int = i, field: np.ndarray = field) -> np.ndarray:
            zz = z[i] + s * field
            return np.array([*law.evaluate(t[i] + s, zz), law.rho(zz)])

        fd = (at(h) - at(-h)) / (2 * h)
        exact = np.array([one[2] + one[4], one[3] + one[5], one[7]])
        np.testing.assert_allclose(exact, fd, rtol=1e-5, atol=1e-6 * np.abs(exact).max())
