"""The stabilizer and tracker nodes' per-sample logic, without middleware.

Given the states a node received (decoded by ``StateInput``, in order, with
the time-jump restarts), :class:`StabilizerReplica` produces what
``stabilizer_node.publish_for`` publishes and :class:`TrackerReplica` what
``tracker_node.compute`` publishes: same time origin (the first state's
stamp, restarted after a stamp jump), same singular / invalid-state outputs,
same saturation clip with frozen adaptation (``anti_windup``), same reset on
a jump.  Realtime-only input-age handling (``max_state_age``,
``max_input_age``: drops and zero-effort commands driven by the node's
clock) is not replicated; it is off in lockstep runs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from nh_kinematics.errors import SingularStateError
from nh_kinematics.ros_messages import NS_PER_S

from .node_config import StabilizerConfig, TrackerConfig
from .run_data import STATUS_INVALID_STATE, STATUS_OK, STATUS_SINGULAR


@dataclass(frozen=True)
class DesiredSample:
    """One ``/desired_velocity`` message."""

    stamp_ns: int
    status: int
    v_d: np.ndarray
    vdot_d: np.ndarray
    rho: float
    inside: bool
    z: np.ndarray


@dataclass(frozen=True)
class CommandSample:
    """One effort command and its diagnostics."""

    stamp_ns: int
    effort: np.ndarray
    force: np.ndarray
    tracking_error: np.ndarray
    norms: tuple[float, float, float]
    saturated: bool


class StabilizerReplica:
    """``stabilizer_node`` minus ROS: v_d from a state."""

    def __init__(self, config: StabilizerConfig) -> None:
        self.config = config
        self.system = config.system
        self.core = config.build()
        self.t0_ns: int | None = None

    def restart(self) -> None:
        """A stamp jump: the law's time origin restarts at the next state."""
        self.t0_ns = None

    def step(self, stamp_ns: int, x: np.ndarray, v: np.ndarray) -> DesiredSample:
        if self.t0_ns is None:
            self.t0_ns = stamp_ns
        t = (stamp_ns - self.t0_ns) / NS_PER_S
        r = self.system.r
        zero = np.zeros(r)
        try:
            res = self.core.compute(t, x, v)
        except SingularStateError:
            return DesiredSample(stamp_ns, STATUS_SINGULAR, zero, zero, -1.0, False,
                                 np.zeros(0))
        v_d = np.asarray(res.v_d, dtype=float)
        vdot_d = np.asarray(res.vdot_d, dtype=float)
        if not (np.all(np.isfinite(v_d)) and np.all(np.isfinite(vdot_d))):
            return DesiredSample(stamp_ns, STATUS_INVALID_STATE, zero, zero, -1.0, False,
                                 np.zeros(0))
        return DesiredSample(stamp_ns, STATUS_OK, v_d, vdot_d, float(res.rho),
                             bool(res.inside_ball), np.asarray(res.z, dtype=float))


class TrackerReplica:
    """``tracker_node`` minus ROS: efforts from a state and its v_d."""

    def __init__(self, config: TrackerConfig) -> None:
        self.config = config
        self.system = config.system
        self.core = config.build()
        self.saturated = False
        self.last_stamp: int | None = None

    def reset(self) -> None:
        """A stamp jump: adaptive elements and the saturation flag start over."""
        self.core.reset()
        self.saturated = False
        self.last_stamp = None

    def step(self, stamp_ns: int, x: np.ndarray, v: np.ndarray,
             desired: DesiredSample) -> CommandSample | None:
        """The command for one state/v_d pair (None where the node would drop the pair)."""
        if self.last_stamp is not None and stamp_ns <= self.last_stamp:
            return None
        self.last_stamp = stamp_ns
        v_d, vdot_d = desired.v_d, desired.vdot_d
        F = self.core.update(v, v_d, vdot_d, freeze=self.saturated and self.config.anti_windup)
        T = self.system.efforts_from_force(x, F)
        limit = self.config.effort_limit
        saturated = bool(np.any(np.abs(T) > limit))
        if saturated:
            T = np.clip(T, -limit, limit)
        self.saturated = saturated
        if not np.all(np.isfinite(T)):
            self.core.reset()
            T = np.zeros(self.system.p)
        return CommandSample(stamp_ns, np.asarray(T, dtype=float), np.asarray(F, dtype=float),
                             v_d - v, self.core.norms(), saturated)
