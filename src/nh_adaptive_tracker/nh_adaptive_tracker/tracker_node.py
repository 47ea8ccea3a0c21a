"""Adaptive tracker node: effort commands that make the robot follow v_d.

Subscribes ``/joint_states`` + ``/odom`` (the measured state) and
``/desired_velocity`` (nh_msgs/ReducedVelocityStamped), matched by stamp;
runs law (12) (or the proportional ablation) and publishes
``/effort_controller/commands`` (std_msgs/Float64MultiArray, one entry per
actuated joint in the layout's order) and ``~/diagnostics``
(nh_msgs/TrackerDiagnostics). It knows the kinematics (actuator map B(x))
and nothing of the dynamics.

Safe behaviour: efforts are always finite and within ``effort_limit``; while
saturated the adaptation is frozen (no wind-up); if no fresh state/v_d pair
has arrived for ``max_input_age`` seconds (ROS time, 0 = no check) zero
effort is published (checked at ``stale_check_rate``); a stamp jump larger
than ``time_jump`` resets f, A, B.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from nh_dds_runtime.node_tools import (
    ParameterError,
    declare,
    declare_positive_group,
    process_stats,
    run_node,
)
from nh_dds_runtime.seam import Node, QoSProfile, import_message
from nh_kinematics.errors import NhInputError
from nh_kinematics.ros_messages import NS_PER_S, StampPairer, StateInput, set_stamp, stamp_ns

from nh_adaptive_tracker.tracker import TrackerGains, make_tracker
from nh_kinematics import KINEMATIC_PARAMETERS, SYSTEM_NAMES, make_system

JointState = import_message("sensor_msgs/msg/JointState")
Odometry = import_message("nav_msgs/msg/Odometry")
Float64MultiArray = import_message("std_msgs/msg/Float64MultiArray")
ReducedVelocityStamped = import_message("nh_msgs/msg/ReducedVelocityStamped")
TrackerDiagnostics = import_message("nh_msgs/msg/TrackerDiagnostics")

NODE_LAWS = ("adaptive", "proportional")  # computed torque needs a model: in-process only


class TrackerNode(Node):
    """Wraps the model-free tracker in ROS topics."""

    def __init__(self) -> None:
        super().__init__("adaptive_tracker")
        self.done = False
        self.exit_code = 0
        name = declare(self, "system", "two_wheel", choices=SYSTEM_NAMES)
        kin = declare_positive_group(self, "kinematics", KINEMATIC_PARAMETERS[name])
        self.system = make_system(name, **kin)
        self.law = declare(self, "law", "adaptive", choices=NODE_LAWS)
        k = declare(self, "k", 10.0, lambda a: a > 0, "> 0")
        sigma = declare(self, "sigma", 0.1, lambda a: a > 0, "> 0")
        beta = declare(self, "beta", 10.0, lambda a: a > 0, "> 0")
        self.dt = declare(self, "dt", 0.002, lambda a: a > 0, "> 0")
        self.effort_limit = declare(self, "effort_limit", 1000.0, lambda a: a > 0, "> 0")
        self.max_input_age = declare(self, "max_input_age", 0.0, lambda a: a >= 0,
                                     ">= 0 (0: no check)")
        stale_rate = declare(self, "stale_check_rate", 100.0, lambda a: a > 0, "> 0")
        time_jump = declare(self, "time_jump", 1.0, lambda a: a > 0, "> 0")
        self.summary_file = declare(self, "summary_file", "")
        try:
            self.tracker = make_tracker(self.law, self.system.r,
                                        TrackerGains(k=k, sigma=sigma, beta=beta), self.dt)
        except NhInputError as exc:
            raise ParameterError(str(exc)) from None
        self.state_input = StateInput(self.system, time_jump_s=time_jump)
        self.pairer = StampPairer(("state", "v_d"))
        self.time_jump_ns = int(time_jump * NS_PER_S)
        qos = QoSProfile(depth=100)
        self.effort_pub = self.create_publisher(
            Float64MultiArray, "/effort_controller/commands", qos)
        self.diag_pub = self.create_publisher(TrackerDiagnostics, "~/diagnostics", qos)
        self.create_subscription(JointState, "/joint_states", self.on_joint_state, qos)
        self.create_subscription(Odometry, "/odom", self.on_odometry, qos)
        self.create_subscription(ReducedVelocityStamped, "/desired_velocity",
                                 self.on_desired_velocity, qos)
        if self.max_input_age > 0:
            self.create_timer(1.0 / stale_rate, self.check_stale)
        self.last_input_ns: int | None = None  # ROS time of the last computed command
        self.last_pair_stamp: int | None = None
        self.saturated = False
        self.stale = False
        self.commands = 0
        self.diagnostics_published = 0
        self.rejected = 0
        self.stale_events = 0
        self.saturation_events = 0
        self.peak_effort = 0.0
        self.get_logger().info(
            f"tracker: {name} law={self.law} k={k} sigma={sigma} beta={beta} dt={self.dt} "
            f"effort_limit={self.effort_limit}"
        )

    # ----------------------------------------------------------------- inputs
    def on_joint_state(self, msg: JointState) -> None:
        self._state(self.state_input.add_joint_state, msg)

    def on_odometry(self, msg: Odometry) -> None:
        self._state(self.state_input.add_odometry, msg)

    def _state(self, add, msg) -> None:
        try:
            state = add(msg)
        except NhInputError as exc:
            self.rejected += 1
            self.get_logger().warn(f"rejected state message: {exc}", throttle_duration_sec=1.0)
            return
        if self.state_input.jumped:
            self.state_input.jumped = False
            self._reset("time jump in state stamps")
        if state is not None:
            self._pair("state", state.stamp_ns, state)

    def on_desired_velocity(self, msg: ReducedVelocityStamped) -> None:
        r = self.system.r
        if len(msg.v_d) != r or len(msg.vdot_d) != r or not (
            np.all(np.isfinite(msg.v_d)) and np.all(np.isfinite(msg.vdot_d))
        ):
            self.rejected += 1
            self.get_logger().warn(
                f"rejected desired velocity: expected {r} finite v_d and vdot_d entries",
                throttle_duration_sec=1.0)
            return
        self._pair("v_d", stamp_ns(msg.header.stamp), msg)

    def _pair(self, stream: str, stamp: int, item) -> None:
        done = self.pairer.add(stream, stamp, item)
        if done is None:
            return
        if self.last_pair_stamp is not None and stamp <= self.last_pair_stamp:
            self.rejected += 1
            return
        self.last_pair_stamp = stamp
        self.compute(done["state"], done["v_d"])

    def _reset(self, why: str) -> None:
        self.tracker.reset()
        self.pairer.clear()
        self.last_pair_stamp = None
        self.saturated = False
        self.get_logger().warn(f"{why}: adaptive elements reset")

    # ---------------------------------------------------------------- control
    def compute(self, state, desired) -> None:
        v_d = np.asarray(desired.v_d, dtype=float)
        vdot_d = np.asarray(desired.vdot_d, dtype=float)
        F = self.tracker.update(state.v, v_d, vdot_d, freeze=self.saturated)
        T = self.system.efforts_from_force(state.x, F)
        limit = self.effort_limit
        saturated = bool(np.any(np.abs(T) > limit))
        if saturated:
            if not self.saturated:
                self.saturation_events += 1
                self.get_logger().warn(f"efforts saturated at +-{limit}: adaptation frozen",
                                       throttle_duration_sec=1.0)
            T = np.clip(T, -limit, limit)
        self.saturated = saturated
        if not np.all(np.isfinite(T)):  # last guard: never publish NaN
            self.get_logger().error("non-finite effort computed: publishing zero and resetting")
            self.tracker.reset()
            T = np.zeros(self.system.p)
        self.stale = False
        self.last_input_ns = self.get_clock().now().nanoseconds
        self.publish(T)
        diag = TrackerDiagnostics()
        set_stamp(diag.header.stamp, state.stamp_ns)
        diag.law = self.law
        diag.tracking_error = (v_d - state.v).tolist()
        diag.reduced_force = np.asarray(F, dtype=float).tolist()
        diag.effort = T.tolist()
        diag.f_norm, diag.a_norm, diag.b_norm = self.tracker.norms()
        diag.saturated = saturated
        diag.stale_input = False
        diag.rejected_messages = self.rejected + sum(self.state_input.rejected.values())
        diag.stale_events = self.stale_events
        diag.saturation_events = self.saturation_events
        self.diag_pub.publish(diag)
        self.diagnostics_published += 1

    def publish(self, T: np.ndarray) -> None:
        msg = Float64MultiArray()
        msg.data = [float(a) for a in T]
        self.effort_pub.publish(msg)
        self.commands += 1
        self.peak_effort = max(self.peak_effort, float(np.max(np.abs(T))))

    def check_stale(self) -> None:
        """Zero effort when the inputs stop (state or v_d older than max_input_age)."""
        now = self.get_clock().now().nanoseconds
        if self.last_input_ns is None:
            return
        age = (now - self.last_input_ns) / NS_PER_S
        if age <= self.max_input_age:
            return
        if not self.stale:
            self.stale = True
            self.stale_events += 1
            self.get_logger().warn(
                f"no fresh state/desired velocity for {age:.3f} s: publishing zero effort")
        self.publish(np.zeros(self.system.p))

    def on_shutdown(self) -> None:
        f, a, b = self.tracker.norms()
        summary = {
            "node": "adaptive_tracker",
            "law": self.law,
            "commands": self.commands,
            "diagnostics_published": self.diagnostics_published,
            "rejected": self.rejected + sum(self.state_input.rejected.values()),
            "stale_events": self.stale_events,
            "saturation_events": self.saturation_events,
            "peak_effort": self.peak_effort,
            "adaptive_norms": {"f": f, "A": a, "B": b},
            **process_stats(),
        }
        if self.summary_file:
            Path(self.summary_file).write_text(json.dumps(summary, indent=2))


def main(args: list[str] | None = None) -> None:
    raise SystemExit(run_node(TrackerNode, "adaptive_tracker", args))


if __name__ == "__main__":
    main()
