"""Free-flying space robot: state (phi, th1, th2), reduced velocity (th1dot, th2dot).

Vehicle angle phi (pinned at its centre of mass), relative arm joints th1,
th2; links of length l with point masses m at their ends.  Zero angular
momentum (checked symbolically in the tests):
``p1 phid + p2 th1d + p3 th2d + p4 cos th2 (2 phid + 2 th1d + th2d) = 0``
with ``p1 = J + 3 m l^2, p2 = 3 m l^2, p3 = p4 = m l^2``.  Only the ratios
p/p1 matter (they are the kinematic knowledge the constraint map needs), so
they are stored normalised to p1 = 1.  With ``c = cos th2, D = p1 + 2 p4 c``:
``phid = A1 th1d + A2 th2d``, ``A1 = -(p2 + 2 p4 c)/D``, ``A2 = -(p3 + p4 c)/D``.

Joint torques act on the relative joints: ``M T = (0, T1, T2)``, ``B = I``.

Chained form (8) about (phi*, th1*, th2*):
``z1 = th1 - th1*, z2 = A1(th2) - A1(th2*),``
``z3 = phi - phi* - (P(th2) - P(th2*)) - A1(th2*) (th1 - th1*)`` with P' = A2;
``w1 = th1d, w2 = A1'(th2) th2d``, ``A1' = 2 p4 (p1 - p2) sin th2 / D^2``.
Closed form:  A2 = -1/2 - (p3 - p1/2)/D, so
``P = -th2/2 - (p3 - p1/2) G(th2)``, G the smooth antiderivative of 1/(a + b cos)
(a = p1, b = 2 p4, a > |b|):
``G = (2/S) (th/2 - atan((1-k) sin th / ((1+k) + (1-k) cos th)))``,
``S = sqrt(a^2 - b^2), k = sqrt((a-b)/(a+b))`` (equal to (2/S) atan(k tan(th/2))
on (-pi, pi) but continuous everywhere).
Chart: th2 strictly inside the interval (k pi, (k+1) pi) that holds th2*;
there z2 <-> th2 is one-to-one and z2 is confined to A1's range.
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
from .errors import NhInputError, check_number

PAPER_J, PAPER_M, PAPER_L = 20.0, 5.0, 1.0


def momentum_ratios(J: float, m: float, l: float) -> tuple[float, float, float, float]:
    """``(p1, p2, p3, p4) = (J + 3 m l^2, 3 m l^2, m l^2, m l^2)``."""
    ml2 = m * l * l
    return (J + 3.0 * ml2, 3.0 * ml2, ml2, ml2)


class SpaceRobot(KinematicSystem):
    """Kinematics of the space robot from ``p = (p1..p4)`` or ``(J, m, l)``."""

    name = "space"
    config_names = ("phi", "th1", "th2")
    velocity_names = ("th1dot", "th2dot")
    actuator_names = ("T1", "T2")
    chained_dim = 3
    symmetric = True

    def __init__(
        self,
        goal: Sequence[float] | Array | None = None,
        *,
        p: Sequence[float] | None = None,
        J: float | None = None,
        m: float | None = None,
        l: float | None = None,
    ) -> None:
        if p is not None:
            if not (J is None and m is None and l is None):
                raise NhInputError(f"{self.name}: give either p=(p1..p4) or (J, m, l), not both")
            try:
                pa = np.asarray(p, dtype=float)
            except (TypeError, ValueError):
                raise NhInputError(f"{self.name}: p={p!r} is not numeric") from None
            if pa.shape != (4,) or not np.isfinite(pa).all():
                raise NhInputError(f"{self.name}: p={p!r} must be 4 finite numbers (p1..p4)")
            p1 = check_number(f"{self.name}: parameter p1", pa[0])
            q = tuple(float(v) / p1 for v in pa)
        else:
            Jv = check_number(f"{self.name}: parameter J", PAPER_J if J is None else J)
            mv = check_number(f"{self.name}: parameter m", PAPER_M if m is None else m)
            lv = check_number(f"{self.name}: parameter l", PAPER_L if l is None else l)
            q = tuple(v / momentum_ratios(Jv, mv, lv)[0] for v in momentum_ratios(Jv, mv, lv))
        q1, q2, q3, q4 = q
        if not 2.0 * abs(q4) < q1:
            raise NhInputError(
                f"{self.name}: p1 + 2 p4 cos(th2) must not vanish; need p1 > 2|p4|, got p={q}"
            )
        if q4 == 0.0 or q1 == q2:
            raise NhInputError(
                f"{self.name}: A1' = 2 p4 (p1 - p2) sin(th2)/D^2 vanishes identically "
                f"(p4 = 0 or p1 = p2): not nonholonomic, got p={q}"
            )
        #: momentum ratios (p1..p4)/p1; ``p`` itself is the actuator count.
        self.ratios: tuple[float, float, float, float] = (q1, q2, q3, q4)
        self._q = self.ratios
        a, b = q1, 2.0 * q4
        self._S = math.sqrt(a * a - b * b)
        self._k = math.sqrt((a - b) / (a + b))
        self._K = 2.0 * q4 * (q1 - q2)
        super().__init__(goal)
        th2g = float(self.goal[2])
        self._A1g = float(self.A1(th2g))
        self._Pg = float(self.P(th2g))

    @classmethod
    def default_goal(cls) -> Array:
        return np.array([0.0, 0.0, math.radians(75.0)])

    @property
    def params(self) -> dict[str, float]:
        return {f"p{i + 1}": v for i, v in enumerate(self.ratios)}

    # ------------------------------------------------------- closed-form maps
    def _D(self, c: Array) -> Array:
        return self._q[0] + 2.0 * self._q[3] * c

    def A1(self, th2: Array | float) -> Array:
        """``A1 = -(p2 + 2 p4 c)/(p1 + 2 p4 c)``."""
        return self._A1_of(np.cos(th2))

    def A2(self, th2: Array | float) -> Array:
        """``A2 = -(p3 + p4 c)/(p1 + 2 p4 c)``."""
        return self._A2_of(np.cos(th2))

    def _A1_of(self, c: Any) -> Any:
        return -(self._q[1] + 2.0 * self._q[3] * c) / self._D(c)

    def _A2_of(self, c: Any) -> Any:
        return -(self._q[2] + self._q[3] * c) / self._D(c)

    def A1_prime(self, th2: Array | float) -> Array:
        """``dA1/dth2 = 2 p4 (p1 - p2) sin th2 / D^2``."""
        return self._K * np.sin(th2) / self._D(np.cos(th2)) ** 2

    def P(self, th2: Array | float) -> Array:
        """Antiderivative of A2 (module docstring), smooth for all th2."""
        th = np.asarray(th2, dtype=float)
        return self._P_of(th, np.cos(th), np.sin(th), np.arctan)

    def _P_of(self, th: Any, c: Any, s: Any, atan: Any) -> Any:
        k = self._k
        G = (2.0 / self._S) * (0.5 * th - atan((1.0 - k) * s / ((1.0 + k) + (1.0 - k) * c)))
        return -0.5 * th - (self._q[2] - 0.5 * self._q[0]) * G

    # ------------------------------------------------------------------ chart
    def _validate_goal(self, goal: Array) -> None:
        # the chart is the interval (k pi, (k + 1) pi) of th2 that holds the goal
        self._interval_index = math.floor(float(goal[2]) / math.pi)
        self._interval_mid = (self._interval_index + 0.5) * math.pi
        super()._validate_goal(goal)

    def _chart_values(self, xs: Sequence[Any]) -> tuple[tuple[Any, Any], ...]:
        th2 = xs[2]
        # distance to the nearer end of (k pi, (k + 1) pi)
        return ((th2, 0.5 * math.pi - abs(th2 - self._interval_mid)),)

    def _chart_names(self) -> tuple[tuple[str, str], ...]:
        k = self._interval_index
        return (("th2", f"{k}*pi < th2 < {k + 1}*pi" if k else "0 < th2 < pi"),)

    def chained_z2_interval(self, margin: float = 0.0) -> tuple[float, float]:
        """A1 over ``th2`` in the goal's interval shrunk by ``margin`` (cos th2 in +-cos m)."""
        m = min(max(margin, 0.0), 0.5 * math.pi)
        ends = (float(self.A1(m)) - self._A1g, float(self.A1(math.pi - m)) - self._A1g)
        return (min(ends), max(ends))

    def momentum_constraint(self, x: object) -> Array:
        """Angular momentum / p1: ``[D, p2 + 2 p4 c, p3 + p4 c] . xdot = 0``."""
        xa = self._state(x)
        c = np.cos(split_last(xa)[2])
        q = self._q
        return mat(xa.shape[:-1], [[self._D(c), q[1] + 2.0 * q[3] * c, q[2] + q[3] * c]])

    # ------------------------------------------------------------- kinematics
    def _R_entries(self, xs: Sequence[Any], xp: ModuleType) -> tuple[tuple[Any, Any], ...]:
        c = xp.cos(xs[2])
        return ((self._A1_of(c), self._A2_of(c)), (1.0, 0.0), (0.0, 1.0))

    def _z_parts(self, xs: Sequence[Any], xp: ModuleType) -> list[Any]:
        return self._z_of(xs, xp.cos(xs[2]), xp.sin(xs[2]), xp)

    def _z_of(self, xs: Sequence[Any], c: Any, s: Any, xp: ModuleType) -> list[Any]:
        g = self._goal
        phi, th1, th2 = xs
        d1 = th1 - g[1]
        P = self._P_of(th2, c, s, math.atan if xp is math else np.arctan)
        return [d1, self._A1_of(c) - self._A1g, phi - g[0] - (P - self._Pg) - self._A1g * d1]

    def _Tm(self, x: Array) -> Array:
        th2 = split_last(x)[2]
        return mat(
            x.shape[:-1], [[1.0, 0.0], [0.0, self._D(np.cos(th2)) ** 2 / (self._K * np.sin(th2))]]
        )

    def _Tm_inv(self, x: Array) -> Array:
        th2 = split_last(x)[2]
        return mat(x.shape[:-1], [[1.0, 0.0], [0.0, self.A1_prime(th2)]])

    def _inv_rate(self, c: Array, s: Array, th2dot: Array) -> Array:
        """``d(1/A1')/dth2 . th2dot = -D (4 p4 s^2 + D c) / (K s^2) . th2dot``."""
        D = self._D(c)
        return -D * (4.0 * self._q[3] * s * s + D * c) / (self._K * s * s) * th2dot

    def _Tm_rate(self, x: Array, xdot: Array) -> Array:
        th2 = split_last(x)[2]
        rate = self._inv_rate(np.cos(th2), np.sin(th2), split_last(xdot)[2])
        return mat(x.shape[:-1], [[0.0, 0.0], [0.0, rate]])

    def _chained_parts(self, xs: Sequence[Any], vs: Sequence[Any], xp: ModuleType
                       ) -> ChainedParts:
        th2 = xs[2]
        th1d, th2d = vs
        c, s = xp.cos(th2), xp.sin(th2)
        D = self._D(c)
        Tm = ((1.0, 0.0), (0.0, D * D / (self._K * s)))
        w = (th1d, self._K * s / (D * D) * th2d)
        rate = ((0.0, 0.0), (0.0, self._inv_rate(c, s, th2d)))
        return ChainedParts(self._z_of(xs, c, s, xp), Tm, w, rate)

    # -------------------------------------------------------------- actuators
    def _M(self, x: Array) -> Array:
        return mat(x.shape[:-1], [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])

    def _B_entries(self, xs: Sequence[Any], xp: ModuleType) -> tuple[tuple[Any, Any], ...]:
        return ((1.0, 0.0), (0.0, 1.0))

    def _B_inv_entries(self, xs: Sequence[Any], xp: ModuleType) -> tuple[tuple[Any, Any], ...]:
        return self._B_entries(xs, xp)  # B = I
