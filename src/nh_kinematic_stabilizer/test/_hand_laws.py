"""Independent reference for test_generated_laws.py: the hand-derived laws
(w and Jacobians written out by hand) that laws.py used before the formulas were
generated from law_expressions.py.  Test-only; not imported by any package.
"""

from __future__ import annotations

import numpy as np
from nh_kinematic_stabilizer.laws import ChainedLaw, LawTerms
from nh_kinematics.base import mat, split_last, vec

from nh_kinematic_stabilizer import laws

# ruff: noqa: E501

Array = np.ndarray

# The interface and validation are the package's own (one place); only the formulas
# below are the old hand-derived ones.


def _shape(t: Array, z: Array) -> tuple[int, ...]:
    return np.broadcast_shapes(np.shape(t), z.shape[:-1])


def _safe(r: Array) -> Array:
    """``r`` with zeros replaced by 1 (so 0/0 terms vanish instead of NaN)."""
    return r + (r == 0.0)


def _rho3(z: Array) -> Array:
    z1, z2, z3 = split_last(z)
    return (z1**4 + z2**4 + z3 * z3) ** 0.25


def _rho3_full(z: Array) -> tuple[Array, Array, list[Array]]:
    """rho, a safe rho (1 where rho = 0) and ``drho/dz = (z1^3, z2^3, z3/2)/rho^3``."""
    z1, z2, z3 = split_last(z)
    rho = (z1**4 + z2**4 + z3 * z3) ** 0.25
    rs = _safe(rho)
    q = 1.0 / rs**3
    return rho, rs, [z1**3 * q, z2**3 * q, 0.5 * z3 * q]


class _ThreeStateLaw(ChainedLaw):
    """Laws (9) and (10): three chained states, dilation (1, 1, 2), the same rho."""

    chained_dim = 3
    dilation = (1, 1, 2)

    def _rho(self, z: Array) -> Array:
        return _rho3(z)


class SmoothTimeVarying(_ThreeStateLaw):
    """Law (9): smooth, asymptotically (not exponentially) stabilizing."""

    name = "smooth_time_varying"

    def _w(self, t: Array, z: Array) -> Array:
        z1, z2, z3 = split_last(z)
        t = t[()]
        return vec(_shape(t, z), [-z1 + z3 * np.cos(t), -z2 + z3 * z3 * np.sin(t)])

    def _full(self, t: Array, z: Array) -> LawTerms:
        z1, z2, z3 = split_last(z)
        t = t[()]
        c, s = np.cos(t), np.sin(t)
        shape = _shape(t, z)
        w = vec(shape, [-z1 + z3 * c, -z2 + z3 * z3 * s])
        J = mat(shape, [[-1.0, 0.0, c], [0.0, -1.0, 2.0 * z3 * s]])
        dt = vec(shape, [-z3 * s, z3 * z3 * c])
        rho, _, g = _rho3_full(z)
        return LawTerms(w, J, dt, rho, vec(z.shape[:-1], g))


class RhoExponential(_ThreeStateLaw):
    """Law (10): rho-exponentially stabilizing, smooth except at z = 0."""

    name = "rho_exponential"

    def _w(self, t: Array, z: Array) -> Array:
        z1, z2, z3 = split_last(z)
        rs = _safe(_rho3(z))
        t = t[()]
        a = z3 / rs
        return vec(_shape(t, z), [-z1 + a * np.cos(t), -z2 + a * a / rs * np.sin(t)])

    def _full(self, t: Array, z: Array) -> LawTerms:
        """``a = z3/rho, b = z3^2/rho^3``: ``da = e3/rho - a g/rho``,
        ``db = 2 z3 e3/rho^3 - 3 b g/rho`` with ``g = drho/dz``."""
        z1, z2, z3 = split_last(z)
        t = t[()]
        c, s = np.cos(t), np.sin(t)
        rho, rs, (g1, g2, g3) = _rho3_full(z)
        ir = 1.0 / rs
        a = z3 * ir
        b = a * a * ir
        ca, sb = c * a * ir, 3.0 * s * b * ir
        e3 = (rho > 0.0) * ir  # d(z3)/dz3 / rho, dropped at z = 0 (law not differentiable)
        shape = _shape(t, z)
        w = vec(shape, [-z1 + a * c, -z2 + b * s])
        J = mat(
            shape,
            [
                [-1.0 - ca * g1, -ca * g2, c * e3 - ca * g3],
                [-sb * g1, -1.0 - sb * g2, 2.0 * s * a * ir * ir - sb * g3],
            ],
        )
        dt = vec(shape, [-a * s, b * c])
        return LawTerms(w, J, dt, rho, vec(z.shape[:-1], [g1, g2, g3]))


class RhoExponential4(laws.RhoExponential4):
    """Four-state rho-exponential law (module docstring); smooth off z = 0 if delta > 0."""
    # Parameters, their checks and ``params`` are the package's; the formulas below
    # (rho, the law and its Jacobians by hand) replace the generated ones.

    def _rho(self, z: Array) -> Array:
        z1, z2, z3, z4 = split_last(z)
        return (z1**12 + z2**12 + z3**6 + z4**4) ** (1 / 12)

    def _core(self, t: Array, z: Array) -> tuple[Array, ...]:
        z1, z2, z3, z4 = split_last(z)
        E = z2**12 + z3**6 + z4**4
        S = z1**12 + E
        rho = S ** (1 / 12)
        rs = _safe(rho)
        rb = (E + self.delta**12 * S) ** (1 / 12)
        w1 = -self.k1 * z1 + self.alpha * rb * np.sin(self.omega * t)
        aw = np.sqrt(w1 * w1 + (self.delta * rho) ** 2)
        ir = 1.0 / rs
        A = self.k2 * z2 * ir  # coefficient of |w1|_d from the z2 term
        B = self.k3 * z3 * ir * ir  # coefficient of w1
        C = self.k4 * z4 * ir**3  # coefficient of |w1|_d from the z4 term
        w2 = -((A + C) * aw + B * w1)
        return w1, w2, aw, rho, rs, rb, A, B, C, ir

    def _w(self, t: Array, z: Array) -> Array:
        t = t[()]
        w1, w2, *_ = self._core(t, z)
        return vec(_shape(t, z), [w1, w2])

    def _full(self, t: Array, z: Array) -> LawTerms:
        """Product/quotient rule term by term (w2 = -((A + C)|w1|_d + B w1));
        ``d|w1|_d = (w1 dw1 + delta^2 rho drho)/|w1|_d``."""
        t = t[()]
        z1, z2, z3, z4 = split_last(z)
        w1, w2, aw, rho, rs, rb, A, B, C, ir = self._core(t, z)
        st, ct = np.sin(self.omega * t), np.cos(self.omega * t)
        d12 = self.delta**12
        g = [12.0 * z1**11, 12.0 * z2**11, 6.0 * z3**5, 4.0 * z4**3]  # dS/dz
        q = ir**11 / 12.0
        drho = [gi * q for gi in g]
        qb = 1.0 / (12.0 * _safe(rb) ** 11)
        ast = self.alpha * st
        dw1 = [ast * d12 * g[0] * qb - self.k1] + [ast * (1.0 + d12) * gi * qb for gi in g[1:]]
        dw1_t = self.alpha * self.omega * rb * ct
        iaw = 1.0 / _safe(aw)
        dr2 = self.delta**2 * rho
        daw = [(w1 * a + dr2 * b) * iaw for a, b in zip(dw1, drho, strict=True)]
        daw_t = w1 * dw1_t * iaw
        # d(A aw + B w1 + C aw) = (A + C) daw + B dw1 + aw dA + w1 dB + aw dC;
        # dA = k2 (e2 - z2 drho/rho)/rho etc.: the drho parts sum to -H drho.
        AC = A + C
        H = (aw * A + 2.0 * w1 * B + 3.0 * aw * C) * ir
        own = [0.0, self.k2 * aw * ir, self.k3 * w1 * ir * ir, self.k4 * aw * ir**3]
        dw2 = [
            -(AC * da + B * d1 - H * dr + o)
            for da, d1, dr, o in zip(daw, dw1, drho, own, strict=True)
        ]
        shape = _shape(t, z)
        w = vec(shape, [w1, w2])
        J = mat(shape, [dw1, dw2])
        dt = vec(shape, [dw1_t, -(AC * daw_t + B * dw1_t)])
        return LawTerms(w, J, dt, rho, vec(z.shape[:-1], drho))


HAND_LAWS = {"smooth_time_varying": SmoothTimeVarying, "rho_exponential": RhoExponential,
             "rho_exponential_4": RhoExponential4}
