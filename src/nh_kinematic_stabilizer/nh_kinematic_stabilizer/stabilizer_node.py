"""Kinematic stabilizer node: desired reduced velocity from the measured state.

Subscribes ``/joint_states`` and ``/odom`` (paired by stamp), computes v_d and
vdot_d with the chosen chained-form law (Theorem 1 smoothing inside the
eps-ball), and publishes ``/desired_velocity`` (nh_msgs/ReducedVelocityStamped)
with the stamp of the state it was computed from. Knows kinematics only.

Safe behaviour: invalid messages are rejected (counted per reason in the
summary's ``rejected``, logged rate-limited per reason) and never reach the
law; malformed bytes are dropped by the runtime (``decode_errors``). A state
within ``singular_margin`` of the chart's singular set gives status SINGULAR
and v_d = 0 (stop commanding motion; entering and leaving are logged once
each). In ``mode: realtime`` a state older than ``max_state_age`` (ROS time,
0 = no check) gives nothing at all (each stale period is logged once and
counted in ``stale_events``; in lockstep, stamps are simulated time and the
check is off). A stamp jump larger than ``time_jump`` seconds (plant
restarted, bag replayed) restarts the law's time origin (``time_jumps``), once
the old time base has been quiet for ``time_jump_confirm``; in realtime, stamps
further than ``max_clock_offset`` from the local clock are rejected, and states
outside ``state_envelope`` always are. More publishers than
``expected_publishers`` on an input are logged and counted
(``extra_publisher_policy: refuse``: nothing is published while they are there).
"""

from __future__ import annotations

from nh_dds_runtime.seam import Node, import_message
from nh_kinematics.errors import NhInputError
from nh_kinematics.ros_messages import NS_PER_S, RejectLog, StateInput, set_stamp
from nh_node_tools.core_choice import chosen_core
from nh_node_tools.node_tools import (
    ParameterError,
    apply_scheduling,
    declare_from_schema,
    decode_errors,
    qos_profile,
    run_node,
    write_node_summary,
)
from nh_node_tools.process_stats import ActiveCpu, process_stats
from nh_node_tools.publisher_watch import PublisherWatch
from nh_node_tools.schema import group

from nh_kinematic_stabilizer.compiled_core import CompiledStabilizer
from nh_kinematic_stabilizer.sampled import (
    STATUS_INVALID_STATE,
    STATUS_SINGULAR,
    SampledStabilizer,
)
from nh_kinematic_stabilizer.stabilizer import KinematicStabilizer
from nh_kinematics import make_system

JointState = import_message("sensor_msgs/msg/JointState")
Odometry = import_message("nav_msgs/msg/Odometry")
ReducedVelocityStamped = import_message("nh_msgs/msg/ReducedVelocityStamped")


class StabilizerNode(Node):
    """Wraps :class:`KinematicStabilizer` in ROS topics."""

    def __init__(self) -> None:
        super().__init__("kinematic_stabilizer")
        self.done = False
        self.exit_code = 0
        # Names, defaults and checks: stabilizer_parameters.yaml (nh_node_tools.schema).
        p = declare_from_schema(self, "kinematic_stabilizer")
        name = p["system"]
        try:
            self.system = make_system(name, goal=p["goal"], **group(p, "kinematics"))
        except NhInputError as exc:
            raise ParameterError(f"parameter 'goal': {exc}") from None
        law, eps = p["law"], p["eps"]
        margin, time_scale = p["singular_margin"], p["time_scale"]
        self.mode = p["mode"]
        apply_scheduling(self, p)
        self.max_state_age = p["max_state_age"]
        self.summary_file = p["summary_file"]
        try:
            self.stabilizer = KinematicStabilizer(self.system, law=law, eps=eps,
                                                  singular_margin=margin, time_scale=time_scale)
        except NhInputError as exc:
            raise ParameterError(str(exc)) from None
        self.law_name = law
        self.input = StateInput.from_parameters(
            self.system, p, clock=lambda: self.get_clock().now().nanoseconds,
            notice=self.get_logger().info)
        self.reject_log = RejectLog(self.get_logger().warn)
        self.check_age = self.mode == "realtime" and self.max_state_age > 0
        qos = qos_profile(p)
        self.pub = self.create_publisher(ReducedVelocityStamped, "desired_velocity", qos)
        self._out = ReducedVelocityStamped(system=name, law=law)
        self._out.header.frame_id = self.input.layout.base_frame
        inputs = [self.create_subscription(JointState, "joint_states", self.on_joint_state, qos),
                  self.create_subscription(Odometry, "odom", self.on_odometry, qos)]
        self.publisher_watch = PublisherWatch(self, inputs, p)
        self.refused = 0  # states not used: extra publishers (policy refuse)
        self.core_name = p["core"]
        self.sampled = SampledStabilizer(
            chosen_core(self, p, self.stabilizer, CompiledStabilizer))
        self.active_cpu = ActiveCpu()
        self.published = 0
        self.singular = 0
        self.invalid = 0
        self.stale = 0
        self.stale_events = 0
        self._in_stale = False
        self._in_singular = False
        self.singular_events = 0
        self.last_rho = float("nan")
        self.get_logger().info(
            f"stabilizer: {name} law={law} eps={eps} goal={self.system.goal.tolist()} "
            f"singular_margin={margin} core={self.core_name} mode={self.mode} max_state_age="
            f"{self.max_state_age if self.check_age else 'off'}"
        )

    def on_joint_state(self, msg: JointState) -> None:
        self._handle(self.input.add_joint_state, msg)

    def on_odometry(self, msg: Odometry) -> None:
        self._handle(self.input.add_odometry, msg)

    def _handle(self, add, msg) -> None:
        state, jumped = self.input.feed(add, msg, self.reject_log)
        if jumped:
            self.sampled.restart()
            self.get_logger().warn(
                f"time jump in state stamps (jump {self.input.time_jumps}): restarting the "
                "law's time origin")
        if state is None:
            return
        if self.publisher_watch.refusing:
            self.refused += 1  # publish nothing: the tracker goes stale and commands zero
            return
        if self.check_age:
            age = (self.get_clock().now().nanoseconds - state.stamp_ns) / NS_PER_S
            if age > self.max_state_age:
                self.stale += 1
                if not self._in_stale:
                    self.stale_events += 1
                    self.get_logger().warn(
                        f"state is {age:.3f} s old (max_state_age {self.max_state_age} s): "
                        "publishing nothing until fresh state arrives")
                self._in_stale = True
                return
            if self._in_stale:
                self.get_logger().info("fresh state again: publishing")
            self._in_stale = False
        self.publish_for(state)

    def publish_for(self, state) -> None:
        self.active_cpu.mark()
        sample = self.sampled.step(state.stamp_ns, state.x, state.v)
        if sample.status == STATUS_SINGULAR:
            self.singular += 1
            if not self._in_singular:
                self.singular_events += 1
                self.get_logger().error(
                    f"singular state, commanding zero velocity: {sample.reason}")
            self._in_singular = True
        elif sample.status == STATUS_INVALID_STATE:
            self.invalid += 1
            self.get_logger().error(f"{sample.reason}: commanding zero velocity",
                                    throttle_duration_sec=1.0)
        else:
            if self._in_singular:
                self._in_singular = False
                self.get_logger().info("state is inside the chart again: commanding motion")
            self.last_rho = sample.rho
            self.published += 1
        # One message object, refilled every time (publish serializes at once);
        # header.frame_id, system and law were set when it was made.
        out = self._out
        set_stamp(out.header.stamp, sample.stamp_ns)
        out.status = sample.status
        out.v_d, out.vdot_d = sample.v_d.tolist(), sample.vdot_d.tolist()
        out.rho, out.inside_eps_ball, out.z = sample.rho, sample.inside, sample.z.tolist()
        self.pub.publish(out)

    def on_shutdown(self) -> None:
        summary = {
            "node": "kinematic_stabilizer",
            "core": self.core_name,
            "published": self.published,
            "published_total": self.published + self.singular + self.invalid,
            "singular": self.singular,
            "singular_events": self.singular_events,
            "invalid": self.invalid,
            "stale": self.stale,
            "stale_events": self.stale_events,
            "rejected": dict(self.input.rejected),
            "rejected_total": self.input.rejected_total,
            "decode_errors": decode_errors(self),
            "unpaired": self.input.unpaired,
            "ignored_joints": sorted(self.input.ignored_joints),
            "time_jumps": self.input.time_jumps,
            "refused": self.refused,
            **self.publisher_watch.summary(),
            "last_rho": self.last_rho,
            **process_stats(self.active_cpu),
        }
        write_node_summary(self, self.summary_file, summary)


def main(args: list[str] | None = None) -> None:
    raise SystemExit(run_node(StabilizerNode, "kinematic_stabilizer", args))


if __name__ == "__main__":
    main()
