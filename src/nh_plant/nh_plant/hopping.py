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
and the internal torque does not break that symmetry).  From rest,

    J th1dot + m r^2 th2dot = 0   =>   th1dot = -(m r^2 / J) th2dot,

so with v = (th2dot, rdot):  R(x) = [[-(m/J) r^2, 0], [1, 0], [0, 1]].

Reduction on the momentum level set.  The motion stays on the level set, so
projecting the (exact) full equations with R^T gives exact reduced equations
F = H vdot + Vcc v with

    H   = R^T H* R = diag(m r^2 (1 + m r^2/J), m)
    Rdot v = (-(2 m r rdot / J) th2dot, 0, 0)
    V*cc (Christoffel of H*) = [[0,0,0], [0, m r rdot, m r th2dot], [0, -m r th2dot, 0]]
    Vcc = R^T (H* Rdot + V*cc R) = [[m r rdot (J + 2 m r^2)/J, m r th2dot],
                                    [-m r th2dot,             0         ]]
    c   = Vcc v = (2 m r (1 + m r^2/J) rdot th2dot,  -m r th2dot^2)
    B   = R^T [[-1, 0], [1, 0], [0, 1]] = diag(1 + m r^2/J, 1)   (F = B (tau, f))

and Hdot = Vcc + Vcc^T holds (Lemma 1).  The common factor (1 + m r^2/J)
cancels in vdot = H^-1 (B T - c):

    th2ddot = tau / (m r^2) - 2 rdot th2dot / r,     rddot = f/m + r th2dot^2,

i.e. the leg moves as if the body were absent -- which is right: the first
full equation is implied by the momentum law and the second.

Pitfall: the Euler-Lagrange equations of the *restricted* Lagrangian
1/2 v^T H v would give c = (2 m r (1 + 2 m r^2/J) rdot th2dot,
-m r (1 + 2 m r^2/J) th2dot^2), which is wrong: th2 is an absolute angle, so
th2dot is not a velocity of the shape space (th2 - th1, r) and the Routhian
shortcut does not apply in these coordinates.  The R^T projection above is
the reduction that matches the full model (tests/plant).  (For the space
robot, whose v are shape velocities, both coincide.)

Disturbance: effort-space (tau_d, f_d) added to (tau, f) -- an internal
disturbance that preserves the momentum constraint (an external torque would
break the reduction).  F_d = B d.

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
    velocity_names: ClassVar[tuple[str, ...]] = ("th2dot", "rdot")
    actuator_names: ClassVar[tuple[str, ...]] = ("tau", "f")
    disturbance_names: ClassVar[tuple[str, ...]] = ("tau_d", "f_d")
    active: ClassVar[tuple[int, ...]] = (2,)
    cyclic: ClassVar[tuple[int, ...]] = (0, 1)
    symmetric: ClassVar[bool] = True

    def __init__(self, params: HoppingParams | None = None) -> None:
        p = params if params is not None else HoppingParams()
        super().__init__(p)
        self.J, self.m = p.J, p.m
        self._mJ = p.m / p.J
        self._im = 1.0 / p.m
        self._k = kernel_constants(1.0, 2.0, -p.m / p.J)

    # ------------------------------------------------------------------ matrices
    def full_inertia(self, x: Array) -> Array:
        r = x[..., 2]
        return stack_matrix(
            [[self.J, 0.0, 0.0], [0.0, self.m * r * r, 0.0], [0.0, 0.0, self.m]], r.shape
        )

    def constraint_map(self, x: Array) -> Array:
        r = x[..., 2]
        return stack_matrix([[-self._mJ * r * r, 0.0], [1.0, 0.0], [0.0, 1.0]], r.shape)

    def reduced_inertia(self, x: Array) -> Array:
        r2 = x[..., 2] ** 2
        return stack_matrix([[self.m * r2 * (1.0 + self._mJ * r2), 0.0], [0.0, self.m]], r2.shape)

    def coriolis_matrix(self, x: Array, v: Array) -> Array:
        r = x[..., 2]
        w, rd = v[..., 0], v[..., 1]
        m = self.m
        a = m * r * rd * (1.0 + 2.0 * self._mJ * r * r)
        b = m * r * w
        shape = np.broadcast_shapes(r.shape, w.shape)
        return stack_matrix([[a, b], [-b, 0.0]], shape)

    def coriolis(self, x: Array, v: Array) -> Array:
        r = x[..., 2]
        w, rd = v[..., 0], v[..., 1]
        m = self.m
        c1 = 2.0 * m * r * (1.0 + self._mJ * r * r) * rd * w
        return np.stack(np.broadcast_arrays(c1, -m * r * w * w), axis=-1)

    def actuator_map(self, x: Array) -> Array:
        r = x[..., 2]
        return stack_matrix([[1.0 + self._mJ * r * r, 0.0], [0.0, 1.0]], r.shape)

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
        """Held (tau/m, f/m), disturbance efforts added."""
        tau, f = T
        if d is not None:
            tau = tau + d[0]
            f = f + d[1]
        return (tau * self._im, f * self._im)

    def rates(self, ys: list[Any], args: tuple[Any, ...], xp: ModuleType) -> list[Any]:
        """[rdot, th2ddot, rddot, th1dot, th2dot] for ys = [r, th2dot, rdot]."""
        r, w, rd = ys
        a_tau, a_f = args
        one, two, nmJ = self._k[xp]
        ir = one / r
        wd = rd * w
        wd += wd
        wd = a_tau * ir - wd
        wd *= ir  # tau/(m r^2) - 2 rdot th2dot / r
        rw = r * w
        rdd = rw * w
        rdd += a_f  # f/m + r th2dot^2
        dth1 = nmJ * r
        dth1 *= rw  # -(m/J) r^2 th2dot
        return [rd, wd, rdd, dth1, w]
