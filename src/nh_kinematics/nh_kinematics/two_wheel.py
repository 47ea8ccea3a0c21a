"""Two-wheel mobile robot (20): state (x, y, theta), reduced velocity (u, omega).

Constraint ``xdot cos th + ydot sin th = 0``: the robot moves along
(-sin th, cos th), so ``xdot = -u sin th, ydot = u cos th, thdot = omega``.
Wheel torques give ``F = (p1 (T1 + T2), p2 (T1 - T2))`` = R^T M T with the
generalized forces of (20).  p1, p2 enter the actuator map only.

Chained form (8) in the goal frame (xl, yl, thl), valid everywhere:
``z1 = thl, z2 = -xl sin thl + yl cos thl, z3 = xl cos thl + yl sin thl``,
``w1 = omega, w2 = u - z3 omega``, i.e. ``Tm = [[z3, 1], [1, 0]]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np

from .base import (
    Array,
    ChainedParts,
    KinematicSystem,
    components,
    goal_frame,
    mat,
    planar_goal_frame,
    split_last,
)
from .errors import check_number


class TwoWheelRobot(KinematicSystem):
    """Kinematics of the two-wheel robot; ``p1, p2`` are the wheel torque gains."""

    name = "two_wheel"
    config_names = ("x", "y", "theta")
    velocity_names = ("u", "omega")
    actuator_names = ("T1", "T2")
    chained_dim = 3
    heading_coordinates = (2,)

    def __init__(
        self, goal: Sequence[float] | Array | None = None, p1: float = 1.0, p2: float = 1.0
    ) -> None:
        self.p1 = check_number(f"{self.name}: parameter p1", p1)
        self.p2 = check_number(f"{self.name}: parameter p2", p2)
        super().__init__(goal)
        self._goal_frame = goal_frame(self._goal)

    @classmethod
    def default_goal(cls) -> Array:
        return np.zeros(3)

    @property
    def params(self) -> dict[str, float]:
        return {"p1": self.p1, "p2": self.p2}

    def constraint_matrix(self, x: object) -> Array:
        """``A = [cos th, sin th, 0]``: no velocity along the wheel axle (20)."""
        xa = self._state(x)
        th = split_last(xa)[2]
        return mat(xa.shape[:-1], [[np.cos(th), np.sin(th), 0.0]])

    def _R_entries(self, xs: Sequence[Any], xp: ModuleType) -> tuple[tuple[Any, Any], ...]:
        th = xs[2]
        return ((-xp.sin(th), 0.0), (xp.cos(th), 0.0), (0.0, 1.0))

    def _z_parts(self, xs: Sequence[Any], xp: ModuleType) -> list[Any]:
        xl, yl, thl = planar_goal_frame(xs, self._goal_frame)
        c, s = xp.cos(thl), xp.sin(thl)
        return [thl, -xl * s + yl * c, xl * c + yl * s]

    def _Tm(self, x: Array) -> Array:
        z3 = self._z(x)[..., 2]
        return mat(x.shape[:-1], [[z3, 1.0], [1.0, 0.0]])

    def _Tm_inv(self, x: Array) -> Array:
        z3 = self._z(x)[..., 2]
        return mat(x.shape[:-1], [[0.0, 1.0], [1.0, -z3]])

    def _Tm_rate(self, x: Array, xdot: Array) -> Array:
        """Only Tm[0,0] = z3 varies: ``dz3 = cos th dx + sin th dy + z2 dth``."""
        xs, xp = components(x)
        z2 = self._z_parts(xs, xp)[1]
        c, s = xp.cos(xs[2]), xp.sin(xs[2])
        xd, yd, thd = split_last(xdot)
        return mat(x.shape[:-1], [[c * xd + s * yd + z2 * thd, 0.0], [0.0, 0.0]])

    def _chained_parts(self, xs: Sequence[Any], vs: Sequence[Any], xp: ModuleType
                       ) -> ChainedParts:
        z = self._z_parts(xs, xp)
        z2, z3 = z[1], z[2]
        u, om = vs
        # along xdot = R v: dz3/dt = z2 omega (chained form)
        return ChainedParts(z, ((z3, 1.0), (1.0, 0.0)), (om, u - z3 * om),
                            ((z2 * om, 0.0), (0.0, 0.0)))

    def _M(self, x: Array) -> Array:
        th = split_last(x)[2]
        a, b = -self.p1 * np.sin(th), self.p1 * np.cos(th)
        return mat(x.shape[:-1], [[a, a], [b, b], [self.p2, -self.p2]])

    def _B_entries(self, xs: Sequence[Any], xp: ModuleType) -> tuple[tuple[Any, Any], ...]:
        return ((self.p1, self.p1), (self.p2, -self.p2))

    def _B_inv_entries(self, xs: Sequence[Any], xp: ModuleType) -> tuple[tuple[Any, Any], ...]:
        a, b = 0.5 / self.p1, 0.5 / self.p2
        return ((a, b), (a, -b))
