"""Three-wheel (car-like) robot (21): state (x, y, theta, phi), velocity (u, phidot).

(x, y) is the rear-axle position, theta the body angle, phi the steering
angle, l the wheel base.  The two rolling constraints of (21)
``A = [[-s, c, 0, 0], [-sin(th+ph), cos(th+ph), l cos ph, 0]]`` give
``R = [[c, 0], [s, 0], [tan ph / l, 0], [0, 1]]`` (u = rear-axle speed).
The effort matrix of (21) ``M = [[c, 0], [s, 0], [l sp cp, 0], [0, 1]]``
reduces to ``B = R^T M = diag(1 + sin^2 ph, 1)``.

Chained form (22) in the goal frame (xl, yl, thl):
``z1 = xl, z2 = tan ph / (l cos^3 thl), z3 = tan thl, z4 = yl``;
``w1 = u cos thl``, ``phidot = l c^3 cp^2 w2 - 3 s sp^2 w1 / (l c^2)`` (c, s of thl).
Chart: ``|thl| < pi/2`` and ``|phi| < pi/2``; the goal's phi must be 0.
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
    components,
    goal_frame,
    mat,
    planar_goal_frame,
    split_last,
    wrap_angle,
)
from .errors import NhInputError, check_number

_HALF_PI = 0.5 * math.pi
#: the heading's chart inequality, named in the goal's terms (goal heading zero or not)
_HEADING_CHART = {True: ("theta", "|theta| < pi/2"),
                  False: ("theta - theta_goal", "|theta - theta_goal| < pi/2")}


class CarRobot(KinematicSystem):
    """Kinematics of the car-like robot; ``l`` is the wheel base."""

    name = "car"
    config_names = ("x", "y", "theta", "phi")
    velocity_names = ("u", "phidot")
    actuator_names = ("T1", "T2")
    chained_dim = 4
    heading_coordinates = (2,)

    def __init__(self, goal: Sequence[float] | Array | None = None, l: float = 0.5) -> None:
        self.l = check_number(f"{self.name}: parameter l", l)
        super().__init__(goal)
        self._goal_frame = goal_frame(self._goal)

    @classmethod
    def default_goal(cls) -> Array:
        return np.zeros(4)

    @property
    def params(self) -> dict[str, float]:
        return {"l": self.l}

    def _validate_goal(self, goal: Array) -> None:
        if goal[3] != 0.0:
            raise NhInputError(
                f"{self.name}: goal steering angle phi={goal[3]:.8g} must be 0: the chained "
                "form (22) is built about phi = 0 (z2 = tan(phi)/(l cos^3 theta) vanishes "
                "only there), so no other steering angle is an equilibrium of the stabilizer"
            )

    def _chart_values(self, xs: Sequence[Any]) -> tuple[tuple[Any, Any], ...]:
        _, _, th, ph = xs
        thl = wrap_angle(th - self._goal[2])
        return ((thl, _HALF_PI - abs(thl)), (ph, _HALF_PI - abs(ph)))

    def _chart_names(self) -> tuple[tuple[str, str], ...]:
        return (_HEADING_CHART[self._goal[2] == 0.0], ("phi", "|phi| < pi/2"))

    def constraint_matrix(self, x: object) -> Array:
        """The two rolling constraints of (21) (rear and front wheel)."""
        xa = self._state(x)
        _, _, th, ph = split_last(xa)
        return mat(
            xa.shape[:-1],
            [
                [-np.sin(th), np.cos(th), 0.0, 0.0],
                [-np.sin(th + ph), np.cos(th + ph), self.l * np.cos(ph), 0.0],
            ],
        )

    def _check_R_domain(self, x: Array) -> None:
        # tan(phi) needs |phi| < pi/2; one state compares a float (np.all costs ~4 us,
        # a measurable part of the plant node's step, which calls this for the yaw rate)
        inside = abs(x[3]) < _HALF_PI if x.ndim == 1 else np.all(np.abs(x[..., 3]) < _HALF_PI)
        if not inside:
            self._require_chart(x, only="phi")

    def _R_entries(self, xs: Sequence[Any], xp: ModuleType) -> tuple[tuple[Any, Any], ...]:
        _, _, th, ph = xs
        return ((xp.cos(th), 0.0), (xp.sin(th), 0.0), (xp.tan(ph) / self.l, 0.0), (0.0, 1.0))

    def _frame(self, xs: Sequence[Any], xp: ModuleType) -> tuple[Any, ...]:
        """Goal-frame position ``xl, yl`` and ``cos, sin`` of thl and of phi."""
        xl, yl, thl = planar_goal_frame(xs, self._goal_frame)
        ph = xs[3]
        return xl, yl, xp.cos(thl), xp.sin(thl), xp.cos(ph), xp.sin(ph)

    def _z_parts(self, xs: Sequence[Any], xp: ModuleType) -> list[Any]:
        return self._z_of(*self._frame(xs, xp))

    def _z_of(self, xl: Any, yl: Any, c: Any, s: Any, cp: Any, sp: Any) -> list[Any]:
        """``z = (xl, tan ph / (l c^3), tan thl, yl)`` from the goal frame."""
        return [xl, (sp / cp) / (self.l * c**3), s / c, yl]

    def _Tm_entries(self, c: Any, s: Any, cp: Any, sp: Any) -> tuple[tuple[Any, Any], ...]:
        return (
            (1.0 / c, 0.0),
            (-3.0 * s * sp * sp / (self.l * c * c), self.l * c**3 * cp * cp),
        )

    def _Tm(self, x: Array) -> Array:
        xs, xp = components(x)
        return mat(x.shape[:-1], self._Tm_entries(*self._frame(xs, xp)[2:]))

    def _Tm_inv(self, x: Array) -> Array:
        """Lower-triangular inverse ``[[c, 0], [3 s tp^2/(l^2 c^4), 1/(l c^3 cp^2)]]``."""
        xs, xp = components(x)
        c, s, cp, sp = self._frame(xs, xp)[2:]
        tp = sp / cp
        return mat(
            x.shape[:-1],
            [[c, 0.0], [3.0 * s * tp * tp / (self.l**2 * c**4), 1.0 / (self.l * c**3 * cp * cp)]],
        )

    def _rate_entries(
        self, c: Any, s: Any, cp: Any, sp: Any, thd: Any, phd: Any
    ) -> tuple[tuple[Any, Any], ...]:
        """Hand-derived partials of Tm in (theta, phi) contracted with (thdot, phidot)."""
        l = self.l
        c2 = c * c
        return (
            (s / c2 * thd, 0.0),
            (
                (-3.0 / l)
                * (sp * sp * (c2 + 2.0 * s * s) / (c2 * c) * thd + 2.0 * sp * cp * s / c2 * phd),
                -l * c2 * cp * (3.0 * s * cp * thd + 2.0 * c * sp * phd),
            ),
        )

    def _Tm_rate(self, x: Array, xdot: Array) -> Array:
        _, _, thd, phd = split_last(xdot)
        xs, xp = components(x)
        return mat(x.shape[:-1], self._rate_entries(*self._frame(xs, xp)[2:], thd, phd))

    def _chained_parts(self, xs: Sequence[Any], vs: Sequence[Any], xp: ModuleType
                       ) -> ChainedParts:
        frame = self._frame(xs, xp)
        _, _, c, s, cp, sp = frame
        u, phd = vs
        l = self.l
        w = (c * u, (phd + 3.0 * s * sp * sp * u / (l * c)) / (l * c**3 * cp * cp))
        rate = self._rate_entries(c, s, cp, sp, u * (sp / cp) / l, phd)
        return ChainedParts(self._z_of(*frame), self._Tm_entries(c, s, cp, sp), w, rate)

    def _M(self, x: Array) -> Array:
        _, _, th, ph = split_last(x)
        return mat(
            x.shape[:-1],
            [
                [np.cos(th), 0.0],
                [np.sin(th), 0.0],
                [self.l * np.sin(ph) * np.cos(ph), 0.0],
                [0.0, 1.0],
            ],
        )

    def _B_entries(self, xs: Sequence[Any], xp: ModuleType) -> tuple[tuple[Any, Any], ...]:
        sp = xp.sin(xs[3])
        return ((1.0 + sp * sp, 0.0), (0.0, 1.0))

    def _B_inv_entries(self, xs: Sequence[Any], xp: ModuleType) -> tuple[tuple[Any, Any], ...]:
        sp = xp.sin(xs[3])
        return ((1.0 / (1.0 + sp * sp), 0.0), (0.0, 1.0))
