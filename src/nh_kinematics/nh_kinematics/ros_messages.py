"""Validated state input for the controller nodes (duck-typed messages, no ROS import).

Both controllers need the configuration x and reduced velocity v of one
instant, which a robot publishes as a ``JointState`` and an ``Odometry`` with
the same stamp. :class:`StateInput` checks every message (finite values,
lengths, joint names, frames, stamps that move forward), pairs the two by
stamp and decodes them with :class:`~nh_kinematics.ros_interface.StateDecoder`.
A rejected message never reaches the math: it is counted per reason, and the
node logs the reason (rate-limited per reason, :class:`RejectLog`).

What is checked (reason keys of ``StateInput.rejected``):

- ``joint_state_length``: position/velocity (and effort, when not empty) not one
  entry per name;
- ``joint_state_names``: duplicate or missing joint names (a reordered list is
  accepted and mapped by name; joints the system does not use -- casters, an
  arm on the base -- are ignored, as a joint_state_broadcaster publishes every
  joint of the robot: they are listed in ``ignored_joints`` and reported once
  through ``notice``);
- ``non_finite``: NaN/inf in any value the controllers use;
- ``frame``: odometry frames other than the layout's ``odom`` -> ``base_link``;
- ``quaternion``: an orientation that is not a unit quaternion;
- ``stamp_not_increasing``: a stamp that repeats or goes backwards (by less
  than the time-jump threshold; a larger jump, confirmed by a complete pair,
  is a time jump: history is dropped, ``time_jumps`` counts it and
  ``jumped`` tells the node to reset its controllers);
- ``stamp_off_clock`` (realtime, ``max_clock_offset``): a stamp further from the
  local clock than the bound, either way (a far-future, an hour-old, a zero or a
  negative stamp), rejected before pairing, so it can never be taken for a time jump;
- ``time_jump_unconfirmed`` (``time_jump_confirm``): a stamp on another time base
  while the current one is still live. A jump is accepted only once nothing on the
  current time base has arrived for ``time_jump_confirm`` (wall) seconds -- a
  restarted plant or a replayed bag, not fake stamps interleaved with the real ones;
  so jumps are rate-limited to at most one per that time;
- ``outside_envelope`` (``state_envelope``): a decoded coordinate or velocity beyond
  the system's physical envelope (finite but absurd, e.g. 1e308), rejected before
  any math.

The fill helpers do the reverse for the plant (and for test publishers that
stand in for hardware).
"""

from __future__ import annotations

import math
import operator
from collections import Counter, OrderedDict
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .base import KinematicSystem
from .errors import NhInputError
from .ros_interface import (
    RosState,
    StateDecoder,
    layout,
    quaternion_to_yaw,
    yaw_to_quaternion,
)

NS_PER_S = 1_000_000_000


def stamp_ns(stamp: Any) -> int:
    """builtin_interfaces/Time -> integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def set_stamp(stamp: Any, ns: int) -> None:
    """Write integer nanoseconds into a builtin_interfaces/Time."""
    stamp.sec, stamp.nanosec = divmod(ns if type(ns) is int else int(ns), NS_PER_S)


@dataclass
class MeasuredState:
    """One decoded instant: stamp (ns), configuration x and reduced velocity v."""

    stamp_ns: int
    x: np.ndarray
    v: np.ndarray


class RejectLog:
    """Rate-limited rejection log: at most one line per reason per ``period`` seconds.

    ``log`` is the node logger's warn (or any callable taking a string); the
    suppressed count since the last line is appended, so nothing is hidden.
    """

    def __init__(self, log: Any, period: float = 1.0, clock: Any = None) -> None:
        import time

        self.log = log
        self.period = period
        self.clock = clock or time.monotonic
        self._last: dict[str, float] = {}
        self._suppressed: Counter[str] = Counter()

    def __call__(self, reason: str, detail: str) -> None:
        now = self.clock()
        last = self._last.get(reason)
        if last is not None and now - last < self.period:
            self._suppressed[reason] += 1
            return
        self._last[reason] = now
        more = self._suppressed.pop(reason, 0)
        tail = f" ({more} more since the last report)" if more else ""
        self.log(f"rejected message [{reason}]: {detail}{tail}")


class StampPairer:
    """Pairs messages of several streams that carry the same stamp.

    Keeps at most ``depth`` incomplete stamps; older ones are dropped (and
    counted) when the caller accepts a newer pair (:meth:`discard_older`), so a
    lost message costs one sample -- and a completed pair that is then rejected
    (a hostile publisher's) costs the live stream nothing.
    """

    def __init__(self, streams: tuple[str, ...], depth: int = 16) -> None:
        self.streams = streams
        self.depth = depth
        self._pending: OrderedDict[int, dict[str, Any]] = OrderedDict()
        self.dropped = 0

    def add(self, stream: str, stamp: int, msg: Any) -> dict[str, Any] | None:
        """Add a message; return the complete set for its stamp when it completes."""
        entry = self._pending.setdefault(stamp, {})
        entry[stream] = msg
        if len(entry) < len(self.streams):
            while len(self._pending) > self.depth:
                self._pending.popitem(last=False)
                self.dropped += 1
            return None
        del self._pending[stamp]
        return entry

    def discard_older(self, stamp: int) -> None:
        """Drop the incomplete stamps before an accepted one: they can no longer be used."""
        for old in [s for s in self._pending if s < stamp]:
            del self._pending[old]
            self.dropped += 1

    def clear(self) -> None:
        self._pending.clear()


class StateInput:
    """Validates JointState/Odometry messages and yields MeasuredState pairs."""

    def __init__(
        self, system: KinematicSystem, depth: int = 16, time_jump_s: float = 1.0,
        notice: Callable[[str], Any] | None = None,
        clock: Callable[[], int] | None = None, max_clock_offset_s: float = 0.0,
        time_jump_confirm_s: float = 0.0, wall: Callable[[], float] | None = None,
        envelope: tuple[Any, Any] | None = None,
    ) -> None:
        """``clock`` (ROS time in ns, realtime only) with ``max_clock_offset_s`` > 0
        rejects stamps that far from it; ``time_jump_confirm_s`` is the (``wall``,
        monotonic seconds) quiet time of the current time base before a jump is
        accepted (0: the first complete pair confirms it, as offline analysis wants);
        ``envelope`` = (max abs of each x coordinate, of each v coordinate)."""
        import time

        self.system = system
        self.notice = notice  # told once about each new set of ignored joints
        self.ignored_joints: set[str] = set()
        self._checked_names: set[tuple[str, ...]] = set()  # name lists already accepted
        # A stamp this far from the last one (either way) is a time jump (plant
        # restarted, bag replayed): history is dropped and the node is told to
        # reset its controllers, instead of rejecting every message forever.
        self.time_jump_ns = int(time_jump_s * NS_PER_S)
        self.time_jumps = 0
        self.jumped = False
        self.layout = layout(system)
        self._expected_names = tuple(self.layout.joint_names)
        self.decoder = StateDecoder(system)
        self.pairer = StampPairer(("joint_states", "odom"), depth)
        self.rejected: Counter[str] = Counter()
        self.last_stamp_ns: int | None = None
        self.clock = clock if max_clock_offset_s > 0 else None
        self.max_clock_offset_ns = int(max_clock_offset_s * NS_PER_S)
        self.time_jump_confirm_s = float(time_jump_confirm_s)
        self.wall = wall or time.monotonic
        self._base_seen = -math.inf  # wall time of the last message on the current time base
        self.envelope = None if envelope is None else (
            tuple(float(a) for a in envelope[0]), tuple(float(a) for a in envelope[1]))
        if self.envelope is not None and (len(self.envelope[0]) != system.n
                                          or len(self.envelope[1]) != system.r):
            raise NhInputError(f"{system.name}: state envelope needs {system.n} position and "
                               f"{system.r} velocity limits")

    @classmethod
    def from_parameters(cls, system: KinematicSystem, values: Mapping[str, Any],
                        clock: Callable[[], int], notice: Callable[[str], Any]
                        ) -> StateInput:
        """The controllers' input stage from their shared parameters (``time_jump``,
        ``time_jump_confirm``, ``state_envelope.*``; ``max_clock_offset`` in realtime
        mode only: a lockstep or replayed run's stamps are not on the local clock)."""
        realtime = values["mode"] == "realtime"
        return cls(system, time_jump_s=values["time_jump"], notice=notice, clock=clock,
                   max_clock_offset_s=values["max_clock_offset"] if realtime else 0.0,
                   time_jump_confirm_s=values["time_jump_confirm"],
                   envelope=(values["state_envelope.position"],
                             values["state_envelope.velocity"]))

    def reset(self) -> None:
        """Forget history (after a time jump)."""
        self.pairer.clear()
        self.decoder.reset()
        self.last_stamp_ns = None

    def _reject(self, reason: str, detail: str) -> NhInputError:
        """Count a rejection; the returned error carries ``reason`` for the node's log."""
        self.rejected[reason] += 1
        err = NhInputError(detail)
        err.reason = reason  # type: ignore[attr-defined]
        return err

    def feed(self, add: Callable[[Any], MeasuredState | None], msg: Any,
             log: Callable[[str, str], Any]) -> tuple[MeasuredState | None, bool]:
        """``add`` (:meth:`add_joint_state` or :meth:`add_odometry`) for a node callback.

        A rejection goes to ``log(reason, detail)`` (a :class:`RejectLog`) instead of
        being raised. Returns the completed state (or None) and whether a time jump
        was confirmed with it (the node then restarts its controllers).
        """
        try:
            state = add(msg)
        except NhInputError as exc:
            log(getattr(exc, "reason", "invalid"), str(exc))
            return None, False
        jumped, self.jumped = self.jumped, False
        return state, jumped

    def add_joint_state(self, msg: Any) -> MeasuredState | None:
        """Validate a JointState; return the decoded state if its odometry is there."""
        names = msg.name
        n = len(names)
        position, velocity = msg.position, msg.velocity
        if len(position) != n or len(velocity) != n:
            field, count = ("position", len(position)) if len(position) != n else (
                "velocity", len(velocity))
            raise self._reject(
                "joint_state_length", f"joint_states: {n} names but {count} {field} entries")
        if len(msg.effort) not in (0, n):
            raise self._reject(
                "joint_state_length",
                f"joint_states: {n} names but {len(msg.effort)} effort entries (expected 0 or {n})",
            )
        key = tuple(names)
        if key != self._expected_names and key not in self._checked_names:
            self._check_names(list(names))  # the usual case skips this analysis
            if len(self._checked_names) < 64:
                self._checked_names.add(key)
        if not (all(map(math.isfinite, position)) and all(map(math.isfinite, velocity))):
            raise self._reject("non_finite", "joint_states: non-finite position or velocity")
        return self._add("joint_states", msg)

    def _check_names(self, names: list[str]) -> None:
        """Names in another order and extra joints are fine; duplicates or missing ones
        are not."""
        n = len(names)
        if len(set(names)) != n:
            raise self._reject("joint_state_names", f"joint_states: duplicate names {names}")
        missing = [j for j in self.layout.joint_names if j not in names]
        if missing:
            raise self._reject(
                "joint_state_names",
                f"joint_states: missing joints {missing} for {self.system.name} (got {names})",
            )
        extra = {j for j in names if j not in self.layout.joint_names}
        if not extra <= self.ignored_joints:
            self.ignored_joints |= extra
            if self.notice is not None:
                self.notice(f"joint_states: ignoring joints {sorted(extra)} that "
                            f"{self.system.name} does not use "
                            f"(it uses {list(self.layout.joint_names)})")

    def add_odometry(self, msg: Any) -> MeasuredState | None:
        """Validate an Odometry; return the decoded state if its joint state is there."""
        if msg.header.frame_id != self.layout.odom_frame or (
            msg.child_frame_id != self.layout.base_frame
        ):
            raise self._reject(
                "frame",
                f"odom: frames {msg.header.frame_id!r} -> {msg.child_frame_id!r}, expected "
                f"{self.layout.odom_frame!r} -> {self.layout.base_frame!r}",
            )
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        t = msg.twist.twist
        values = (p.x, p.y, q.x, q.y, q.z, q.w, t.linear.x, t.linear.y, t.angular.z)
        if not all(map(math.isfinite, values)):
            raise self._reject("non_finite", "odom: non-finite pose or twist")
        norm2 = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w
        if abs(norm2 - 1.0) > 1e-6:
            raise self._reject(
                "quaternion", f"odom: orientation is not a unit quaternion (|q|^2={norm2:.6g})"
            )
        return self._add("odom", msg)

    def _add(self, stream: str, msg: Any) -> MeasuredState | None:
        stamp = stamp_ns(msg.header.stamp)
        if self.clock is not None:
            offset = stamp - self.clock()
            if abs(offset) > self.max_clock_offset_ns:
                raise self._reject(
                    "stamp_off_clock",
                    f"{stream}: stamp {stamp} ns is {offset / NS_PER_S:+.6g} s from the local "
                    f"clock (max_clock_offset {self.max_clock_offset_ns / NS_PER_S:g} s)")
        last = self.last_stamp_ns
        # A stamp far from the last used one (either way) is a candidate time
        # jump; it is confirmed only when a complete pair arrives at the new
        # time base, and only once the current time base has been quiet for
        # time_jump_confirm: fake stamps interleaved with live ones never reset.
        jump = last is not None and abs(stamp - last) > self.time_jump_ns
        now = self.wall()
        if jump:
            quiet = now - self._base_seen
            if quiet < self.time_jump_confirm_s:
                raise self._reject(
                    "time_jump_unconfirmed",
                    f"{stream}: stamp {stamp} ns is {(stamp - last) / NS_PER_S:+.6g} s from the "
                    f"last used state while that time base is live ({quiet:.3f} s ago; a jump "
                    f"is accepted after {self.time_jump_confirm_s:g} s without it)")
        elif last is not None and stamp <= last:
            raise self._reject(
                "stamp_not_increasing",
                f"{stream}: stamp {stamp} ns is not after the last used state {last} "
                f"({'repeated' if stamp == last else 'backwards'})",
            )
        else:
            self._base_seen = now
        pair = self.pairer.add(stream, stamp, msg)
        if pair is None:
            return None
        if jump:
            self.pairer.clear()  # pending halves belong to the old time base
            self.decoder.reset()
        js, od = pair["joint_states"], pair["odom"]
        q = od.pose.pose.orientation
        yaw = quaternion_to_yaw(q.x, q.y, q.z, q.w)
        p = od.pose.pose.position
        tw = od.twist.twist
        try:
            x, v = self.decoder.decode(
                js.name, js.position, js.velocity, (p.x, p.y), yaw,
                (tw.linear.x, tw.linear.y), tw.angular.z,
            )
        except NhInputError as exc:
            raise self._reject("decode", str(exc)) from None
        if self.envelope is not None:
            self._check_envelope(x, v)
        if jump:
            self.time_jumps += 1
            self.jumped = True
        self.pairer.discard_older(stamp)
        self.last_stamp_ns = stamp
        self._base_seen = now
        return MeasuredState(stamp, x, v)

    def _check_envelope(self, x: np.ndarray, v: np.ndarray) -> None:
        """Reject a state outside the physical envelope (also catches an overflow to inf)."""
        pos, vel = self.envelope  # type: ignore[misc]
        xs, vs = x.tolist(), v.tolist()
        if all(map(operator.le, map(abs, xs), pos)) and all(map(operator.le, map(abs, vs), vel)):
            return  # the usual case, in C; else find the first offender (NaN fails <= too)
        for values, limits, names, what in ((xs, pos, self.system.config_names, "x"),
                                            (vs, vel, self.system.velocity_names, "v")):
            for a, lim, name in zip(values, limits, names, strict=True):
                if not abs(a) <= lim:
                    raise self._reject(
                        "outside_envelope",
                        f"{self.system.name}: {what} {name}={a:.6g} is outside the state "
                        f"envelope +-{lim:g} (state_envelope)")

    @property
    def rejected_total(self) -> int:
        return sum(self.rejected.values())

    @property
    def unpaired(self) -> int:
        """Messages that never found their partner (lost or out of order)."""
        return self.pairer.dropped


def fill_joint_state(msg: Any, system: KinematicSystem, state: RosState, effort: Any) -> None:
    """Copy a RosState (and applied efforts) into a sensor_msgs/JointState."""
    names = layout(system).joint_names
    if tuple(msg.name) != names:  # a reused message keeps its names
        msg.name = list(names)
    msg.position = _floats(state.joint_position)
    msg.velocity = _floats(state.joint_velocity)
    msg.effort = _floats(effort)


def _floats(values: Any) -> list[float]:
    if isinstance(values, np.ndarray):
        return values.astype(float, copy=False).tolist()
    return [float(a) for a in values]


def fill_odometry(msg: Any, system: KinematicSystem, state: RosState) -> None:
    """Copy a RosState into a nav_msgs/Odometry (odom -> base_link, body-frame twist)."""
    lay = layout(system)
    pose = msg.pose.pose
    if msg.child_frame_id != lay.base_frame:  # a reused message keeps its frames
        msg.header.frame_id = lay.odom_frame
        msg.child_frame_id = lay.base_frame
        pose.position.z = 0.0
    pose.position.x, pose.position.y = state.position
    qx, qy, qz, qw = yaw_to_quaternion(state.yaw)
    pose.orientation.x, pose.orientation.y = qx, qy
    pose.orientation.z, pose.orientation.w = qz, qw
    tw = msg.twist.twist
    tw.linear.x, tw.linear.y = state.linear
    tw.angular.z = state.angular_z
