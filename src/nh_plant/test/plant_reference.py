"""Independent full (unreduced) models of the four systems, for the plant tests.

Nothing here uses nh_plant: the models are built with sympy from first
principles (kinetic energy of the bodies / point masses, virtual work of the
actuators) or, for the mobile robots, from the paper's matrices of (1), (20)
and (21).  Equations of motion in all n coordinates:

    H*(q) qdd + c*(q, qd) + A(q)^T lam = Q(q, T) + Q_d(q, d),    A(q) qd = 0,

with c* = d/dt(dKE/dqd) - dKE/dq - H* qdd.  With constraints, qdd and lam are
solved from the saddle-point system [[H*, A^T], [A, 0]] [qdd; lam] =
[Q - c*; -Adot qd] at every evaluation.  Integration: the test module's own
classical RK4 on (q, qd), batched over initial conditions, inputs held per
control period.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import sympy as sp

Array = np.ndarray


def _scalar_fn(args: list[sp.Symbol], exprs: list[sp.Expr]) -> Callable[..., list[float]]:
    """Lambdify to plain-float code (``math``): fast for single states."""
    return sp.lambdify(args, exprs, modules="math", cse=True)


@dataclass
class FullModel:
    """Numerical full model (single state) from symbolic KE, forces, constraints."""

    n: int
    m: int  # number of explicit constraints (0: none)
    terms: Callable[..., list[float]]  # (q, qd, T, d) -> [H*, Q + Q_d - c*, A, Adot qd]
    kinetic_fn: Callable[..., list[float]]
    momentum_fn: Callable[..., list[float]] | None

    def accel(self, q: Array, qd: Array, T: Array, d: Array | None = None) -> Array:
        """qdd[n] (multipliers eliminated by the saddle-point solve)."""
        n, m = self.n, self.m
        dd = (0.0, 0.0) if d is None else tuple(d)
        vals = np.array(self.terms(*q, *qd, *T, *dd), dtype=float)
        H = vals[: n * n].reshape(n, n)
        rhs = vals[n * n : n * n + n]
        if m == 0:
            return np.linalg.solve(H, rhs)
        A = vals[n * n + n : n * n + n + m * n].reshape(m, n)
        K = np.zeros((n + m, n + m))
        K[:n, :n] = H
        K[:n, n:] = A.T
        K[n:, :n] = A
        b = np.concatenate([rhs, -vals[n * n + n + m * n :]])
        return np.linalg.solve(K, b)[:n]

    def inertia(self, q: Array) -> Array:
        """H*(q)[n, n]."""
        n = self.n
        vals = self.terms(*q, *np.zeros(n), 0.0, 0.0, 0.0, 0.0)
        return np.array(vals[: n * n], dtype=float).reshape(n, n)

    def constraint(self, q: Array) -> Array:
        """A(q)[m, n] (explicit constraints only)."""
        n, m = self.n, self.m
        vals = self.terms(*q, *np.zeros(n), 0.0, 0.0, 0.0, 0.0)
        return np.array(vals[n * n + n : n * n + n + m * n], dtype=float).reshape(m, n)

    def generalized_force(self, q: Array, T: Array, d: Array | None = None) -> Array:
        """Q(q, T) + Q_d(q, d)[n]: the right-hand side at zero velocity."""
        n = self.n
        dd = (0.0, 0.0) if d is None else tuple(d)
        vals = self.terms(*q, *np.zeros(n), *T, *dd)
        return np.array(vals[n * n : n * n + n], dtype=float)

    def kinetic(self, q: Array, qd: Array) -> float:
        """Kinetic energy 1/2 qd^T H*(q) qd from the bodies' velocities."""
        return float(self.kinetic_fn(*q, *qd)[0])

    def momentum(self, q: Array, qd: Array) -> float:
        """Angular momentum about the pin (symmetric systems)."""
        assert self.momentum_fn is not None
        return float(self.momentum_fn(*q, *qd)[0])

    def simulate(
        self,
        q0: Array,
        qd0: Array,
        efforts: Callable[[int], Array],
        steps: int,
        dt: float,
        substeps: int,
        disturbances: Callable[[int], Array] | None = None,
    ) -> tuple[Array, Array]:
        """RK4 over ``steps`` control periods; efforts(k) (and d(k)) held in period k.

        Returns q[steps+1, n], qd[steps+1, n].
        """
        h = dt / substeps
        q, qd = np.array(q0, dtype=float), np.array(qd0, dtype=float)
        qs, qds = [q.copy()], [qd.copy()]
        for k in range(steps):
            T = efforts(k)
            d = None if disturbances is None else disturbances(k)
            for _ in range(substeps):
                a1, b1 = qd, self.accel(q, qd, T, d)
                a2 = qd + 0.5 * h * b1
                b2 = self.accel(q + 0.5 * h * a1, a2, T, d)
                a3 = qd + 0.5 * h * b2
                b3 = self.accel(q + 0.5 * h * a2, a3, T, d)
                a4 = qd + h * b3
                b4 = self.accel(q + h * a3, a4, T, d)
                q = q + (h / 6.0) * (a1 + 2 * a2 + 2 * a3 + a4)
                qd = qd + (h / 6.0) * (b1 + 2 * b2 + 2 * b3 + b4)
            qs.append(q)
            qds.append(qd)
        return np.array(qs), np.array(qds)


def _build(
    q: list[sp.Symbol],
    qd: list[sp.Symbol],
    KE: sp.Expr,
    Q: list[sp.Expr],
    T: list[sp.Symbol],
    A: sp.Matrix | None = None,
    Qd: list[sp.Expr] | None = None,
    d: list[sp.Symbol] | None = None,
    L_pin: sp.Expr | None = None,
) -> FullModel:
    n = len(q)
    d = list(d) if d is not None else list(sp.symbols("dd1 dd2"))
    Qd = list(Qd) if Qd is not None else [sp.Integer(0)] * n
    H = sp.Matrix(n, n, lambda i, j: sp.diff(KE, qd[i], qd[j]))
    p = [sp.diff(KE, v) for v in qd]
    # c*_i = sum_j (d p_i / d q_j) qd_j - dKE/dq_i   (the qdd part is H* qdd)
    cstar = [sum(sp.diff(p[i], q[j]) * qd[j] for j in range(n)) - sp.diff(KE, q[i])
             for i in range(n)]
    rhs = [Q[i] + Qd[i] - cstar[i] for i in range(n)]
    exprs = list(H) + rhs
    m = 0
    if A is not None:
        m = A.shape[0]
        Adot_qd = [sum(sp.diff(sum(A[i, j] * qd[j] for j in range(n)), q[k]) * qd[k]
                       for k in range(n)) for i in range(m)]
        exprs += list(A) + Adot_qd
    terms = _scalar_fn(q + qd + T + d, exprs)
    kin = _scalar_fn(q + qd, [KE])
    mom = None if L_pin is None else _scalar_fn(q + qd, [L_pin])
    return FullModel(n=n, m=m, terms=terms, kinetic_fn=kin, momentum_fn=mom)


def _point_mass_ke(pos: sp.Matrix, q: list[sp.Symbol], qd: list[sp.Symbol], m: float) -> sp.Expr:
    vel = sp.Matrix([sum(sp.diff(c, qi) * vi for qi, vi in zip(q, qd, strict=True)) for c in pos])
    return sp.Rational(1, 2) * m * (vel.T * vel)[0, 0]


def _point_mass_L(pos: sp.Matrix, q: list[sp.Symbol], qd: list[sp.Symbol], m: float) -> sp.Expr:
    """Angular momentum (z) of a point mass about the origin: m (x ydot - y xdot)."""
    vel = [sum(sp.diff(c, qi) * vi for qi, vi in zip(q, qd, strict=True)) for c in pos]
    return m * (pos[0] * vel[1] - pos[1] * vel[0])


def two_wheel_full(m: float = 10.0, J: float = 10.0, p1: float = 1.0, p2: float = 1.0) -> FullModel:
    """Paper (20): m xdd = lam cos th - p1 (T1+T2) sin th + d1, ..., xd cos th + yd sin th = 0."""
    x, y, th = q = list(sp.symbols("x y th"))
    qd = list(sp.symbols("xd yd thd"))
    T1, T2 = T = list(sp.symbols("T1 T2"))
    d1, d2 = d = list(sp.symbols("d1 d2"))
    KE = sp.Rational(1, 2) * (m * qd[0] ** 2 + m * qd[1] ** 2 + J * qd[2] ** 2)
    Q = [-p1 * (T1 + T2) * sp.sin(th), p1 * (T1 + T2) * sp.cos(th), p2 * (T1 - T2)]
    A = sp.Matrix([[sp.cos(th), sp.sin(th), 0]])
    return _build(q, qd, KE, Q, T, A=A, Qd=[d1, d2, sp.Integer(0)], d=d)


def car_full(m: float = 20.0, I_f: float = 20.0, I_r: float = 20.0, l: float = 0.5) -> FullModel:
    """Paper (21): M(x) T = H* xdd + A^T lam with the printed M, H*, A."""
    x, y, th, ph = q = list(sp.symbols("x y th ph"))
    qd = list(sp.symbols("xd yd thd phd"))
    T1, T2 = T = list(sp.symbols("T1 T2"))
    d1, d2 = d = list(sp.symbols("d1 d2"))
    Hs = sp.Matrix([[m, 0, 0, 0], [0, m, 0, 0], [0, 0, I_r + I_f, I_f], [0, 0, I_f, I_f]])
    v = sp.Matrix(qd)
    KE = sp.Rational(1, 2) * (v.T * Hs * v)[0, 0]
    M = sp.Matrix([[sp.cos(th), 0], [sp.sin(th), 0], [l * sp.sin(ph) * sp.cos(ph), 0], [0, 1]])
    Q = list(M * sp.Matrix(T))
    A = sp.Matrix([[-sp.sin(th), sp.cos(th), 0, 0],
                   [-sp.sin(th + ph), sp.cos(th + ph), l * sp.cos(ph), 0]])
    return _build(q, qd, KE, Q, T, A=A, Qd=[d1, d2, sp.Integer(0), sp.Integer(0)], d=d)


def hopping_full(J: float = 10.0, m: float = 5.0) -> FullModel:
    """Body (inertia J, pinned at its CoM) + point leg mass at r (cos th2, sin th2).

    Virtual work tau (dth2 - dth1) + f dr (hip torque between body and leg).
    """
    th1, th2, r = q = list(sp.symbols("th1 th2 r"))
    qd = list(sp.symbols("th1d th2d rd"))
    tau, f = T = list(sp.symbols("tau f"))
    pos = sp.Matrix([r * sp.cos(th2), r * sp.sin(th2)])
    KE = sp.Rational(1, 2) * J * qd[0] ** 2 + _point_mass_ke(pos, q, qd, m)
    work = {th1: -tau, th2: tau, r: f}  # coefficients of the virtual displacements
    Q = [work[qi] for qi in q]
    L = J * qd[0] + _point_mass_L(pos, q, qd, m)
    return _build(q, qd, KE, Q, T, L_pin=L)


def space_full(J: float = 20.0, m: float = 5.0, l: float = 1.0) -> FullModel:
    """Vehicle (inertia J, pinned at its CoM) + two links with point masses at the ends.

    phi absolute, th1, th2 relative; virtual work T1 dth1 + T2 dth2.
    """
    phi, th1, th2 = q = list(sp.symbols("phi th1 th2"))
    qd = list(sp.symbols("phid th1d th2d"))
    T1, T2 = T = list(sp.symbols("T1 T2"))
    a1 = phi + th1
    a2 = a1 + th2
    p1 = sp.Matrix([l * sp.cos(a1), l * sp.sin(a1)])
    p2 = p1 + sp.Matrix([l * sp.cos(a2), l * sp.sin(a2)])
    KE = (sp.Rational(1, 2) * J * qd[0] ** 2 + _point_mass_ke(p1, q, qd, m)
          + _point_mass_ke(p2, q, qd, m))
    Q = [sp.Integer(0), T1, T2]
    L = J * qd[0] + _point_mass_L(p1, q, qd, m) + _point_mass_L(p2, q, qd, m)
    return _build(q, qd, KE, Q, T, L_pin=L)


FULL_MODELS: dict[str, Callable[[], FullModel]] = {
    "two_wheel": two_wheel_full,
    "car": car_full,
    "hopping": hopping_full,
    "space": space_full,
}


@functools.cache
def full_model(name: str) -> FullModel:
    """The independent sympy-built full model (cached: building takes ~0.2 s)."""
    return FULL_MODELS[name]()
