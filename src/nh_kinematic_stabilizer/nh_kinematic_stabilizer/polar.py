"""Polar-coordinate move-to-pose law for the two-wheel robot (a baseline stabilizer).

Aicardi et al. / Astolfi's law in the form of PythonRobotics' ``move_to_pose``
(P. Corke, *Robotics, Vision and Control*): with the robot's direction of
travel ``psi`` and the goal ``(xg, yg, psig)``,

    rho   = |(xg - x, yg - y)|,            phi = atan2(yg - y, xg - x),
    alpha = wrap(phi - psi),               beta = wrap(psig - psi - alpha),
    u     = k_rho rho,                     omega = k_alpha alpha + k_beta beta,

and, when the goal is behind (``|alpha| > pi/2``, the usual sign handling),
the robot reverses: ``alpha = wrap(phi + pi - psi)`` (the angle from the
rear), ``beta = wrap(psig - psi - alpha)``, ``u = -k_rho rho``.  The choice is
made at every call, as in PythonRobotics.  PythonRobotics writes
``omega = Kp_alpha alpha - Kp_beta beta`` with ``Kp_beta > 0``; here
``k_beta = -Kp_beta < 0``.  Stability of the kinematic loop needs
``k_rho > 0, k_beta < 0, k_alpha > k_rho``; the defaults
``(k_rho, k_alpha, k_beta) = (1, 5/3, -1/3)`` are PythonRobotics' (9, 15, -3)
divided by 9 -- the same paths traversed 9 times slower, so that the
distance decays at 1/s (the chained laws' unit rate) and a velocity loop
with the paper's bandwidth can follow.

The two-wheel robot (20) moves along ``(-sin th, cos th)``, so ``psi =
theta + pi/2`` (and ``psig = theta_goal + pi/2``); ``v = (u, omega)``.

This is kinematic knowledge only (positions, headings, the constraint).  It
is not a chained-form law: it is discontinuous at the goal (alpha is
undefined at rho = 0) and at the reversal boundary ``|alpha| = pi/2``.  As in
Theorem 1, ``v_d = s(rho) v**`` with the quintic blend ``s`` of the
stabilizer (1 for rho >= eps, 0 for rho <= eps/2; rho in metres here), so
v_d is zero near the goal whatever the heading; the heading error left there
is what the law had achieved when the position entered the ball.

``vdot_d`` is the analytic total derivative along the measured motion
``xdot = R(x) v`` (it is time-invariant): with ``d = (xg - x, yg - y)`` and
``pdot = u_m (cos psi, sin psi)``,
``rhodot = -(d . pdot)/rho``, ``phidot = (dy xdot - dx ydot)/rho^2``,
``alphadot = phidot - omega_m``, ``betadot = -phidot``; then
``vdot** = (+-k_rho rhodot, k_alpha alphadot + k_beta betadot)`` and
``vdot_d = s vdot** + s'(rho) rhodot v**`` (away from the switching set).
"""

from __future__ import annotations

import math

import numpy as np

from nh_kinematics import KinematicSystem, NhInputError, wrap_angle

from .stabilizer import StabilizerOutput, smoothstep

Array = np.ndarray


class PolarMoveToPose:
    """Move-to-pose stabilizer (module docstring) for the ``two_wheel`` system.

    Same call as :class:`~nh_kinematic_stabilizer.stabilizer.KinematicStabilizer`:
    ``compute(t, x, v) -> StabilizerOutput`` with ``rho`` the distance to the goal
    position (m), ``z = (rho, alpha, beta)`` and ``w = v_d``.
    """

    name = "polar_move_to_pose"

    def __init__(
        self,
        system: KinematicSystem,
        k_rho: float = 1.0,
        k_alpha: float = 5.0 / 3.0,
        k_beta: float = -1.0 / 3.0,
        eps: float = 1e-3,
        bidirectional: bool = True,
    ) -> None:
        if not isinstance(system, KinematicSystem) or system.name != "two_wheel":
            raise NhInputError(
                f"polar move-to-pose law is defined for the two_wheel system, got {system!r}"
            )
        self.system = system
        self.k_rho = self._number("k_rho", k_rho)
        self.k_alpha = self._number("k_alpha", k_alpha)
        self.k_beta = self._number("k_beta", k_beta, sign=-1.0)
        if not self.k_alpha > self.k_rho:
            raise NhInputError(
                f"polar: k_alpha={self.k_alpha} must exceed k_rho={self.k_rho} (stability)"
            )
        self.eps = self._number("eps", eps)
        self.bidirectional = bool(bidirectional)
        g = system.goal
        self._goal = (float(g[0]), float(g[1]), float(g[2]) + 0.5 * math.pi)

    @staticmethod
    def _number(name: str, value: float, sign: float = 1.0) -> float:
        try:
            val = float(value)
        except (TypeError, ValueError):
            raise NhInputError(f"polar: {name}={value!r} is not a number") from None
        if not math.isfinite(val) or not sign * val > 0.0:
            bound = ">" if sign > 0 else "<"
            raise NhInputError(f"polar: {name}={value!r} must be finite and {bound} 0")
        return val

    def __repr__(self) -> str:
        return (
            f"PolarMoveToPose(k_rho={self.k_rho}, k_alpha={self.k_alpha}, "
            f"k_beta={self.k_beta}, eps={self.eps}, bidirectional={self.bidirectional})"
        )

    def polar_errors(self, x: object) -> tuple[Array, Array, Array, Array]:
        """``(rho, alpha, beta, direction)`` at x; direction is +1 forward, -1 reverse."""
        xa = self.system._state(x)
        gx, gy, psig = self._goal
        dx, dy = gx - xa[..., 0], gy - xa[..., 1]
        psi = xa[..., 2] + 0.5 * math.pi
        rho = np.hypot(dx, dy)
        phi = np.arctan2(dy, dx)
        alpha = wrap_angle(phi - psi)
        direction = np.ones_like(rho)
        if self.bidirectional:
            back = np.abs(alpha) > 0.5 * math.pi
            alpha = np.where(back, wrap_angle(phi + math.pi - psi), alpha)
            direction = np.where(back, -1.0, 1.0)
        beta = wrap_angle(psig - psi - alpha)
        return rho, alpha, beta, direction

    def compute(self, t: float | Array, x: object, v: object) -> StabilizerOutput:
        """v_d, vdot_d at state x with measured velocity v (t is not used)."""
        xa = self.system._state(x)
        va = self.system._velocity(v)
        rho, alpha, beta, direction = self.polar_errors(xa)
        gx, gy, _ = self._goal
        dx, dy = gx - xa[..., 0], gy - xa[..., 1]
        psi = xa[..., 2] + 0.5 * math.pi
        u_m, om_m = va[..., 0], va[..., 1]
        xdot, ydot = u_m * np.cos(psi), u_m * np.sin(psi)
        inner = rho <= 0.5 * self.eps
        rs = np.where(inner, 1.0, rho)  # no 1/rho where v_d = 0 anyway
        rhodot = -(dx * xdot + dy * ydot) / rs
        phidot = (dy * xdot - dx * ydot) / (rs * rs)
        alphadot = phidot - om_m
        betadot = -phidot
        kr = self.k_rho * direction
        v_ss = np.stack([kr * rho, self.k_alpha * alpha + self.k_beta * beta], axis=-1)
        vdot_ss = np.stack(
            [kr * rhodot, self.k_alpha * alphadot + self.k_beta * betadot], axis=-1
        )
        s, ds = smoothstep(rho, self.eps)
        sv = np.asarray(s)[..., None]
        v_d = sv * v_ss
        vdot_d = sv * vdot_ss + np.asarray(ds * rhodot)[..., None] * v_ss
        z = np.stack([rho, alpha, beta], axis=-1)
        return StabilizerOutput(v_d, vdot_d, np.asarray(rho), np.asarray(rho <= self.eps), z, v_d)

    def desired_velocity(self, t: float | Array, x: object) -> Array:
        """v_d only."""
        zero = np.zeros(np.shape(x)[:-1] + (self.system.r,))
        return self.compute(t, x, zero).v_d


__all__ = ["PolarMoveToPose"]
