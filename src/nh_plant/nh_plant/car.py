"""Three-wheel (car-like) robot, paper eq. (21).

Configuration x = (x, y, theta, phi): rear-axle position, body angle,
steering angle; reduced velocity v = (u, phidot) with u the rear-axle speed.
Full model (1):  M(x) T = H* xddot + A^T lambda,  A xdot = 0, with

    M  = [[cos th, 0], [sin th, 0], [l sin ph cos ph, 0], [0, 1]]
    H* = [[m,0,0,0], [0,m,0,0], [0,0,I_r+I_f,I_f], [0,0,I_f,I_f]]   (constant)
    A  = [[-sin th, cos th, 0, 0], [-sin(th+ph), cos(th+ph), l cos ph, 0]]

(the seed's second printed matrix is A^T, the multiplier term).  The
disturbance, if used, is a world-frame force (d1, d2) on the rear axle point:
generalized force (d1, d2, 0, 0).

Reduction (3) with t = tan ph, sec^2 = 1 + t^2:

    R   = [[cos th, 0], [sin th, 0], [t/l, 0], [0, 1]]          (A R = 0)
    H   = R^T H* R = [[m + (I_r+I_f) t^2/l^2, I_f t/l], [I_f t/l, I_f]]
    Rdot v = u (-sin th thdot, cos th thdot, sec^2 phidot/l, 0), thdot = u t/l
    Vcc = R^T H* Rdot = [[(I_r+I_f) t sec^2 phidot/l^2, 0], [I_f sec^2 phidot/l, 0]]
    c   = Vcc v = u phidot sec^2 ((I_r+I_f) t/l^2, I_f/l)
    B   = R^T M = diag(1 + sin^2 ph, 1)
    F_d = R^T (d1, d2, 0, 0) = (d1 cos th + d2 sin th, 0)

(the x, y parts of R^T H* Rdot cancel:  m(-cos sin + sin cos) u thdot = 0).
Solving the 2x2 system in closed form (det H = I_f (m + I_r t^2/l^2)):

    udot   = (F1 - (t/l) F2 - I_r t sec^2 u phidot / l^2) / (m + I_r t^2 / l^2)
    phiddot = F2 / I_f - sec^2 u phidot / l - (t/l) udot.

Domain: |phi| < pi/2 (R has tan phi); theta is unrestricted for the plant.
"""

from __future__ import annotations

import math
from types import ModuleType
from typing import Any, ClassVar

import numpy as np

from .model_base import Array, ReducedModel, half_angle_sincos, kernel_constants, stack_matrix
from .params import CarParams

#: smallest admissible distance of |phi| from pi/2 (the plant's own singularity)
PHI_MARGIN = 1e-6


class CarModel(ReducedModel):
    """True dynamics of the car-like robot (see module docstring)."""

    name: ClassVar[str] = "car"
    config_names: ClassVar[tuple[str, ...]] = ("x", "y", "theta", "phi")
    velocity_names: ClassVar[tuple[str, ...]] = ("u", "phidot")
    actuator_names: ClassVar[tuple[str, ...]] = ("T1", "T2")
    disturbance_names: ClassVar[tuple[str, ...]] = ("d1", "d2")
    active: ClassVar[tuple[int, ...]] = (2, 3)
    cyclic: ClassVar[tuple[int, ...]] = (0, 1)
    symmetric: ClassVar[bool] = False

    def __init__(self, params: CarParams | None = None) -> None:
        p = params if params is not None else CarParams()
        super().__init__(p)
        self.m, self.I_f, self.I_r, self.l = p.m, p.I_f, p.I_r, p.l
        self._il = 1.0 / p.l
        self._kr = p.I_r / p.l**2
        self._iIf = 1.0 / p.I_f
        self._k = kernel_constants(0.5, 1.0, 2.0, p.m, 1.0 / p.l, -1.0 / p.l, p.I_r / p.l**2)

    # ------------------------------------------------------------------ matrices
    def full_inertia(self, x: Array) -> Array:
        m, If, Ir = self.m, self.I_f, self.I_r
        rows = [[m, 0.0, 0.0, 0.0], [0.0, m, 0.0, 0.0], [0.0, 0.0, Ir + If, If], [0.0, 0.0, If, If]]
        return stack_matrix(rows, np.shape(x)[:-1])

    def input_matrix(self, x: Array) -> Array:
        """The paper's M(x)[..., 4, 2] of (21) (generalized force M T)."""
        th, ph = x[..., 2], x[..., 3]
        rows = [
            [np.cos(th), 0.0],
            [np.sin(th), 0.0],
            [self.l * np.sin(ph) * np.cos(ph), 0.0],
            [0.0, 1.0],
        ]
        return stack_matrix(rows, th.shape)

    def constraint_map(self, x: Array) -> Array:
        th, ph = x[..., 2], x[..., 3]
        rows = [[np.cos(th), 0.0], [np.sin(th), 0.0], [np.tan(ph) / self.l, 0.0], [0.0, 1.0]]
        return stack_matrix(rows, th.shape)

    def reduced_inertia(self, x: Array) -> Array:
        t = np.tan(x[..., 3])
        l, If, Ir = self.l, self.I_f, self.I_r
        h12 = If * t / l
        return stack_matrix([[self.m + (Ir + If) * t * t / l**2, h12], [h12, If]], t.shape)

    def coriolis_matrix(self, x: Array, v: Array) -> Array:
        t = np.tan(x[..., 3])
        w = v[..., 1]
        k = (1.0 + t * t) * w / self.l
        zero = np.zeros(np.broadcast_shapes(t.shape, w.shape))
        rows = [[(self.I_r + self.I_f) * t * k / self.l, zero], [self.I_f * k, zero]]
        return stack_matrix(rows, zero.shape)

    def coriolis(self, x: Array, v: Array) -> Array:
        t = np.tan(x[..., 3])
        k = (1.0 + t * t) * v[..., 0] * v[..., 1] / self.l
        return np.stack(np.broadcast_arrays((self.I_r + self.I_f) * t * k / self.l,
                                            self.I_f * k), axis=-1)

    def actuator_map(self, x: Array) -> Array:
        s = np.sin(x[..., 3])
        return stack_matrix([[1.0 + s * s, 0.0], [0.0, 1.0]], s.shape)

    def disturbance_map(self, x: Array) -> Array:
        th = x[..., 2]
        return stack_matrix([[np.cos(th), np.sin(th)], [0.0, 0.0]], th.shape)

    # ------------------------------------------------------------------ domain
    def domain_error(self, x: Array) -> str | None:
        ph = np.abs(x[..., 3])
        bad = ph >= 0.5 * np.pi - PHI_MARGIN
        if np.any(bad):
            value = float(ph[bad].flat[0]) if ph.ndim else float(ph)
            return self._phi_message(value)
        return None

    def domain_error_scalar(self, xs: list[float]) -> str | None:
        ph = abs(xs[3])
        if ph >= 0.5 * math.pi - PHI_MARGIN:
            return self._phi_message(ph)
        return None

    @staticmethod
    def _phi_message(ph: float) -> str:
        return (f"car: |phi|={ph:.9g} is at or beyond the steering singularity pi/2 "
                f"(margin {PHI_MARGIN:g}); R(x) contains tan(phi)")

    # ------------------------------------------------------------------ kernel
    def prepare(self, T: list[Any], d: list[Any] | None) -> tuple[Any, ...]:
        """Held (T1, T2, T2/l, T2/I_f) and the world disturbance force."""
        T1, T2 = T
        if d is None:
            return (T1, T2 * self._il, T2 * self._iIf, None, None)
        return (T1, T2 * self._il, T2 * self._iIf, d[0], d[1])

    def rates(self, ys: list[Any], args: tuple[Any, ...], xp: ModuleType) -> list[Any]:
        """[thdot, phidot, udot, phiddot, xdot, ydot] for ys = [th, ph, u, phidot]."""
        th, ph, u, w = ys
        T1, T2l, T2i, d1, d2 = args
        half, one, two, m, il, nil, kr = self._k[xp]
        s, c = half_angle_sincos(th, xp, half, one, two)
        t = xp.tan(ph)
        tt = t * t
        sec2 = tt + one
        uw = u * w
        F1 = tt / sec2  # sin^2 ph
        F1 += one
        F1 *= T1  # (1 + sin^2 ph) T1
        if d1 is not None:
            F1 += d1 * c
            F1 += d2 * s
        g = t * sec2
        g *= uw
        g *= kr
        g += t * T2l  # (t/l) F2 + I_r t sec^2 u phidot / l^2
        den = kr * tt
        den += m
        F1 -= g
        F1 /= den  # udot
        wd = t * F1
        wd += sec2 * uw
        wd *= nil
        wd += T2i  # F2/I_f - (sec^2 u phidot + t udot)/l
        dth = t * il
        dth *= u
        return [dth, w, F1, wd, u * c, u * s]
