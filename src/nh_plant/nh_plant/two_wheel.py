"""Two-wheel mobile robot, paper eq. (20).

Configuration x = (x, y, theta) of the axle, reduced velocity v = (u, omega).
Full model (1) with H* = diag(m, m, J), no Coriolis terms (H* constant), one
constraint  xdot cos(th) + ydot sin(th) = 0, i.e. A = [cos th, sin th, 0]:
the robot moves along (-sin th, cos th).  The wheel torques enter as

    M(x) T = [[-p1 sin th, -p1 sin th], [p1 cos th, p1 cos th], [p2, -p2]] T,

and the disturbance is a world-frame force (d1, d2) on the axle, generalized
force (d1, d2, 0).

Reduction (3):  R = [[-sin th, 0], [cos th, 0], [0, 1]]  (A R = 0),

    H   = R^T H* R = diag(m, J)
    Vcc = R^T H* Rdot = m omega [[sin th cos th - cos th sin th, 0], [0, 0]] = 0
    B   = R^T M = [[p1, p1], [p2, -p2]]       (F = (p1 (T1+T2), p2 (T1-T2)))
    F_d = R^T (d1, d2, 0) = (-d1 sin th + d2 cos th, 0)

so  m udot = p1 (T1+T2) - d1 sin th + d2 cos th,  J omegadot = p2 (T1-T2),
exactly the paper's model with the multiplier lambda eliminated.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any, ClassVar

import numpy as np

from .model_base import Array, ReducedModel, half_angle_sincos, kernel_constants, stack_matrix
from .params import TwoWheelParams


class TwoWheelModel(ReducedModel):
    """True dynamics of the two-wheel robot (see module docstring)."""

    name: ClassVar[str] = "two_wheel"
    config_names: ClassVar[tuple[str, ...]] = ("x", "y", "theta")
    velocity_names: ClassVar[tuple[str, ...]] = ("u", "omega")
    actuator_names: ClassVar[tuple[str, ...]] = ("T1", "T2")
    disturbance_names: ClassVar[tuple[str, ...]] = ("d1", "d2")
    active: ClassVar[tuple[int, ...]] = (2,)
    cyclic: ClassVar[tuple[int, ...]] = (0, 1)
    symmetric: ClassVar[bool] = False

    def __init__(self, params: TwoWheelParams | None = None) -> None:
        p = params if params is not None else TwoWheelParams()
        super().__init__(p)
        self.m, self.J, self.p1, self.p2 = p.m, p.J, p.p1, p.p2
        self._k = kernel_constants(0.5, 1.0, 2.0, -1.0)

    # ------------------------------------------------------------------ matrices
    def full_inertia(self, x: Array) -> Array:
        out = np.zeros(np.shape(x)[:-1] + (3, 3))
        out[..., 0, 0] = out[..., 1, 1] = self.m
        out[..., 2, 2] = self.J
        return out

    def constraint_map(self, x: Array) -> Array:
        th = x[..., 2]
        s, c = np.sin(th), np.cos(th)
        return stack_matrix([[-s, 0.0], [c, 0.0], [0.0, 1.0]], th.shape)

    def reduced_inertia(self, x: Array) -> Array:
        return stack_matrix([[self.m, 0.0], [0.0, self.J]], np.shape(x)[:-1])

    def coriolis_matrix(self, x: Array, v: Array) -> Array:
        return np.zeros(np.broadcast_shapes(np.shape(x)[:-1], np.shape(v)[:-1]) + (2, 2))

    def actuator_map(self, x: Array) -> Array:
        p1, p2 = self.p1, self.p2
        return stack_matrix([[p1, p1], [p2, -p2]], np.shape(x)[:-1])

    def disturbance_map(self, x: Array) -> Array:
        th = x[..., 2]
        return stack_matrix([[-np.sin(th), np.cos(th)], [0.0, 0.0]], th.shape)

    # ------------------------------------------------------------------ kernel
    def prepare(self, T: list[Any], d: list[Any] | None) -> tuple[Any, ...]:
        """Held accelerations (p1 (T1+T2)/m, p2 (T1-T2)/J) and world force / m."""
        T1, T2 = T
        au = (T1 + T2) * (self.p1 / self.m)
        aw = (T1 - T2) * (self.p2 / self.J)
        if d is None:
            return (au, aw, None, None)
        im = 1.0 / self.m
        return (au, aw, d[0] * im, d[1] * im)

    def rates(self, ys: list[Any], args: tuple[Any, ...], xp: ModuleType) -> list[Any]:
        """[thdot, udot, omegadot, xdot, ydot] for ys = [th, u, omega]."""
        th, u, om = ys
        au, aw, e1, e2 = args
        half, one, two, minus_one = self._k[xp]
        s, c = half_angle_sincos(th, xp, half, one, two)
        if e1 is not None:  # (-d1 sin th + d2 cos th) / m
            fd = e2 * c
            fd -= e1 * s
            fd += au
            au = fd
        dx = u * s
        dx *= minus_one
        return [om, au, aw, dx, u * c]
