"""The stabilizer node's per-sample logic without middleware.

What the node does with each decoded state, as a plain class (the node is a
thin ROS shell around it, as a ros2_control controller around its update;
the offline re-run of a recorded run uses the same class):

- the law's time t is measured from the first state's stamp, and restarts
  at the next state after a stamp jump (:meth:`SampledStabilizer.restart`);
- a state within ``singular_margin`` of the chart's singular set gives
  ``STATUS_SINGULAR`` with v_d = vdot_d = 0 and rho = -1 (brake to rest);
- a non-finite v_d or vdot_d (the core guarantees finiteness; this is the
  last guard before a message) gives ``STATUS_INVALID_STATE``, also zero.

The same class runs one state (the node) and a batch of starts (the
in-process simulator: ``x[B, n]``; status, rho, inside per start).  A batch
must stay in the chart (the simulator stops starts near its singular set
before they get here): a singular start of a batch raises.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from nh_kinematics.errors import SingularStateError, sums_finite
from nh_kinematics.ros_messages import NS_PER_S

from nh_kinematic_stabilizer.stabilizer import KinematicStabilizer

# The status constants of nh_msgs/ReducedVelocityStamped (a test checks they agree).
STATUS_OK, STATUS_SINGULAR, STATUS_INVALID_STATE = 0, 1, 2


class DesiredSample(NamedTuple):
    """One ``/desired_velocity`` message's content; ``reason`` says why it is not OK.

    For a batch, ``status``, ``rho`` and ``inside`` are arrays ``[B]``.  (A named
    tuple: immutable like a frozen dataclass, and a quarter of its cost per message.)
    """

    stamp_ns: int
    status: int | np.ndarray
    v_d: np.ndarray
    vdot_d: np.ndarray
    rho: float | np.ndarray
    inside: bool | np.ndarray
    z: np.ndarray
    reason: str = ""


class SampledStabilizer:
    """v_d and vdot_d for each measured state, with the node's time origin and guards."""

    def __init__(self, stabilizer: KinematicStabilizer) -> None:
        self.core = stabilizer
        self.system = stabilizer.system
        self.t0_ns: int | None = None

    def restart(self) -> None:
        """A stamp jump: the law's time origin restarts at the next state."""
        self.t0_ns = None

    def step(self, stamp_ns: int, x: np.ndarray, v: np.ndarray) -> DesiredSample:
        if self.t0_ns is None:
            self.t0_ns = stamp_ns
        t = (stamp_ns - self.t0_ns) / NS_PER_S
        batch = np.ndim(x) > 1
        try:
            res = self.core.compute(t, x, v)
        except SingularStateError as exc:
            if batch:
                raise
            return self._zero(stamp_ns, STATUS_SINGULAR, str(exc))
        v_d = np.asarray(res.v_d, dtype=float)
        vdot_d = np.asarray(res.vdot_d, dtype=float)
        if batch:
            return self._batch_sample(stamp_ns, v_d, vdot_d, res)
        if not sums_finite(v_d, vdot_d):
            return self._zero(stamp_ns, STATUS_INVALID_STATE, "non-finite v_d computed")
        return DesiredSample(stamp_ns, STATUS_OK, v_d, vdot_d, float(res.rho),
                             bool(res.inside_ball), np.asarray(res.z, dtype=float))

    def _batch_sample(self, stamp_ns: int, v_d: np.ndarray, vdot_d: np.ndarray,
                      res: object) -> DesiredSample:
        """The guards per start: a start with a non-finite output gets zero and
        ``STATUS_INVALID_STATE``."""
        status = np.full(v_d.shape[:-1], STATUS_OK)
        reason = ""
        if not sums_finite(v_d, vdot_d):  # rare: then look per start
            ok = np.all(np.isfinite(v_d), axis=-1) & np.all(np.isfinite(vdot_d), axis=-1)
            status[~ok] = STATUS_INVALID_STATE
            v_d = np.where(ok[:, None], v_d, 0.0)
            vdot_d = np.where(ok[:, None], vdot_d, 0.0)
            reason = f"non-finite v_d computed for starts {np.flatnonzero(~ok).tolist()}"
        return DesiredSample(stamp_ns, status, v_d, vdot_d, np.asarray(res.rho),
                             np.asarray(res.inside_ball), np.asarray(res.z), reason)

    def _zero(self, stamp_ns: int, status: int, reason: str) -> DesiredSample:
        zero = np.zeros(self.system.r)
        return DesiredSample(stamp_ns, status, zero, zero, -1.0, False, np.zeros(0), reason)


__all__ = ["STATUS_INVALID_STATE", "STATUS_OK", "STATUS_SINGULAR", "DesiredSample",
           "SampledStabilizer"]
