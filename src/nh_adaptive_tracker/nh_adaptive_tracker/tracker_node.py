"""Adaptive tracker node: effort commands that make the robot follow v_d.

Subscribes ``/joint_states`` + ``/odom`` (the measured state) and
``/desired_velocity`` (nh_msgs/ReducedVelocityStamped), matched by stamp (in
``mode: realtime`` with ``max_input_age`` the state samples are taken when a v_d
arrives and at each stale check, so only v_d and that timer wake the node);
runs law (12) (or the proportional ablation) and publishes
``/effort_controller/commands`` (std_msgs/Float64MultiArray, one entry per
actuated joint in the layout's order) and ``~/diagnostics``
(nh_msgs/TrackerDiagnostics, one per command while anything subscribes to it: a
debug topic, skipped when nobody listens). It knows the kinematics (actuator map B(x))
and nothing of the dynamics.

Safe behaviour: efforts are always finite and within ``effort_limit``; while
saturated the adaptation is frozen (no wind-up, ``anti_windup``; each
saturation episode is counted in ``saturation_events``). Invalid inputs
(state: see StateInput; v_d: wrong length, non-finite, other system or
frame, stamps that repeat or go backwards) are rejected, logged rate-limited
per reason and counted (``TrackerDiagnostics.rejected_messages``, which also
counts malformed samples the runtime dropped). In ``mode: realtime``, if no
fresh state/v_d pair has arrived for ``max_input_age`` seconds, or the pair
is older than that (ROS time, 0 = no check), zero effort is published
(checked at ``stale_check_rate``; each stale period is logged once and
counted in ``stale_events``, and flagged ``stale_input`` in the diagnostics).
A stamp jump larger than ``time_jump`` (plant restarted, bag replayed)
resets f, A, B -- once the old time base has been quiet for
``time_jump_confirm`` (fake stamps among live ones are rejected instead); in
realtime, stamps further than ``max_clock_offset`` from the local clock are
rejected. States and v_d outside ``state_envelope`` (and vdot_d beyond
``max_desired_acceleration``) are rejected before the math. Every reset of the
adaptation is counted (``time_jump_resets``, ``nonfinite_resets``) and logged
at most once a second. More publishers than ``expected_publishers`` on an input
are logged and counted (``extra_publisher_policy: refuse``: zero effort while
they are there).
"""

from __future__ import annotations

import math
import operator
import time
from collections import Counter

import numpy as np
from nh_dds_runtime.seam import Node, import_message
from nh_kinematics.errors import NhInputError
from nh_kinematics.ros_messages import (
    NS_PER_S,
    RejectLog,
    StampPairer,
    StateInput,
    set_stamp,
    stamp_ns,
)
from nh_node_tools.node_tools import (
    ParameterError,
    apply_scheduling,
    declare_from_schema,
    decode_errors,
    qos_profile,
    run_node,
    write_node_summary,
)
from nh_node_tools.on_demand import read_on_demand, take_waiting
from nh_node_tools.process_stats import ActiveCpu, process_stats
from nh_node_tools.publisher_watch import PublisherWatch
from nh_node_tools.schema import group

from nh_adaptive_tracker.sampled import SampledTracker
from nh_adaptive_tracker.tracker import TrackerGains, make_tracker
from nh_kinematics import make_system

JointState = import_message("sensor_msgs/msg/JointState")
Odometry = import_message("nav_msgs/msg/Odometry")
Float64MultiArray = import_message("std_msgs/msg/Float64MultiArray")
ReducedVelocityStamped = import_message("nh_msgs/msg/ReducedVelocityStamped")
TrackerDiagnostics = import_message("nh_msgs/msg/TrackerDiagnostics")

class TrackerNode(Node):
    """Wraps the model-free tracker in ROS topics."""

    def __init__(self) -> None:
        super().__init__("adaptive_tracker")
        self.done = False
        self.exit_code = 0
        # Names, defaults and checks: tracker_parameters.yaml (nh_node_tools.schema).
        p = declare_from_schema(self, "adaptive_tracker")
        name = p["system"]
        self.system = make_system(name, **group(p, "kinematics"))
        self.law = p["law"]
        k, sigma, beta = p["k"], p["sigma"], p["beta"]
        self.dt = p["dt"]
        self.effort_limit = p["effort_limit"]
        self.anti_windup = p["anti_windup"]
        self.mode = p["mode"]
        apply_scheduling(self, p)
        self.max_input_age = p["max_input_age"]
        stale_rate = p["stale_check_rate"]
        self.summary_file = p["summary_file"]
        try:
            self.tracker = make_tracker(self.law, self.system.r,
                                        TrackerGains(k=k, sigma=sigma, beta=beta), self.dt)
        except NhInputError as exc:
            raise ParameterError(str(exc)) from None
        self.state_input = StateInput.from_parameters(
            self.system, p, clock=self._now_ns, notice=self.get_logger().info)
        # the v_d checks use the state input's clock and jump bounds (one mapping)
        self.max_clock_offset_ns = self.state_input.max_clock_offset_ns
        self.velocity_envelope = [float(a) for a in p["state_envelope.velocity"]]
        self.max_desired_acceleration = p["max_desired_acceleration"]
        self.pairer = StampPairer(("state", "v_d"))
        self.time_jump_ns = self.state_input.time_jump_ns
        self.reject_log = RejectLog(self.get_logger().warn)
        self.check_age = self.mode == "realtime" and self.max_input_age > 0
        self.max_input_age_ns = int(self.max_input_age * NS_PER_S)
        qos = qos_profile(p)
        self.effort_pub = self.create_publisher(
            Float64MultiArray, "effort_controller/commands", qos)
        self.diag_pub = self.create_publisher(TrackerDiagnostics, "~/diagnostics", qos)
        self._command = Float64MultiArray()
        self._diag = TrackerDiagnostics(law=self.law)
        inputs = [
            self.create_subscription(JointState, "joint_states", self.on_joint_state, qos),
            self.create_subscription(Odometry, "odom", self.on_odometry, qos),
            self.create_subscription(ReducedVelocityStamped, "desired_velocity",
                                     self.on_desired_velocity, qos)]
        self.publisher_watch = PublisherWatch(self, inputs, p)
        # In real time the state is taken when its v_d arrives (nh_node_tools.on_demand)
        # and at each stale check: one wake-up a period instead of two, measured -16 %
        # of this node's CPU in the three-process graph. In lockstep it is taken as it
        # comes: there its decoding overlaps the stabilizer's law, off the loop's
        # serial path (taken on demand, lockstep ran 0.87x).
        self.state_on_demand = inputs[:2] if self.check_age else []
        for sub in self.state_on_demand:
            read_on_demand(sub)
        if self.check_age:
            self.create_timer(1.0 / stale_rate, self.check_stale)
        self.last_input_ns: int | None = None  # ROS time of the last computed command
        # the adaptive norms are read from the core only for a diagnostics message
        self.sampled = SampledTracker(self.system, self.tracker, self.effort_limit,
                                      self.anti_windup, with_norms=False)
        self.stale = False
        self.commands = 0
        self.diagnostics_published = 0
        self.rejected_by: Counter[str] = Counter()
        self.stale_events = 0
        self.stale_commands = 0
        self.old_pairs = 0
        self._last_check: float | None = None
        self._check_period = 1.0 / stale_rate
        self.saturation_events = 0
        self.saturated_commands = 0
        self.time_jump_resets = 0
        self.nonfinite_resets = 0
        self.refused_commands = 0  # zero published: extra publishers (policy refuse)
        self.peak_effort = 0.0
        self.active_cpu = ActiveCpu()
        self.get_logger().info(
            f"tracker: {name} law={self.law} k={k} sigma={sigma} beta={beta} dt={self.dt} "
            f"effort_limit={self.effort_limit} anti_windup={self.anti_windup} mode={self.mode} "
            f"max_input_age={self.max_input_age if self.check_age else 'off'}"
        )

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    @property
    def rejected(self) -> int:
        """Every input rejected so far: v_d, state messages and malformed samples."""
        return (sum(self.rejected_by.values()) + self.state_input.rejected_total
                + decode_errors(self))

    def _reject(self, reason: str, detail: str) -> None:
        self.rejected_by[reason] += 1
        self.reject_log(reason, detail)

    # ----------------------------------------------------------------- inputs
    def on_joint_state(self, msg: JointState) -> None:
        self._state(self.state_input.add_joint_state, msg)

    def on_odometry(self, msg: Odometry) -> None:
        self._state(self.state_input.add_odometry, msg)

    def _state(self, add, msg) -> None:
        state, jumped = self.state_input.feed(add, msg, self.reject_log)
        if jumped:
            self._reset(f"time jump in state stamps (jump {self.state_input.time_jumps})")
        if state is not None:
            self._pair("state", state.stamp_ns, state)

    def on_desired_velocity(self, msg: ReducedVelocityStamped) -> None:
        for sub in self.state_on_demand:  # the states this v_d may answer (realtime)
            take_waiting(sub)
        r = self.system.r
        if len(msg.v_d) != r or len(msg.vdot_d) != r:
            self._reject("desired_velocity_length",
                         f"desired velocity has {len(msg.v_d)} v_d and {len(msg.vdot_d)} vdot_d "
                         f"entries, expected {r}")
            return
        if not (all(map(math.isfinite, msg.v_d)) and all(map(math.isfinite, msg.vdot_d))):
            self._reject("non_finite", "desired velocity has non-finite v_d or vdot_d")
            return
        if msg.system != self.system.name:
            self._reject("system", f"desired velocity is for system {msg.system!r}, this tracker "
                                   f"runs {self.system.name!r}")
            return
        if msg.header.frame_id != self.state_input.layout.base_frame:
            self._reject("frame", f"desired velocity in frame {msg.header.frame_id!r}, expected "
                                  f"{self.state_input.layout.base_frame!r}")
            return
        # (lengths checked above; C-level maps: this runs for every message)
        if not (all(map(operator.le, map(abs, msg.v_d), self.velocity_envelope))
                and max(map(abs, msg.vdot_d)) <= self.max_desired_acceleration):
            self._reject("outside_envelope",
                         f"desired velocity v_d={list(msg.v_d)} vdot_d={list(msg.vdot_d)} is "
                         f"outside the envelope (state_envelope.velocity "
                         f"{self.velocity_envelope}, max_desired_acceleration "
                         f"{self.max_desired_acceleration:g})")
            return
        stamp = stamp_ns(msg.header.stamp)
        if self.max_clock_offset_ns:
            offset = stamp - self._now_ns()
            if abs(offset) > self.max_clock_offset_ns:
                self._reject("stamp_off_clock",
                             f"desired velocity stamp {stamp} ns is {offset / NS_PER_S:+.6g} s "
                             f"from the local clock (max_clock_offset "
                             f"{self.max_clock_offset_ns / NS_PER_S:g} s)")
                return
        last = self.sampled.last_stamp
        if last is not None and stamp <= last and last - stamp <= self.time_jump_ns:
            self._reject("stamp_not_increasing",
                         f"desired velocity stamp {stamp} ns is not after the last used pair "
                         f"{last} ({'repeated' if stamp == last else 'backwards'})")
            return
        self._pair("v_d", stamp, msg)

    def _pair(self, stream: str, stamp: int, item) -> None:
        done = self.pairer.add(stream, stamp, item)
        if done is None:
            return
        if not self.sampled.accept(stamp):
            self._reject("stamp_not_increasing",
                         f"state/v_d pair at {stamp} ns is not after the last used pair")
            return
        self.pairer.discard_older(stamp)
        self.compute(done["state"], done["v_d"])

    def _reset(self, why: str) -> None:
        self.sampled.reset()
        self.pairer.clear()
        self.time_jump_resets += 1
        self.get_logger().warn(f"{why}: adaptive elements reset", throttle_duration_sec=1.0)

    # ---------------------------------------------------------------- control
    def compute(self, state, desired) -> None:
        self.active_cpu.mark()
        if self.check_age:
            now = self.get_clock().now().nanoseconds
            if now - state.stamp_ns > self.max_input_age_ns:
                # Too old to act on (a backlog, or a sender's clock behind ours): not
                # used; if nothing fresh follows, check_stale publishes zero effort.
                self.old_pairs += 1
                return
        if self.publisher_watch.refusing:
            # More publishers than expected on an input (policy refuse): nothing from the
            # contested inputs is acted on; zero effort, flagged like stale input.
            self.refused_commands += 1
            zero = np.zeros(self.system.p)
            self.publish(zero)
            self.publish_diagnostics(state.stamp_ns, np.zeros(self.system.r),
                                     np.zeros(self.system.r), zero, False, stale=True)
            return
        was_saturated = self.sampled.saturated
        cmd = self.sampled.step(state.stamp_ns, state.x, state.v,
                                np.asarray(desired.v_d, dtype=float),
                                np.asarray(desired.vdot_d, dtype=float))
        if cmd.saturated:
            self.saturated_commands += 1
            if not was_saturated:
                self.saturation_events += 1
                self.get_logger().warn(
                    f"efforts saturated at +-{self.effort_limit}"
                    f"{': adaptation frozen' if self.anti_windup else ''} "
                    f"(saturation event {self.saturation_events})",
                    throttle_duration_sec=1.0)
        if cmd.reset:
            self.nonfinite_resets += 1
            self.get_logger().error(
                f"non-finite effort computed: publishing zero and resetting the adaptive "
                f"elements (reset {self.nonfinite_resets})", throttle_duration_sec=1.0)
        if self.stale:
            self.get_logger().info("fresh state and desired velocity again: tracking")
        self.stale = False
        if self.check_age:  # what check_stale measures the input age from
            self.last_input_ns = self.get_clock().now().nanoseconds
        self.publish(cmd.effort)
        self.publish_diagnostics(cmd.stamp_ns, cmd.tracking_error, cmd.force, cmd.effort,
                                 cmd.saturated, stale=False)

    def publish_diagnostics(self, stamp: int, e, F, T, saturated: bool, stale: bool) -> None:
        """The command's diagnostics, with the core's adaptive norms after its update.

        Built and published only while something subscribes (a recorder, ``ros2 topic
        echo``, a live view), the ROS idiom for a debug topic: filling and serializing it
        cost the composed lockstep graph ~6 % of a step that nobody read."""
        if not self.diag_pub.get_subscription_count():
            return
        diag = self._diag  # refilled every time, like the command message
        set_stamp(diag.header.stamp, stamp)
        diag.tracking_error = np.asarray(e, dtype=float).tolist()
        diag.reduced_force = np.asarray(F, dtype=float).tolist()
        diag.effort = np.asarray(T, dtype=float).tolist()
        diag.f_norm, diag.a_norm, diag.b_norm = self.tracker.norms()
        diag.saturated = saturated
        diag.stale_input = stale
        diag.rejected_messages = self.rejected
        diag.stale_events = self.stale_events
        diag.saturation_events = self.saturation_events
        self.diag_pub.publish(diag)
        self.diagnostics_published += 1

    def publish(self, T: np.ndarray) -> None:
        # One message object, refilled for every command: publish serializes at
        # once, and building a message costs more than filling one.
        efforts = np.asarray(T, dtype=float).tolist()
        self._command.data = efforts
        self.effort_pub.publish(self._command)
        self.commands += 1
        self.peak_effort = max(self.peak_effort, *map(abs, efforts))

    def _go_stale(self, age: float, what: str) -> None:
        """Publish zero effort (and flag it); log and count the transition once."""
        if not self.stale:
            self.stale = True
            self.stale_events += 1
            self.get_logger().warn(
                f"{what} {age:.3f} s (max_input_age {self.max_input_age} s): publishing "
                f"zero effort (stale event {self.stale_events})")
        zero = np.zeros(self.system.p)
        self.stale_commands += 1
        self.publish(zero)
        self.publish_diagnostics(self.get_clock().now().nanoseconds, np.zeros(self.system.r),
                                 np.zeros(self.system.r), zero, False, stale=True)

    def check_stale(self) -> None:
        """Zero effort when the inputs stop (no state/v_d pair for max_input_age)."""
        # States no v_d has come for (the stabilizer stopped, or a state came after its
        # v_d): taken here too, at stale_check_rate, so none waits longer than that.
        for sub in self.state_on_demand:
            take_waiting(sub)
        wall = time.monotonic()
        slept = self._last_check is not None and wall - self._last_check > 3 * self._check_period
        self._last_check = wall
        if self.last_input_ns is None or slept:
            # After a pause of this process (descheduled), timers run before the
            # queued messages: look again once those are processed.
            return
        age = (self.get_clock().now().nanoseconds - self.last_input_ns) / NS_PER_S
        if age > self.max_input_age:
            self._go_stale(age, "no fresh state/desired velocity pair for")

    def on_shutdown(self) -> None:
        f, a, b = self.tracker.norms()
        summary = {
            "node": "adaptive_tracker",
            "law": self.law,
            "commands": self.commands,
            "diagnostics_published": self.diagnostics_published,
            "rejected": self.rejected,
            "rejected_by_reason": {**dict(self.rejected_by), **{
                f"state.{k}": n for k, n in self.state_input.rejected.items()}},
            "decode_errors": decode_errors(self),
            "unpaired": self.state_input.unpaired + self.pairer.dropped,
            "time_jumps": self.state_input.time_jumps,
            "ignored_joints": sorted(self.state_input.ignored_joints),
            "time_jump_resets": self.time_jump_resets,
            "nonfinite_resets": self.nonfinite_resets,
            "refused_commands": self.refused_commands,
            **self.publisher_watch.summary(),
            "stale_events": self.stale_events,
            "stale_commands": self.stale_commands,
            "old_pairs": self.old_pairs,
            "saturation_events": self.saturation_events,
            "saturated_commands": self.saturated_commands,
            "effort_limit": self.effort_limit,
            "peak_effort": self.peak_effort,
            "adaptive_norms": {"f": f, "A": a, "B": b},
            **process_stats(self.active_cpu),
        }
        write_node_summary(self, self.summary_file, summary)


def main(args: list[str] | None = None) -> None:
    raise SystemExit(run_node(TrackerNode, "adaptive_tracker", args))


if __name__ == "__main__":
    main()
