"""Kinematic descriptions checked symbolically (sympy): the chained forms, constraint
and actuator maps derived independently, exactly, and compared with the numpy code."""

from __future__ import annotations

import numpy as np
import pytest

# python3-sympy is a test_depend; a Python without it (e.g. a minimal ROS install)
# skips this module.
pytest.importorskip("sympy")

import sympy as sp
from _core_helpers import sample_states

from nh_kinematics import SYSTEM_NAMES, make_system

RNG_SEED = 20240601  # test_kinematics.py's seed: the draws these tests always used


def _symbolic_system(name: str):
    """Independent symbolic R(x), z(x), Tm(x), goal and coordinates for each system."""
    if name == "two_wheel":
        x, y, th, xg, yg, tg = sp.symbols("x y theta x_g y_g theta_g", real=True)
        q, goal = [x, y, th], [xg, yg, tg]
        xl = sp.cos(tg) * (x - xg) + sp.sin(tg) * (y - yg)
        yl = -sp.sin(tg) * (x - xg) + sp.cos(tg) * (y - yg)
        tl = th - tg
        R = sp.Matrix([[-sp.sin(th), 0], [sp.cos(th), 0], [0, 1]])
        z3 = xl * sp.cos(tl) + yl * sp.sin(tl)
        z = sp.Matrix([tl, -xl * sp.sin(tl) + yl * sp.cos(tl), z3])
        Tm = sp.Matrix([[z3, 1], [1, 0]])
        return q, goal, {}, R, z, Tm
    if name == "car":
        x, y, th, ph, xg, yg, tg = sp.symbols("x y theta phi x_g y_g theta_g", real=True)
        l = sp.Symbol("l", positive=True)
        q, goal = [x, y, th, ph], [xg, yg, tg, 0]
        xl = sp.cos(tg) * (x - xg) + sp.sin(tg) * (y - yg)
        yl = -sp.sin(tg) * (x - xg) + sp.cos(tg) * (y - yg)
        tl = th - tg
        c, s = sp.cos(tl), sp.sin(tl)
        R = sp.Matrix([[sp.cos(th), 0], [sp.sin(th), 0], [sp.tan(ph) / l, 0], [0, 1]])
        z = sp.Matrix([xl, sp.tan(ph) / (l * c**3), sp.tan(tl), yl])
        Tm = sp.Matrix(
            [[1 / c, 0], [-3 * s * sp.sin(ph) ** 2 / (l * c**2), l * c**3 * sp.cos(ph) ** 2]]
        )
        return q, goal, {"l": l}, R, z, Tm
    if name == "hopping":
        t1, t2, r, t1g, t2g, r0 = sp.symbols("th1 th2 r th1_g th2_g r0", real=True)
        mu = sp.Symbol("mu", positive=True)
        q, goal = [t1, t2, r], [t1g, t2g, r0]
        # v = (psidot, rdot), psi = th2 - th1 (shape rates, paper Section 2): solve the
        # zero-momentum constraint th1d + mu r^2 th2d = 0 with th2d = th1d + psid
        psid, th1d = sp.symbols("psid th1d", real=True)
        th1d_sol = sp.solve(sp.Eq(th1d + mu * r**2 * (th1d + psid), 0), th1d)[0]
        a = sp.diff(th1d_sol, psid)
        R = sp.Matrix([[a, 0], [1 + a, 0], [0, 1]])
        z = sp.Matrix([t2 - t2g, mu * (r0**2 - r**2), t1 - t1g + mu * r0**2 * (t2 - t2g)])
        Tm = sp.Matrix([[1 + mu * r**2, 0], [0, -1 / (2 * mu * r)]])
        return q, goal, {"mass_ratio": mu}, R, z, Tm
    if name == "space":
        phi, t1, t2, pg, t1g, t2g = sp.symbols("phi th1 th2 phi_g th1_g th2_g", real=True)
        p1, p2, p3, p4 = sp.Rational(1), sp.Rational(3, 7), sp.Rational(1, 7), sp.Rational(1, 7)
        q, goal = [phi, t1, t2], [pg, t1g, t2g]
        D = p1 + 2 * p4 * sp.cos(t2)
        A1 = -(p2 + 2 * p4 * sp.cos(t2)) / D
        A2 = -(p3 + p4 * sp.cos(t2)) / D
        a, b = p1, 2 * p4
        k, S = sp.sqrt((a - b) / (a + b)), sp.sqrt(a**2 - b**2)
        G = 2 / S * (t2 / 2 - sp.atan((1 - k) * sp.sin(t2) / ((1 + k) + (1 - k) * sp.cos(t2))))
        P = -t2 / 2 - (p3 - p1 / 2) * G
        assert sp.simplify(sp.diff(P, t2) - A2) == 0  # P is an antiderivative of A2
        R = sp.Matrix([[A1, A2], [1, 0], [0, 1]])
        A1g = A1.subs(t2, t2g)
        z = sp.Matrix([t1 - t1g, A1 - A1g, phi - pg - (P - P.subs(t2, t2g)) - A1g * (t1 - t1g)])
        Tm = sp.Matrix([[1, 0], [0, 1 / sp.diff(A1, t2)]])
        return q, goal, {"J": 20.0, "m": 5.0, "l": 1.0}, R, z, Tm
    raise AssertionError(name)


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_chained_form_symbolic(name: str) -> None:
    """sympy: dz/dx R(x) Tm(x) == [g1(z) g2(z)] exactly, and the module's numbers agree."""
    q, goal, params, R, z, Tm = _symbolic_system(name)
    d = z.shape[0]
    G = z.jacobian(q) * R * Tm
    g1 = sp.Matrix([1, 0] + [z[k] for k in range(1, d - 1)])
    g2 = sp.Matrix([0, 1] + [0] * (d - 2))
    # mobile robots: write the heading as theta_g + a so the goal rotation cancels
    a = sp.Symbol("a", real=True)
    subs = {q[2]: goal[2] + a} if name in ("two_wheel", "car") else {}
    for col, g in ((0, g1), (1, g2)):
        residual = sp.simplify(sp.expand_trig((G[:, col] - g).subs(subs)))
        assert residual == sp.zeros(d, 1), residual
    # the numpy implementation evaluates exactly these expressions
    rng = np.random.default_rng(RNG_SEED + 8)
    num_params = {k: (0.7 if name != "hopping" else 0.6) for k in params}
    if name == "space":
        num_params = {}
    goal_num = {
        "two_wheel": (0.4, -0.3, 0.5),
        "car": (0.4, -0.3, 0.5, 0.0),
        "hopping": (0.2, 0.1, 1.7),
        "space": (0.3, -0.2, 1.1),
    }[name]
    sysm = make_system(name, goal_num, **num_params)
    subs_syms = list(q) + [g for g in goal if isinstance(g, sp.Symbol)]
    subs_syms += [s for s in params.values() if isinstance(s, sp.Symbol)]
    fz, fR, fT = (sp.lambdify(subs_syms, e, "numpy") for e in (z, R, Tm))
    for x in sample_states(sysm, rng, 5, scale=0.6):
        args = list(x) + [
            g for g, s in zip(goal_num, goal, strict=True) if isinstance(s, sp.Symbol)
        ]
        args += list(num_params.values())
        np.testing.assert_allclose(sysm.chained_coordinates(x), np.ravel(fz(*args)), atol=1e-12)
        np.testing.assert_allclose(sysm.constraint_map(x), np.array(fR(*args), float), atol=1e-12)
        np.testing.assert_allclose(
            sysm.chained_input_matrix(x), np.array(fT(*args), float), rtol=1e-12, atol=1e-12
        )


def test_symbolic_constraints_and_actuators() -> None:
    """A R = 0 and R^T M for the car; momentum of hopping and space robots from the KE."""
    x, y, th, ph = sp.symbols("x y theta phi", real=True)
    l = sp.Symbol("l", positive=True)
    R = sp.Matrix([[sp.cos(th), 0], [sp.sin(th), 0], [sp.tan(ph) / l, 0], [0, 1]])
    A = sp.Matrix(
        [[-sp.sin(th), sp.cos(th), 0, 0], [-sp.sin(th + ph), sp.cos(th + ph), l * sp.cos(ph), 0]]
    )
    M = sp.Matrix([[sp.cos(th), 0], [sp.sin(th), 0], [l * sp.sin(ph) * sp.cos(ph), 0], [0, 1]])
    assert sp.simplify(A * R) == sp.zeros(2, 2)
    assert sp.simplify(R.T * M - sp.diag(1 + sp.sin(ph) ** 2, 1)) == sp.zeros(2, 2)

    # space robot: angular momentum about the pin of vehicle + two point masses
    t = sp.Symbol("t")
    J, m, ll = sp.symbols("J m l", positive=True)
    phi, t1, t2 = (sp.Function(n)(t) for n in ("phi", "th1", "th2"))
    e = lambda a: sp.Matrix([sp.cos(a), sp.sin(a)])  # noqa: E731
    p1 = ll * e(phi + t1)
    p2 = p1 + ll * e(phi + t1 + t2)
    cross = lambda a, b: a[0] * b[1] - a[1] * b[0]  # noqa: E731
    Lmom = J * phi.diff(t) + m * cross(p1, p1.diff(t)) + m * cross(p2, p2.diff(t))
    P1, P2, P3, P4 = J + 3 * m * ll**2, 3 * m * ll**2, m * ll**2, m * ll**2
    paper = (
        P1 * phi.diff(t)
        + P2 * t1.diff(t)
        + P3 * t2.diff(t)
        + P4 * sp.cos(t2) * (2 * phi.diff(t) + 2 * t1.diff(t) + t2.diff(t))
    )
    assert sp.simplify(sp.expand(Lmom - paper)) == 0

    # hopping: point mass at polar (th2, r) plus body J -> J th1dot + m r^2 th2dot
    th1, th2, r = (sp.Function(n)(t) for n in ("th1", "th2", "r"))
    pm = r * e(th2)
    assert (
        sp.simplify(
            J * th1.diff(t) + m * cross(pm, pm.diff(t)) - (J * th1.diff(t) + m * r**2 * th2.diff(t))
        )
        == 0
    )
    # hopping: R^T M = I with M from the virtual work tau (dth2 - dth1) + f dr
    rr, mu = sp.symbols("r mu", positive=True)
    Rh = sp.Matrix([[-mu * rr**2 / (1 + mu * rr**2), 0], [1 / (1 + mu * rr**2), 0], [0, 1]])
    Mh = sp.Matrix([[-1, 0], [1, 0], [0, 1]])
    assert sp.simplify(Rh.T * Mh - sp.eye(2)) == sp.zeros(2, 2)
    assert sp.simplify(sp.Matrix([[1, mu * rr**2, 0]]) * Rh) == sp.zeros(1, 2)
    hop = make_system("hopping", mass_ratio=0.7)
    xh = np.array([0.2, -0.4, 1.3])
    np.testing.assert_allclose(hop.constraint_map(xh),
                               np.array(Rh.subs({rr: 1.3, mu: 0.7}), dtype=float), atol=1e-15)
