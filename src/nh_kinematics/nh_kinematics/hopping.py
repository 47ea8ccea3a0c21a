"""Hopping robot in flight: state (th1, th2, r), reduced velocity (psidot, rdot).

Body angle th1 (inertia J, pinned at its centre of mass), absolute leg angle
th2 and leg length r (point mass m at the leg's end); ``psi = th2 - th1`` is
the hip angle.  The Lagrangian is invariant under ``th1, th2 -> + alpha``, so
the shape (invariant) coordinates of the paper's Section 2 are ``x2 = (psi,
r)`` and the reduced velocity is their rate, ``v = x2' = (psidot, rdot)``:
the rates of the two actuated joints.  Zero angular momentum
``J th1dot + m r^2 th2dot = 0`` with ``th2dot = th1dot + psidot`` gives (5)

    th1dot = -a(r) psidot,  th2dot = (1 - a(r)) psidot = psidot / (1 + mu r^2),
    a(r) = mu r^2 / (1 + mu r^2),  mu = m / J

-- the one kinematic ratio the constraint map needs.

Efforts T = (tau, f): hip torque tau between body and leg, leg force f.  The
virtual work ``tau dpsi + f dr`` makes (tau, f) the forces conjugate to v:
``M T = (-tau, tau, f)`` on x and ``B = R^T M = I`` (F = T, as for the space
robot).

The configuration stays in the paper's printed coordinates (th1, th2 absolute,
r): the goal, the initial conditions and Fig. 6 are stated in them, and the
chained chart below is written in them.  Only the reduced velocity (and with
it the tracker's coordinates) is the shape rate.

Chained form (8) about the goal (th1*, th2*, r0):
``z1 = th2 - th2*, z2 = mu (r0^2 - r^2), z3 = th1 - th1* + mu r0^2 (th2 - th2*)``;
``w1 = th2dot = psidot / (1 + mu r^2), w2 = -2 mu r rdot``
(z3' = th1dot + mu r0^2 th2dot = z2 w1 because th1dot = -mu r^2 th2dot), i.e.
``v = Tm w`` with ``Tm = diag(1 + mu r^2, -1/(2 mu r))``.
Chart: r > 0; z2 < mu r0^2 on it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np

from .base import (
    Array,
    ChainedParts,
    KinematicSystem,
    mat,
    split_last,
)
from .errors import check_number


class HoppingRobot(KinematicSystem):
    """Kinematics of the hopping robot; ``mass_ratio = m / J``."""

    name = "hopping"
    config_names = ("th1", "th2", "r")
    velocity_names = ("psidot", "rdot")
    actuator_names = ("tau", "f")
    chained_dim = 3
    symmetric = True

    def __init__(
        self, goal: Sequence[float] | Array | None = None, mass_ratio: float = 0.5
    ) -> None:
        self.mu = check_number(f"{self.name}: parameter mass_ratio", mass_ratio)
        super().__init__(goal)

    @classmethod
    def default_goal(cls) -> Array:
        return np.array([0.0, 0.0, 2.0])

    @property
    def params(self) -> dict[str, float]:
        return {"mass_ratio": self.mu}

    def _chart_values(self, xs: Sequence[Any]) -> tuple[tuple[Any, Any], ...]:
        r = xs[2]
        return ((r, r),)

    def _chart_names(self) -> tuple[tuple[str, str], ...]:
        return (("r", "r > 0"),)

    def chained_z2_interval(self, margin: float = 0.0) -> tuple[float, float]:
        """``z2 = mu (r0^2 - r^2) <= mu (r0^2 - margin^2)`` for ``r >= margin``."""
        r0 = float(self.goal[2])
        return (-math.inf, self.mu * (r0**2 - margin**2))

    def momentum_constraint(self, x: object) -> Array:
        """Angular momentum / J: ``[1, mu r^2, 0] . xdot = 0``."""
        xa = self._state(x)
        r = split_last(xa)[2]
        return mat(xa.shape[:-1], [[1.0, self.mu * r * r, 0.0]])

    # The entries below are written once and shared by the scalar and batched paths.
    def _g(self, r: Array) -> Array:
        """``1 + mu r^2`` (the ratio psidot / th2dot)."""
        return 1.0 + self.mu * r * r

    def _R_entries(self, xs: Sequence[Any], xp: ModuleType) -> tuple[tuple[Any, Any], ...]:
        ig = 1.0 / self._g(xs[2])
        return ((ig - 1.0, 0.0), (ig, 0.0), (0.0, 1.0))

    def _z_parts(self, xs: Sequence[Any], xp: ModuleType) -> list[Any]:
        g = self._goal
        th1, th2, r = xs
        r0sq = g[2] ** 2
        d2 = th2 - g[1]
        return [d2, self.mu * (r0sq - r * r), th1 - g[0] + self.mu * r0sq * d2]

    def _Tm_entries(self, r: Any) -> tuple[tuple[Any, Any], ...]:
        return ((self._g(r), 0.0), (0.0, -0.5 / (self.mu * r)))

    def _Tm_rate_entries(self, r: Any, rd: Any) -> tuple[tuple[Any, Any], ...]:
        """``d/dt (1 + mu r^2) = 2 mu r rdot``, ``d/dt (-1/(2 mu r)) = rdot / (2 mu r^2)``."""
        return ((2.0 * self.mu * r * rd, 0.0), (0.0, 0.5 * rd / (self.mu * r * r)))

    def _Tm_inv_of(self, shape: tuple[int, ...], r: Array) -> Array:
        return mat(shape, [[1.0 / self._g(r), 0.0], [0.0, -2.0 * self.mu * r]])

    def _Tm(self, x: Array) -> Array:
        return mat(x.shape[:-1], self._Tm_entries(split_last(x)[2]))

    def _Tm_inv(self, x: Array) -> Array:
        return self._Tm_inv_of(x.shape[:-1], split_last(x)[2])

    def _Tm_rate(self, x: Array, xdot: Array) -> Array:
        return mat(x.shape[:-1], self._Tm_rate_entries(split_last(x)[2], split_last(xdot)[2]))

    def _chained_parts(self, xs: Sequence[Any], vs: Sequence[Any], xp: ModuleType
                       ) -> ChainedParts:
        r = xs[2]
        psid, rd = vs
        w = (psid / self._g(r), -2.0 * self.mu * r * rd)
        return ChainedParts(self._z_parts(xs, xp), self._Tm_entries(r), w,
                            self._Tm_rate_entries(r, rd))

    def _M(self, x: Array) -> Array:
        return mat(x.shape[:-1], [[-1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])

    def _B_entries(self, xs: Sequence[Any], xp: ModuleType) -> tuple[tuple[Any, Any], ...]:
        return ((1.0, 0.0), (0.0, 1.0))

    def _B_inv_entries(self, xs: Sequence[Any], xp: ModuleType) -> tuple[tuple[Any, Any], ...]:
        return self._B_entries(xs, xp)  # B = I
