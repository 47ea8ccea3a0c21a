"""Hopping robot in flight (paper Section 4, Fig. 5).

Body: rigid, inertia J, pinned at its centre of mass, absolute angle th1.
Leg: revolute hip at the body centre (absolute leg angle th2) in series with a
prismatic joint (leg length r); the leg's mass m is a point at the leg end,
position r (cos th2, sin th2).  No gravity.  Hip torque tau acts between body
and leg, force f along the leg: virtual work tau (dth2 - dth1) + f dr gives
generalized forces (-tau, tau, f) on x = (th1, th2, r).

Full model.  KE = 1/2 J th1dot^2 + 1/2 m (rdot^2 + r^2 th2dot^2), so
H* = diag(J, m r^2, m) and the Euler-Lagrange equations are

    J th1ddot                              = -tau
    m r^2 th2ddot + 2 m r rdot th2dot      =  tau
    m rddot - m r th2dot^2                 =  f.

Adding the first two: d/dt (J th1dot + m r^2 th2dot) = 0 -- the angular
momentum about the pin (the Lagrangian is invariant under th1, th2 -> +alpha
and the internal torque does not break that symmetry).

Reduced velocity: the rates of the shape (invariant) coordinates of the
paper's Section 2, the hip angle psi = th2 - th1 and r: v = (psidot, rdot).
With Jl = J + m r^2 (the locked inertia about the pin), zero momentum gives

    th1dot = -(m r^2 / Jl) psidot,   th2dot = (J / Jl) psidot,

so R(x) = [[-m r^2/Jl, 0], [J/Jl, 0], [0, 1]] (it depends on the shape r only).

Reduction on the momentum level set.  Projecting the full equations with R^T
(the motion stays on the level set, so this is exact) gives F = H vdot + Vcc v
with (checked symbolically)

    H   = R^T H* R = diag(h, m),   h(r) = J m r^2 / Jl
    Vcc = R^T (H* Rdot + V*cc R) = kc [[rdot, psidot], [-psidot, 0]],  kc = J^2 m r / Jl^2
    c   = Vcc v = kc (2 rdot psidot, -psidot^2)
    B   = R^T [[-1, 0], [1, 0], [0, 1]] = I   (F = (tau, f))

and Hdot = Vcc + Vcc^T holds (Lemma 1; kc = h'/2).  Because v are shape
velocities, these are also the Euler-Lagrange equations of the restricted
Lagrangian 1/2 v^T H v (zero-momentum Routh reduction): the tracker's
coordinates now carry the mechanical structure the paper's Section 2 assumes.
Solved:

    psiddot = tau (1/(m r^2) + 1/J) - 2 J rdot psidot / (r Jl)
    rddot   = f/m + r (J psidot / Jl)^2  (= f/m + r th2dot^2).

Why shape rates: with the absolute leg rate th2dot as v (the choice before
issue #15) the hip channel's inertia is m r^2 (1 + m r^2/J) = 60 at r = 2
instead of h = 6.7, and the paper's k = 10 acts nine times weaker there.

Disturbance: effort-space (tau_d, f_d) added to (tau, f) -- an internal
disturbance that preserves the momentum constraint (an external torque would
break the reduction).  F_d = B d = d.

Domain: r > 0 (r = 0 makes H singular).
"""

from __future__ import annotations

from types import ModuleType
from typing import Any, ClassVar

import numpy as np

from .model_base import Array, ReducedModel, kernel_constants, stack_matrix
from .params import HoppingParams

#: smallest admissible leg length
R_MIN = 1e-6


class HoppingModel(ReducedModel):
    """True dynamics of the hopping robot in flight (see module docstring)."""

    name: ClassVar[str] = "hopping"
    config_names: ClassVar[tuple[str, ...]] = ("th1", "th2", "r")
    velocity_names: ClassVar[tuple[str, ...]] = ("psidot", "rdot")
    actuator_names: ClassVar[tuple[str, ...]] = ("tau", "f")
    disturbance_names: ClassVar[tuple[str, ...]] = ("tau_d", "f_d")
    active: ClassVar[tuple[int, ...]] = (2,)
    cyclic: ClassVar[tuple[int, ...]] = (0, 1)
    symmetric: ClassVar[bool] = True

    def __init__(self, params: HoppingParams | None = None) -> None:
        p = params if params is not None else HoppingParams()
        super().__init__(p)
        self.J, self.m = p.J, p.m
        self._im = 1.0 / p.m
        self._k = kernel_constants(1.0, 2.0, p.J, p.m, 1.0 / p.J)

    # ------------------------------------------------------------------ matrices
    def full_inertia(self, x: Array) -> Array:
        r = x[..., 2]
        return stack_matrix(
            [[self.J, 0.0, 0.0], [0.0, self.m * r * r, 0.0], [0.0, 0.0, self.m]], r.shape
        )

    def _locked(self, x: Array) -> tuple[Array, Array]:
        """(r, Jl = J + m r^2)."""
        r = x[..., 2]
        return r, self.J + self.m * r * r

    def constraint_map(self, x: Array) -> Array:
        r, Jl = self._locked(x)
        return stack_matrix([[-self.m * r * r / Jl, 0.0], [self.J / Jl, 0.0], [0.0, 1.0]],
                            r.shape)

    def reduced_inertia(self, x: Array) -> Array:
        r, Jl = self._locked(x)
        return stack_matrix([[self.J * self.m * r * r / Jl, 0.0], [0.0, self.m]], r.shape)

    def _kc(self, x: Array) -> Array:
        """``kc = J^2 m r / Jl^2 = h'(r) / 2``."""
        r, Jl = self._locked(x)
        return self.J * self.J * self.m * r / (Jl * Jl)

    def coriolis_matrix(self, x: Array, v: Array) -> Array:
        kc = self._kc(x)
        w, rd = v[..., 0], v[..., 1]
        a, b = kc * rd, kc * w
        shape = np.broadcast_shapes(kc.shape, w.shape)
        return stack_matrix([[a, b], [-b, 0.0]], shape)

    def coriolis(self, x: Array, v: Array) -> Array:
        kc = self._kc(x)
        w, rd = v[..., 0], v[..., 1]
        return np.stack(np.broadcast_arrays(2.0 * kc * rd * w, -kc * w * w), axis=-1)

    def actuator_map(self, x: Array) -> Array:
        r = x[..., 2]
        return stack_matrix([[1.0, 0.0], [0.0, 1.0]], r.shape)

    def disturbance_map(self, x: Array) -> Array:
        return self.actuator_map(x)

    def momentum(self, x: Array, v: Array) -> Array:
        """Angular momentum about the pin, J th1dot + m r^2 th2dot, with xdot = R v."""
        xdot = np.einsum("...ij,...j->...i", self.constraint_map(x), v)
        return self.J * xdot[..., 0] + self.m * x[..., 2] ** 2 * xdot[..., 1]

    # ------------------------------------------------------------------ domain
    def domain_error(self, x: Array) -> str | None:
        r = x[..., 2]
        bad = r <= R_MIN
        if np.any(bad):
            return self._r_message(float(np.asarray(r)[bad].flat[0]))
        return None

    def domain_error_scalar(self, xs: list[float]) -> str | None:
        if xs[2] <= R_MIN:
            return self._r_message(xs[2])
        return None

    @staticmethod
    def _r_message(r: float) -> str:
        return f"hopping: leg length r={r:.9g} must be > {R_MIN:g} (r = 0 is singular)"

    # ------------------------------------------------------------------ kernel
    def prepare(self, T: list[Any], d: list[Any] | None) -> tuple[Any, ...]:
        """Held (tau, f/m), disturbance efforts added."""
        tau, f = T
        if d is not None:
            tau = tau + d[0]
            f = f + d[1]
        return (tau, f * self._im)

    def rates(self, ys: list[Any], args: tuple[Any, ...], xp: ModuleType) -> list[Any]:
        """[rdot, psiddot, rddot, th1dot, th2dot] for ys = [r, psidot, rdot]."""
        r, w, rd = ys
        tau, a_f = args
        one, two, J, m, iJ = self._k[xp]
        ir = one / r
        mr2 = m * r
        mr2 *= r  # m r^2
        iJl = mr2 + J
        iJl = one / iJl  # 1 / Jl
        th2d = J * iJl
        th2d *= w  # (J / Jl) psidot
        th1d = th2d - w  # -(m r^2 / Jl) psidot
        wd = one / mr2  # 1 / (m r^2)
        wd += iJ
        wd *= tau  # tau (1/(m r^2) + 1/J)
        cor = two * rd
        cor *= th2d
        cor *= ir  # 2 rdot th2dot / r = 2 J rdot psidot / (r Jl)
        wd -= cor
        rdd = r * th2d
        rdd *= th2d
        rdd += a_f  # f/m + r th2dot^2
        return [rd, wd, rdd, th1d, th2d]
