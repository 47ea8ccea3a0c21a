"""Free-flying space robot (paper Section 4, Fig. 7).

Vehicle: inertia J, pinned at its centre of mass, absolute angle phi.  Arm:
two links of length l, shoulder at the vehicle centre, relative joint angles
th1, th2, point masses m at the distal ends.  No gravity.  With absolute link
angles a1 = phi + th1, a2 = phi + th1 + th2 the masses sit at
p1 = l (cos a1, sin a1) and p2 = p1 + l (cos a2, sin a2), so

    KE = 1/2 J phidot^2 + 1/2 m l^2 (2 a1dot^2 + a2dot^2 + 2 cos th2 a1dot a2dot).

With M = m l^2, c = cos th2, s = sin th2, a = M (3 + 2c), b = M (1 + c),
K = J + a, in x = (phi, th1, th2):

    H* = [[K, a, b], [a, a, b], [b, b, M]]     (depends on th2 only).

phi is cyclic and the joint torques act on the relative joints (generalized
forces (0, T1, T2)), so the momentum about the pin is conserved:

    dL/dphidot = K phidot + a th1dot + b th2dot
               = p1 phidot + p2 th1dot + p3 th2dot + p4 c (2 phidot + 2 th1dot + th2dot)

with p1 = J + 3 m l^2, p2 = 3 m l^2, p3 = p4 = m l^2 (the paper's form; checked
symbolically).  From rest, phidot = A1 th1dot + A2 th2dot with A1 = -a/K,
A2 = -b/K:   R = [[-a/K, -b/K], [1, 0], [0, 1]],  v = (th1dot, th2dot).

Reduction (6) (Routhian reduction at zero momentum; R^T projection of the exact
full equations):

    H   = R^T H* R = J2 - Q^T Q / K = (1/K) [[a J, b J], [b J, M (J + M (1 + s^2))]],
          det H = J M^2 (1 + s^2) / K > 0
    Vcc = R^T (H* Rdot + V*cc R)
        = (M s / K^2) [[-J^2 th2dot, -J (J th1dot + (J + M) th2dot)],
                       [ J^2 th1dot,  M (1 + c)(J + M (2 + c)) th2dot]]
    c   = Vcc v = (M s / K^2) (-J th2dot (2 J th1dot + (J + M) th2dot),
                               J^2 th1dot^2 + M (1 + c)(J + M (2 + c)) th2dot^2)
    B   = R^T [[0, 0], [1, 0], [0, 1]] = I     (F = T)

and, with g = F - c, the closed-form 2x2 solve

    th1ddot = ((J + M (1 + s^2)) g1 - J (1 + c) g2) / (J M (1 + s^2))
    th2ddot = ((3 + 2c) g2 - (1 + c) g1) / (M (1 + s^2)).

Disturbance: joint-torque space (T1_d, T2_d) added to T (internal; keeps the
momentum constraint).  The model is regular for every th2 (K >= J + M > 0);
th2 = 0, pi are singular only for the chained-form coordinates, not here.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any, ClassVar

import numpy as np

from .model_base import Array, ReducedModel, kernel_constants, stack_matrix
from .params import SpaceParams


class SpaceRobotModel(ReducedModel):
    """True dynamics of the free-flying space robot (see module docstring)."""

    name: ClassVar[str] = "space"
    config_names: ClassVar[tuple[str, ...]] = ("phi", "th1", "th2")
    velocity_names: ClassVar[tuple[str, ...]] = ("th1dot", "th2dot")
    actuator_names: ClassVar[tuple[str, ...]] = ("T1", "T2")
    disturbance_names: ClassVar[tuple[str, ...]] = ("T1_d", "T2_d")
    active: ClassVar[tuple[int, ...]] = (2,)
    cyclic: ClassVar[tuple[int, ...]] = (0, 1)
    symmetric: ClassVar[bool] = True

    def __init__(self, params: SpaceParams | None = None) -> None:
        p = params if params is not None else SpaceParams()
        super().__init__(p)
        self.J, self.m, self.l = p.J, p.m, p.l
        self.M = M = p.m * p.l**2
        J = p.J
        self._k = kernel_constants(
            0.5, 1.0, 2.0, J + M, 2.0 * M, M / J, 1.0 / M, -M,
            2.0 * M * J * J, M * J * (J + M), M * J * J, M * M * (J + M), M**3,
        )

    def momentum_coefficients(self) -> tuple[float, float, float, float]:
        """The paper's (p1, p2, p3, p4) = (J + 3 m l^2, 3 m l^2, m l^2, m l^2)."""
        M = self.M
        return (self.J + 3.0 * M, 3.0 * M, M, M)

    def _abK(self, th2: Array) -> tuple[Array, Array, Array]:
        c = np.cos(th2)
        a = self.M * (3.0 + 2.0 * c)
        b = self.M * (1.0 + c)
        return a, b, self.J + a

    def _cos_q(self, th2: Array) -> tuple[Array, Array]:
        """cos th2 and q = M sin th2 / K^2, the factors of C(x, v) and c(x, v)."""
        c = np.cos(th2)
        K = self.J + self.M * (3.0 + 2.0 * c)
        return c, self.M * np.sin(th2) / (K * K)

    # ------------------------------------------------------------------ matrices
    def full_inertia(self, x: Array) -> Array:
        a, b, K = self._abK(x[..., 2])
        return stack_matrix([[K, a, b], [a, a, b], [b, b, self.M]], a.shape)

    def constraint_map(self, x: Array) -> Array:
        a, b, K = self._abK(x[..., 2])
        return stack_matrix([[-a / K, -b / K], [1.0, 0.0], [0.0, 1.0]], a.shape)

    def reduced_inertia(self, x: Array) -> Array:
        th2 = x[..., 2]
        a, b, K = self._abK(th2)
        J, M = self.J, self.M
        s = np.sin(th2)
        h12 = b * J / K
        return stack_matrix([[a * J / K, h12], [h12, M * (J + M * (1.0 + s * s)) / K]], a.shape)

    def coriolis_matrix(self, x: Array, v: Array) -> Array:
        th2 = x[..., 2]
        v1, v2 = v[..., 0], v[..., 1]
        J, M = self.J, self.M
        c, q = self._cos_q(th2)
        rows = [
            [-q * J * J * v2, -q * J * (J * v1 + (J + M) * v2)],
            [q * J * J * v1, q * M * (1.0 + c) * (J + M * (2.0 + c)) * v2],
        ]
        return stack_matrix(rows, np.broadcast_shapes(th2.shape, v1.shape))

    def coriolis(self, x: Array, v: Array) -> Array:
        th2 = x[..., 2]
        v1, v2 = v[..., 0], v[..., 1]
        J, M = self.J, self.M
        c, q = self._cos_q(th2)
        c1 = -q * J * v2 * (2.0 * J * v1 + (J + M) * v2)
        c2 = q * (J * J * v1 * v1 + M * (1.0 + c) * (J + M * (2.0 + c)) * v2 * v2)
        return np.stack(np.broadcast_arrays(c1, c2), axis=-1)

    def actuator_map(self, x: Array) -> Array:
        return stack_matrix([[1.0, 0.0], [0.0, 1.0]], np.shape(x)[:-1])

    def disturbance_map(self, x: Array) -> Array:
        return self.actuator_map(x)

    def momentum(self, x: Array, v: Array) -> Array:
        """Angular momentum about the pin, (H* xdot)_phi with xdot = R v."""
        a, b, K = self._abK(x[..., 2])
        xdot = np.einsum("...ij,...j->...i", self.constraint_map(x), v)
        return K * xdot[..., 0] + a * xdot[..., 1] + b * xdot[..., 2]

    # ------------------------------------------------------------------ kernel
    def prepare(self, T: list[Any], d: list[Any] | None) -> tuple[Any, ...]:
        """Held joint torques (disturbance torques added)."""
        T1, T2 = T
        if d is not None:
            return (T1 + d[0], T2 + d[1])
        return (T1, T2)

    def rates(self, ys: list[Any], args: tuple[Any, ...], xp: ModuleType) -> list[Any]:
        """[th2dot, th1ddot, th2ddot, phidot, th1dot] for ys = [th2, th1dot, th2dot].

        Same formulas as the class docstring, rewritten with q = 1 + cos th2
        = 2 / (1 + tan^2(th2/2)) (so b = M q, 3 + 2c = 1 + 2q, 2 + c = 1 + q,
        K = (J + M) + 2 M q), u = sin th2 / K^2 and the constants folded:
        g1 = T1 + u th2dot (2 M J^2 th1dot + M J (J+M) th2dot),
        g2 = T2 - u (M J^2 th1dot^2 + q (M^2 (J+M) + M^3 q) th2dot^2).
        """
        th2, v1, v2 = ys
        T1, T2 = args
        half, one, two, JM, twoM, MJ, iM, negM, A1, B1, C, D0, D1 = self._k[xp]
        t = xp.tan(th2 * half)
        q = t * t
        q += one
        q = two / q  # 1 + cos th2
        s = t * q  # sin th2
        a3 = q + q
        a3 += one  # 3 + 2 cos th2
        iK = twoM * q
        iK += JM
        iK = one / iK  # 1 / K
        u = s * iK
        u *= iK
        g1 = A1 * v1
        g1 += B1 * v2
        g1 *= v2
        g1 *= u
        g1 += T1  # T1 - c1
        g2 = D1 * q
        g2 += D0
        g2 *= q
        g2 *= v2
        g2 *= v2
        w1 = C * v1
        w1 *= v1
        g2 += w1
        g2 *= u
        g2 = T2 - g2  # T2 - c2
        S = s * s
        S += one  # 1 + sin^2 th2
        iMS = iM / S
        v1d = MJ * S
        v1d += one
        v1d *= g1
        v1d -= q * g2
        v1d *= iMS
        v2d = a3 * g2
        v2d -= q * g1
        v2d *= iMS
        dphi = a3 * v1
        dphi += q * v2
        dphi *= iK
        dphi *= negM  # phidot = A1 th1dot + A2 th2dot
        return [v2, v1d, v2d, dphi, v1]
