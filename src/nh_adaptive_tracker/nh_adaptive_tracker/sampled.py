"""The tracker node's per-sample logic without middleware.

What the node does with each matched state / desired-velocity pair, as a
plain class (the node is a thin ROS shell around it, as a ros2_control
controller around its update; the offline re-run of a recorded run uses the
same class):

- pairs must come in increasing stamp order (:meth:`SampledTracker.accept`);
- F from the tracker core, frozen (f, A, B held) while the previous command
  saturated and ``anti_windup`` is on; efforts T = B(x)^-1 F;
- efforts beyond ``effort_limit`` are clipped (and flagged ``saturated``);
- a non-finite force or effort (the adaptive elements overflowed: the core
  keeps them finite for sane gains; this is the last guard before a message)
  resets the core and commands zero.

The kinematics (actuator map) is all it knows of the robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from nh_kinematics.base import KinematicSystem


@dataclass(frozen=True)
class CommandSample:
    """One effort command and its diagnostics."""

    stamp_ns: int
    effort: np.ndarray
    force: np.ndarray
    tracking_error: np.ndarray
    norms: tuple[float, float, float]
    saturated: bool
    reset: bool = False  # the effort was not finite: zero commanded, core reset


class SampledTracker:
    """Efforts for each state / v_d pair, with the node's ordering, clip and guards."""

    def __init__(self, system: KinematicSystem, tracker: Any, effort_limit: float,
                 anti_windup: bool = True) -> None:
        self.system = system
        self.core = tracker
        self.effort_limit = float(effort_limit)
        self.anti_windup = bool(anti_windup)
        self.saturated = False  # the last command was clipped
        self.last_stamp: int | None = None

    def reset(self) -> None:
        """A stamp jump: adaptive elements, saturation flag and stamp order start over."""
        self.core.reset()
        self.saturated = False
        self.last_stamp = None

    def accept(self, stamp_ns: int) -> bool:
        """True (and remembered) if a pair at ``stamp_ns`` is after the last accepted one."""
        if self.last_stamp is not None and stamp_ns <= self.last_stamp:
            return False
        self.last_stamp = stamp_ns
        return True

    def step(self, stamp_ns: int, x: np.ndarray, v: np.ndarray, v_d: np.ndarray,
             vdot_d: np.ndarray) -> CommandSample:
        """The command for one accepted pair."""
        F = self.core.update(v, v_d, vdot_d, freeze=self.saturated and self.anti_windup)
        if not all(map(math.isfinite, F.tolist())):
            return self._reset_to_zero(stamp_ns, v, v_d)
        T = self.system.efforts_from_force(x, F)
        if not all(map(math.isfinite, T.tolist())):
            return self._reset_to_zero(stamp_ns, v, v_d)
        limit = self.effort_limit
        saturated = any(abs(a) > limit for a in T.tolist())
        if saturated:
            T = np.clip(T, -limit, limit)
        self.saturated = saturated
        return CommandSample(stamp_ns, np.asarray(T, dtype=float), np.asarray(F, dtype=float),
                             v_d - v, self.core.norms(), saturated)

    def _reset_to_zero(self, stamp_ns: int, v: np.ndarray, v_d: np.ndarray) -> CommandSample:
        """A non-finite force or effort: never command it; start the adaptation over."""
        self.core.reset()
        self.saturated = False
        return CommandSample(stamp_ns, np.zeros(self.system.p), np.zeros(self.system.r),
                             v_d - v, self.core.norms(), False, reset=True)


__all__ = ["CommandSample", "SampledTracker"]
