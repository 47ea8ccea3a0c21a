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
   All analytic (hand-derived Jacobians), no differencing.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from nh_kinematics.errors import check_number

from nh_kinematics import KinematicSystem, NhInputError, chained_vector_field

from .laws import ChainedLaw, LawTerms, default_law_name, make_law

Array = np.ndarray


class StabilizerOutput(NamedTuple):
    """Result of :meth:`KinematicStabilizer.compute` (batch shapes as the input)."""

    v_d: Array  # [..., r] desired reduced velocity
    vdot_d: Array  # [..., r] its total time derivative along xdot = R(x) v
    rho: Array  # [...] homogeneous norm of z
    inside_ball: Array  # [...] bool, rho <= eps
    z: Array  # [..., d] chained coordinates
    w: Array  # [..., 2] chained input behind v_d (v_d = Tm(x) w)


def smoothstep(rho: Array, eps: float) -> tuple[Array, Array]:
    """Quintic blend ``s(rho)`` from 0 (rho <= eps/2) to 1 (rho >= eps) and ``ds/drho``."""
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
    if np.ndim(u) == 0:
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

    def __repr__(self) -> str:
        return (
            f"KinematicStabilizer({self.system.name}, law={self.law!r}, eps={self.eps}, "
            f"z2_interval={self.z2_interval})"
        )

    # ------------------------------------------------------------------ core
    def _law_terms(self, t: Array, z: Array) -> LawTerms:
        """Law terms with the z2 saturation (module docstring, step 1) and time scale."""
        terms = self.law._full(t * self.time_scale if self.time_scale != 1.0 else t, z)
        if self._saturate:
            terms = self._saturated(terms, z)
        if self.time_scale != 1.0:
            # w_s(t, z) = a w(a t, z): the same closed-loop paths, traversed a times as fast.
            a = self.time_scale
            terms = terms._replace(w=a * terms.w, dw_dz=a * terms.dw_dz, dw_dt=a * a * terms.dw_dt)
        return terms

    def _saturated(self, terms: LawTerms, z: Array) -> LawTerms:
        """The z2 saturation of step 1 applied to (unscaled) law terms."""
        k = self.law.z2_gain
        w, J, dt = terms.w, terms.dw_dz, terms.dw_dt  # fresh arrays: edited in place
        z2 = z[..., 1]
        tau = z2 + w[..., 1] / k
        lo, hi = self.z2_interval
        c, dc = smooth_clip(tau, lo, hi, *self._soft)
        w[..., 1] = k * (c - z2)
        # d(w2)/dz = dc (k e2 + dw2/dz) - k e2 ;  d(w2)/dt = dc dw2/dt
        J[..., 1, :] *= np.asarray(dc)[..., None]
        J[..., 1, 1] += k * (dc - 1.0)
        dt[..., 1] *= dc
        return terms

    def compute(self, t: float | Array, x: object, v: object) -> StabilizerOutput:
        """v_d, vdot_d (module docstring) at time t, state x, measured velocity v."""
        ta = self.law._t(t)
        z, Tm, w_meas, Tm_rate = self.system.chained_terms(x, v, self.singular_margin)
        rho = self.law._rho(z)
        inner = np.asarray(rho <= 0.5 * self.eps)
        # v_d = 0 there: evaluate the law at z = 0 (finite, no 1/rho blow-up)
        lt = self._law_terms(ta, np.where(inner[..., None], 0.0, z) if inner.any() else z)
        w = lt.w
        zdot = chained_vector_field(z, w_meas)
        wdot = lt.dw_dt + (lt.dw_dz @ zdot[..., None])[..., 0]
        v_ss = (Tm @ w[..., None])[..., 0]
        vdot_ss = (Tm_rate @ w[..., None] + Tm @ wdot[..., None])[..., 0]
        s, ds = smoothstep(rho, self.eps)
        rhodot = (lt.drho_dz * zdot).sum(axis=-1)
        sv = np.asarray(s)[..., None]
        v_d = sv * v_ss
        vdot_d = sv * vdot_ss + np.asarray(ds * rhodot)[..., None] * v_ss
        return StabilizerOutput(
            v_d, vdot_d, np.asarray(rho), np.asarray(rho <= self.eps), z, sv * w
        )

    def chained_input(self, t: float | Array, z: object) -> Array:
        """``w**(t, z)``: the law with the z2 saturation, before the Theorem 1 blend."""
        za = self.law._z(z)
        return self._law_terms(self.law._t(t), za).w

    def desired_velocity(self, t: float | Array, x: object) -> Array:
        """v_d only (used for closed-loop kinematic simulation ``xdot = R(x) v_d``)."""
        zero = np.zeros(np.shape(x)[:-1] + (self.system.r,))
        return self.compute(t, x, zero).v_d


__all__ = ["KinematicStabilizer", "StabilizerOutput", "smooth_clip", "smoothstep"]
