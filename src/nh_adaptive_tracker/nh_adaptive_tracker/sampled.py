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

The same class runs one state (the node: ``x[n]``, ``v[r]``) and a batch of
starts (the in-process simulator: ``x[B, n]``, ``v[B, r]``; saturation,
freeze and the non-finite guard per start), so the node graph and the
simulator run the same per-sample code.

The kinematics (actuator map) is all it knows of the robot.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from nh_kinematics.base import KinematicSystem
from nh_kinematics.errors import sums_finite


class CommandSample(NamedTuple):
    """One effort command and its diagnostics (for a batch: one entry per start)."""

    stamp_ns: int
    effort: np.ndarray
    force: np.ndarray
    tracking_error: np.ndarray
    norms: tuple[float, float, float] | tuple[np.ndarray, np.ndarray, np.ndarray] | tuple[()]
    saturated: bool | np.ndarray
    reset: bool | np.ndarray = False  # the effort was not finite: zero commanded, core reset


class SampledTracker:
    """Efforts for each state / v_d pair, with the node's ordering, clip and guards.

    ``effort_limit`` None (or inf) never clips.  ``tracker`` is a tracker core
    (``nh_adaptive_tracker.tracker``) with the batch shape of the states it gets.
    ``with_norms=False`` leaves ``CommandSample.norms`` empty (a batch's
    simulator asks the core for them only at the samples it records).
    """

    def __init__(self, system: KinematicSystem, tracker: Any, effort_limit: float | None,
                 anti_windup: bool = True, with_norms: bool = True) -> None:
        self.system = system
        self.core = tracker
        self.with_norms = bool(with_norms)
        self.effort_limit = math.inf if effort_limit is None else float(effort_limit)
        self.anti_windup = bool(anti_windup)
        #: the last command was clipped (per start for a batch)
        self.saturated: bool | np.ndarray = np.zeros(getattr(tracker, "batch_shape", ()), bool)
        if not np.ndim(self.saturated):
            self.saturated = False
        self.last_stamp: int | None = None

    def reset(self) -> None:
        """A stamp jump: adaptive elements, saturation flag and stamp order start over."""
        self.core.reset()
        self.saturated = self.saturated & False
        self.last_stamp = None

    def accept(self, stamp_ns: int) -> bool:
        """True (and remembered) if a pair at ``stamp_ns`` is after the last accepted one."""
        if self.last_stamp is not None and stamp_ns <= self.last_stamp:
            return False
        self.last_stamp = stamp_ns
        return True

    def step(self, stamp_ns: int, x: np.ndarray, v: np.ndarray, v_d: np.ndarray,
             vdot_d: np.ndarray) -> CommandSample:
        """The command for one accepted pair (or one sample of every start of a batch)."""
        F = self.core.update(v, v_d, vdot_d, freeze=self.saturated & self.anti_windup, x=x)
        bad = None  # starts of a batch whose force or effort was not finite
        if not sums_finite(F):
            bad = ~np.all(np.isfinite(F), axis=-1)
            if not bad.ndim:
                return self._reset_to_zero(stamp_ns, v, v_d)
            F = np.where(bad[:, None], 0.0, F)
        T = self.system.efforts_from_force(x, F)
        if not sums_finite(T):
            bad_T = ~np.all(np.isfinite(T), axis=-1)
            if not bad_T.ndim:
                return self._reset_to_zero(stamp_ns, v, v_d)
            F = np.where(bad_T[:, None], 0.0, F)
            T = np.where(bad_T[:, None], 0.0, T)
            bad = bad_T if bad is None else bad | bad_T
        if bad is not None:
            self.core.reset(bad)
        limit = self.effort_limit
        peak = max(map(abs, T.tolist())) if T.ndim == 1 else np.abs(T).max()
        if peak > limit:  # one reduction decides; per start only then
            saturated = np.any(np.abs(T) > limit, axis=-1)
            T = np.clip(T, -limit, limit)
            self.saturated = saturated if saturated.ndim else bool(saturated)
        else:  # (one state: a plain False, no array)
            self.saturated = False if T.ndim == 1 else np.zeros(T.shape[:-1], dtype=bool)
        norms = self.core.norms() if self.with_norms else ()
        return CommandSample(stamp_ns, T, F, v_d - v, norms, self.saturated,
                             reset=False if bad is None else bad)

    def _reset_to_zero(self, stamp_ns: int, v: np.ndarray, v_d: np.ndarray) -> CommandSample:
        """One state's force or effort was not finite: never command it; start the
        adaptation over."""
        self.core.reset()
        self.saturated = False
        return CommandSample(stamp_ns, np.zeros(self.system.p), np.zeros(self.system.r),
                             v_d - v, self.core.norms(), False, reset=True)


__all__ = ["CommandSample", "SampledTracker"]
