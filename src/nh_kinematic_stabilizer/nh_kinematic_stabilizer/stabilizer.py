"""Kinematic stabilizer: desired reduced velocity v_d and its derivative along the motion.

For a system with chained chart ``z(x)`` and input transform ``v = Tm(x) w``:

1. ``w** = law(t, z)`` (laws.py), then, where the chart confines z2 to an
   interval (hopping: r > 0; space robot: the range of A1), the z2 channel
   is saturated (see :func:`smooth_clip`): writing ``w2 = k (tau - z2)``
   with ``k = law.z2_gain``, the target ``tau = z2 + w2/k`` is replaced by
   ``clip(tau)`` in ``[lo, hi]`` = the z2 range over the chart shrunk by
   ``z2_margin``.  Then ``z2' = k (clip(tau) - z2)`` can never carry z2 out
   of [lo, hi] (nor further out, if it starts outside), and near the goal
   (``tau`` in the linear part of the clip) the law is unchanged.
2. ``v** = Tm(x) w**``.
3. Theorem 1 smoothing: ``v_d = s(rho) v**`` with the quintic smoothstep
   ``s = 10 q^3 - 15 q^4 + 6 q^5``, ``q = clip((rho - eps/2)/(eps/2), 0, 1)``:
   s = 1 for rho >= eps (so v_d = v** outside the ball, condition a),
   s = 0 for rho <= eps/2, C^2 in between (the paper's "smoothly connecting
   v** with the zero input inside B_eps").
4. ``vdot_d`` is the total derivative along the measured motion
   ``xdot = R(x) v``: with ``w = Tm^-1 v`` the chained field gives ``zdot``,
   ``wdot = dw/dt + dw/dz zdot``, and
   ``vdot_d = s (dTm/dt w** + Tm wdot) + s'(rho) (drho/dz . zdot) v**``.
   All analytic, no differencing: ``dw/dz zdot`` and ``drho/dz . zdot`` come
   contracted from the law's generated code (laws.py, ``_rate_parts``), ``dTm/dt``
   from the kinematics.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from nh_kinematics.base import split_last, stack_parts
from nh_kinematics.errors import check_number

from nh_kinematics import KinematicSystem, NhInputError

from .laws import ChainedLaw, default_law_name, make_law

Array = np.ndarray


class StabilizerOutput(NamedTuple):
    """Result of :meth:`KinematicStabilizer.compute` (batch shapes as the input)."""

    v_d: Array  # [..., r] desired reduced velocity
    vdot_d: Array  # [..., r] its total time derivative along xdot = R(x) v
    rho: Array  # [...] homogeneous norm of z
    inside_ball: Array  # [...] bool, rho <= eps
    z: Array  # [..., d] chained coordinates
    w: Array  # [..., 2] chained input behind v_d (v_d = Tm(x) w)


def one_state_output(buf: Array, eps: float) -> StabilizerOutput:
    """One state's output as views of one array ``buf`` = (the blend's ``v_d1, v_d2,
    vdot_d1, vdot_d2, s w1, s w2, rho``, then z): one allocation, not six."""
    return StabilizerOutput(buf[0:2], buf[2:4], buf[6], np.bool_(buf[6] <= eps), buf[7:],
                            buf[4:6])


def smoothstep(rho: Array, eps: float) -> tuple[Array, Array]:
    """Quintic blend ``s(rho)`` from 0 (rho <= eps/2) to 1 (rho >= eps) and ``ds/drho``."""
    if type(rho) is float and rho >= eps:  # outside the ball (the common case)
        return 1.0, 0.0
    h = 0.5 * eps
    q = (rho - h) / h
    if np.ndim(q) == 0:
        q = min(max(float(q), 0.0), 1.0)
    else:
        q = np.clip(q, 0.0, 1.0)
    q2 = q * q
    s = q2 * q * (10.0 + q * (-15.0 + 6.0 * q))
    ds = 30.0 * q2 * (1.0 - q) ** 2 / h
    return s, ds


def _soft_limit(tau: Array, b: float, soft: float, sign: float) -> tuple[Array, Array]:
    """Past the band edge ``b`` (on the side ``sign``: +1 upper, -1 lower) replace tau by
    ``b + sign soft tanh(sign (tau - b)/soft)``; elsewhere tau itself (bit-exact)."""
    u = sign * (tau - b)
    if type(u) is float or np.ndim(u) == 0:
        if u <= 0.0:
            return tau, 1.0
        th = math.tanh(float(u) / soft)
        return b + sign * soft * th, 1.0 - th * th
    pos = u > 0.0
    th = np.tanh(np.maximum(u, 0.0) / soft)
    return np.where(pos, b + sign * soft * th, tau), np.where(pos, 1.0 - th * th, 1.0)


def smooth_clip(
    tau: Array, lo: float, hi: float, soft_lo: float, soft_hi: float
) -> tuple[Array, Array]:
    """C^2 saturation into (lo, hi) and its derivative.

    Identity on ``[lo + soft_lo, hi - soft_hi]``; beyond, ``b + soft tanh((tau - b)/soft)``
    (b the band's edge) approaches the bound without reaching it (tanh''(0) = 0
    makes the joins C^2).  An infinite bound is not clipped.
    """
    if type(tau) is float and lo + soft_lo <= tau <= hi - soft_hi:  # one state, linear part
        return tau, 1.0
    out, d = tau, 1.0
    if math.isfinite(hi):
        out, d = _soft_limit(out, hi - soft_hi, soft_hi, 1.0)
    if math.isfinite(lo):
        out, d2 = _soft_limit(out, lo + soft_lo, soft_lo, -1.0)
        d = d * d2
    return out, d


class KinematicStabilizer:
    """Desired velocity generator of Theorem 1 for one kinematic system.

    ``law``: a :class:`ChainedLaw`, a law name, or None (the rho-exponential
    law for ``system.chained_dim``).  ``eps``: radius of the ball B_eps in rho
    where v_d is blended to zero.  ``singular_margin``: states closer than
    this to the chart's singular set raise SingularStateError.
    ``z2_margin``: the z2 saturation keeps the state at least this far (in
    chart units: rad for the space robot's th2, length for the hopping
    robot's r) from the singular set; it is reduced to half the goal's own
    margin if the goal is closer.  ``soft_fraction``: width of each soft band
    of the clip as a fraction of the distance from 0 to that bound.
    """

    def __init__(
        self,
        system: KinematicSystem,
        law: ChainedLaw | str | None = None,
        eps: float = 1e-3,
        singular_margin: float = 1e-3,
        z2_margin: float = 0.1,
        soft_fraction: float = 0.5,
        time_scale: float = 1.0,
    ) -> None:
        if not isinstance(system, KinematicSystem):
            raise NhInputError(f"system must be a KinematicSystem, got {type(system).__name__}")
        self.system = system
        if law is None:
            law = default_law_name(system.chained_dim)
        self.law: ChainedLaw = make_law(law) if isinstance(law, str) else law
        if not isinstance(self.law, ChainedLaw):
            raise NhInputError(f"{system.name}: law must be a ChainedLaw or a name, got {law!r}")
        if self.law.chained_dim != system.chained_dim:
            raise NhInputError(
                f"{system.name}: law {self.law.name} has chained_dim {self.law.chained_dim}, "
                f"the system needs {system.chained_dim}"
            )
        self.eps = check_number(f"{system.name}: eps", eps)
        self.singular_margin = check_number(f"{system.name}: singular_margin", singular_margin,
                                            ">= 0")
        z2m = check_number(f"{system.name}: z2_margin", z2_margin, ">= 0")
        frac = check_number(f"{system.name}: soft_fraction", soft_fraction)
        self.time_scale = check_number(f"{system.name}: time_scale", time_scale)
        if frac >= 1.0:
            raise NhInputError(f"{system.name}: soft_fraction={frac} must be < 1")
        goal_margin = float(system.chart_margin(system.goal))
        self.z2_margin = min(max(z2m, self.singular_margin), 0.5 * goal_margin)
        lo, hi = system.chained_z2_interval(self.z2_margin)
        if not lo < 0.0 < hi:
            raise NhInputError(f"{system.name}: z2 interval ({lo}, {hi}) does not contain 0")
        self.z2_interval = (lo, hi)
        self._soft = (
            frac * -lo if math.isfinite(lo) else 1.0,
            frac * hi if math.isfinite(hi) else 1.0,
        )
        self._saturate = math.isfinite(lo) or math.isfinite(hi)
        self._z_origin = (0.0,) * system.chained_dim  # where the law is taken in the ball

    def __repr__(self) -> str:
        return (
            f"KinematicStabilizer({self.system.name}, law={self.law!r}, eps={self.eps}, "
            f"z2_interval={self.z2_interval})"
        )

    # ------------------------------------------------------------------ core
    # Written by component (nh_kinematics.base.ChainedParts): Python floats for one
    # state -- the node's hot path, a tenth of numpy's cost on 2-vectors -- and
    # arrays for a batch, with the same statements.
    def _law_rates(self, t: Any, zs: Sequence[Any], ms: Sequence[Any]) -> tuple[Any, ...]:
        """``(w1, w2, w1', w2', rho, rho')`` of the law with the z2 saturation (module
        docstring, step 1) and the time scale; ``'`` is the total derivative along the
        motion whose chained input is ``ms`` (the law's generated ``rate`` code)."""
        a = self.time_scale
        w1, w2, dt1, dt2, dz1, dz2, rho, rhodot = self.law._rate_parts(
            t * a if a != 1.0 else t, zs, ms)
        # time scale a: w_s(t, z) = a w(a t, z), the same closed-loop paths a times as fast
        if a != 1.0:
            dt1, dt2 = a * dt1, a * dt2
        wd1, wd2 = dt1 + dz1, dt2 + dz2
        if self._saturate:
            k = self.law.z2_gain
            lo, hi = self.z2_interval
            c, dc = smooth_clip(zs[1] + w2 / k, lo, hi, *self._soft)
            w2 = k * (c - zs[1])
            wd2 = dc * wd2 + k * (dc - 1.0) * ms[1]  # d/dt k (c - z2), with z2' = m2
        if a != 1.0:
            w1, w2, wd1, wd2 = a * w1, a * w2, a * wd1, a * wd2
        return w1, w2, wd1, wd2, rho, rhodot

    def compute(self, t: float | Array, x: object, v: object) -> StabilizerOutput:
        """v_d, vdot_d (module docstring) at time t, state x, measured velocity v."""
        ta = t if type(t) is float and math.isfinite(t) else self.law._t(t)
        z, Tm, w_meas, Tm_rate = self.system.chained_parts(x, v, self.singular_margin)
        # v_d = 0 in the inner ball: there the law is evaluated at z = 0 (finite, no 1/rho
        # blow-up; s = s' = 0 there, so only finiteness matters). One state: the law at z
        # gives rho too, and is redone at 0 if inside.
        if type(z[0]) is float:
            rates = self._one_state_rates(ta, z, w_meas, self.eps)
        else:
            rho = self.law._rho_parts(z)
            inner = rho <= 0.5 * self.eps
            zl = [np.where(inner, 0.0, zk) for zk in z] if inner.any() else z
            w1, w2, wd1, wd2, _, rhodot = self._law_rates(ta, zl, w_meas)
            rates = (w1, w2, wd1, wd2, rho, rhodot)
        blended = self._blend(rates, Tm, Tm_rate, self.eps)
        if type(z[0]) is type(rates[0]) is float:  # one state, scalar law path: one array
            return one_state_output(np.array((*blended, *z)), self.eps)
        vd1, vd2, ad1, ad2, sw1, sw2, rho = blended
        return StabilizerOutput(stack_parts((vd1, vd2)), stack_parts((ad1, ad2)),
                                np.asarray(rho), np.asarray(rho <= self.eps), stack_parts(z),
                                stack_parts((sw1, sw2)))

    def _one_state_rates(self, ta: float, z: Sequence[float], w_meas: Sequence[float],
                         eps: float) -> tuple[float, ...]:
        """The law's rates for one state, at z = 0 inside the inner ball (see compute).
        (``eps`` is an argument, not ``self.eps``: the compiled batch engine passes each
        start's own.)"""
        w1, w2, wd1, wd2, rho, rhodot = self._law_rates(ta, z, w_meas)
        if rho <= 0.5 * eps:
            w1, w2, wd1, wd2, _, rhodot = self._law_rates(ta, self._z_origin, w_meas)
        return w1, w2, wd1, wd2, rho, rhodot

    def _blend(self, rates: Sequence[Any], Tm: Any, Tm_rate: Any, eps: Any
               ) -> tuple[Any, ...]:
        """Theorem 1's v_d = s(rho) Tm w and its total derivative from the law's
        ``(w1, w2, w1', w2', rho, rho')``: ``(v_d1, v_d2, vdot_d1, vdot_d2, s w1, s w2,
        rho)``, floats or arrays (``eps``: a number, or one per start)."""
        w1, w2, wd1, wd2, rho, rhodot = rates
        (a, b), (c, d) = Tm
        (ra, rb), (rc, rd) = Tm_rate
        s, ds = smoothstep(rho, eps)
        v1, v2 = a * w1 + b * w2, c * w1 + d * w2
        g = ds * rhodot  # s'(rho) rhodot
        vd1 = s * (ra * w1 + rb * w2 + a * wd1 + b * wd2) + g * v1
        vd2 = s * (rc * w1 + rd * w2 + c * wd1 + d * wd2) + g * v2
        return s * v1, s * v2, vd1, vd2, s * w1, s * w2, rho

    def chained_input(self, t: float | Array, z: object) -> Array:
        """``w**(t, z)``: the law with the z2 saturation, before the Theorem 1 blend."""
        za = self.law._z(z)
        zs = za.tolist() if za.ndim == 1 else split_last(za)
        w1, w2 = self._law_rates(self.law._t(t), zs, (0.0, 0.0))[:2]
        return stack_parts((w1, w2))

    def desired_velocity(self, t: float | Array, x: object) -> Array:
        """v_d only (used for closed-loop kinematic simulation ``xdot = R(x) v_d``)."""
        zero = np.zeros(np.shape(x)[:-1] + (self.system.r,))
        return self.compute(t, x, zero).v_d


__all__ = ["KinematicStabilizer", "StabilizerOutput", "one_state_output", "smooth_clip",
           "smoothstep"]
