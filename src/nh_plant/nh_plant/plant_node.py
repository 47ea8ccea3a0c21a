"""Plant simulator node: the "real world" of one seed system, published like a robot driver.

Publishes ``/joint_states`` (sensor_msgs/JointState) and ``/odom``
(nav_msgs/Odometry, odom -> base_link) with the same stamp every step, and
``/clock`` when it owns simulated time (to whoever subscribes: with no listener
a step skips it); subscribes effort commands on
``/effort_controller/commands`` (std_msgs/Float64MultiArray, one entry per
actuated joint in the documented order, see nh_kinematics.ros_interface) and
holds each command over the step (zero-order hold).

Time modes (parameter ``mode``):

- ``lockstep``: step k+1 is integrated only after the command computed from
  step k arrived; stamps are simulated time k*dt, published on /clock (to
  listeners). Runs are deterministic and as fast as the graph allows. A command
  that does not arrive within ``lockstep_timeout`` (wall seconds) is reported and
  the run stops with an error instead of waiting forever.
- ``realtime``: steps on the wall clock at 1/dt like hardware, with the
  latest command; stamps are ROS time. A step with no new command since the
  previous state counts as a late command; a command older than
  ``command_timeout`` is replaced by zero effort.

Reliability: an invalid command (wrong length, non-finite) is rejected,
counted per reason and logged (rate-limited); it is never applied and, in
lockstep, never taken as the answer to a state (the step waits for a valid
one, or the lockstep timeout reports it). A command beyond ``effort_limit`` is
clipped or rejected (``command_limit_policy``), counted
(``out_of_limit_commands``) and logged at most once a second. More publishers
than ``expected_publishers`` on the command topic (a second controller, a rogue
process) are logged, counted and listed in the summary; with
``extra_publisher_policy: refuse`` the plant applies zero effort while they are
there (lockstep: stops with exit code 3). Malformed bytes are dropped by the
runtime and counted (``decode_errors``). ``qos_reliability``/``qos_depth``
choose the topics' QoS; ``drop_probability`` (test only, seeded by
``drop_seed``) drops each outgoing /joint_states and /odom message with that
probability, to exercise message loss. Latency and deadline statistics are
also reported per ``stats_window`` wall seconds (``windows`` in the summary,
one log line each), with bounded memory however long the run.

Size: one node class; its two time modes share the step, the command
checks and the statistics above (one state each), and everything without ROS
is already apart (``dynamics``, ``integrator``, ``disturbance``,
``nh_node_tools``).
"""

from __future__ import annotations

import math
import random
import time
from array import array
from collections import Counter

import numpy as np
from nh_dds_runtime.seam import Node, import_message
from nh_kinematics.ros_interface import encode_state, layout
from nh_kinematics.ros_messages import RejectLog, fill_joint_state, fill_odometry, set_stamp
from nh_node_tools.core_choice import chosen_core
from nh_node_tools.node_tools import (
    EXIT_RUNTIME_FAILURE,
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

from nh_kinematics import make_system
from nh_plant.compiled_core import CompiledPlant
from nh_plant.disturbance import PeriodicGaussianDisturbance
from nh_plant.dynamics import make_plant
from nh_plant.errors import PlantInputError

JointState = import_message("sensor_msgs/msg/JointState")
Odometry = import_message("nav_msgs/msg/Odometry")
Float64MultiArray = import_message("std_msgs/msg/Float64MultiArray")
Clock = import_message("rosgraph_msgs/msg/Clock")


class BoundedSamples:
    """Keeps every sample up to ``cap``, then a uniform reservoir of ``cap`` (seeded).

    Percentiles of a long run stay representative while memory stays bounded
    (8 bytes a sample: 160 kB at the default cap, reached after 40 s at 500 Hz).
    """

    def __init__(self, cap: int = 20_000, seed: int = 0) -> None:
        self.cap = cap
        self.count = 0
        self.values = array("d")
        self._rng = random.Random(seed)

    def add(self, value: float) -> None:
        self.count += 1
        if len(self.values) < self.cap:
            self.values.append(value)
            return
        j = self._rng.randrange(self.count)
        if j < self.cap:
            self.values[j] = value

    def array(self) -> np.ndarray:
        return np.frombuffer(self.values, dtype=float).copy()


def _percentiles_ms(values) -> dict[str, float]:
    a = np.asarray(values, dtype=float) * 1e3
    return {"p50": float(np.percentile(a, 50)), "p99": float(np.percentile(a, 99)),
            "max": float(a.max())}


# The kinematic parameter of nh_kinematics that each true dynamic parameter set implies.
def _kinematic_params(system: str, dyn: dict[str, float]) -> dict[str, float]:
    if system == "two_wheel":
        return {"p1": dyn.get("p1", 1.0), "p2": dyn.get("p2", 1.0)}
    if system == "car":
        return {"l": dyn["l"]}
    if system == "hopping":
        return {"mass_ratio": dyn["m"] / dyn["J"]}
    return {"J": dyn["J"], "m": dyn["m"], "l": dyn["l"]}


class PlantNode(Node):
    """Simulates one system and publishes it the way a ros2_control robot would."""

    def __init__(self) -> None:
        super().__init__("plant")
        self.done = False
        self.exit_code = 0
        # Names, defaults and checks: plant_parameters.yaml (nh_node_tools.schema).
        p = declare_from_schema(self, "plant")
        system = p["system"]
        self.mode = p["mode"]
        apply_scheduling(self, p)
        self.dt = p["dt"]
        self.dt_ns = int(round(self.dt * 1e9))
        self.substeps = p["substeps"]
        self.t_final = p["t_final"]
        self.command_timeout = p["command_timeout"]
        self.lockstep_timeout = p["lockstep_timeout"]
        self.effort_limit = p["effort_limit"]
        self.clip_out_of_limit = p["command_limit_policy"] == "clip"
        self.expected_subscribers = p["expected_subscribers"]
        self.expected_clock_subscribers = p["expected_clock_subscribers"]
        self.startup_delay = p["startup_delay"]
        self.summary_file = p["summary_file"]
        bias, std, seed = p["disturbance_bias"], p["disturbance_std"], p["seed"]
        self.drop_probability = p["drop_probability"]
        drop_seed = p["drop_seed"]
        self.stats_window = p["stats_window"]

        dyn = group(p, "dynamics")
        try:
            self.plant = make_plant(system, params=dyn, effort_limit=self.effort_limit)
        except ValueError as exc:
            raise ParameterError(f"parameters 'dynamics.*': {exc}") from None
        # what steps the plant: the Python core or its compiled twin (parameter core)
        self.core_name = p["core"]
        self.core = chosen_core(self, p, self.plant, CompiledPlant)
        # The plant publishes with its TRUE kinematics (what sensors would see).
        self.system = make_system(system, **_kinematic_params(system, dyn))
        x0 = p["initial_state"]
        self.x = np.array(x0, dtype=float)
        self.x0 = self.x.copy()
        try:
            self.system.check_state(self.x)
        except ValueError as exc:
            raise ParameterError(f"parameter 'initial_state': {exc}") from None
        self.v = np.zeros(self.system.r)
        self.wheel_angles = np.zeros(2)
        self._joint_rates = self.system.joint_rates(self.x, self.v)  # B^T v
        self._js, self._odom, self._clock_msg = JointState(), Odometry(), Clock()
        self.disturbance = None
        if bias or std:
            self.disturbance = PeriodicGaussianDisturbance(bias, std, period=self.dt, seed=seed)

        self.layout = layout(self.system)
        qos = qos_profile(p)  # default reliable, volatile, keep-last 100 (ROS default kind)
        self.js_pub = self.create_publisher(JointState, "joint_states", qos)
        self.odom_pub = self.create_publisher(Odometry, "odom", qos)
        self.clock_pub = self.create_publisher(Clock, "/clock", 10) if self.lockstep else None
        commands = self.create_subscription(
            Float64MultiArray, "effort_controller/commands", self.on_command, qos
        )
        self.publisher_watch = PublisherWatch(self, [commands], p)
        self.refused_steps = 0  # realtime steps at zero effort: extra command publishers
        self.out_of_limit_commands = 0

        self.k = 0  # index of the last published state
        self.states_published = 0
        self.clocks_published = 0  # lockstep: steps with a /clock listener
        self.applied = np.zeros(self.system.p)
        self.command: np.ndarray | None = None  # latest valid command
        self.command_wall = -math.inf
        self.commands_received = 0
        self.rejected_commands = 0
        self.rejected_by: Counter[str] = Counter()
        self.reject_log = RejectLog(self.get_logger().warn)
        self.late_commands = 0
        self.missed_deadlines = 0  # periods
        # ticks that found periods missed, and the most in one: many single misses are a
        # loop too slow for its period; a few long runs are the machine stalling
        self.missed_deadline_events = 0
        self.longest_missed_periods = 0
        self.timeouts = 0
        # realtime: the longest wall time between two valid commands (a stalled
        # controller, however long; command_timeouts counts such events, not their length)
        self.longest_command_gap = 0.0
        self.zero_effort_steps = 0  # realtime steps integrated with zero effort (timeout)
        self.max_applied_effort = 0.0
        self._in_timeout = False
        self.started = False
        self._ready_since: float | None = None
        self._waiting_logged = False
        self._created = time.monotonic()
        self._state_wall = 0.0  # wall time the latest state was published
        self._answered = True
        self._drop_rng = random.Random(drop_seed)
        self.states_dropped = 0  # injected drops (drop_probability)
        self.latencies = BoundedSamples(seed=seed)
        self.periods = BoundedSamples(seed=seed + 1)
        self._period_sum = 0.0
        self._last_tick: float | None = None
        self.windows: list[dict] = []
        self._window: dict = {}
        self._window_lat = array("d")
        self.wall_start = 0.0
        self.cpu_start = time.process_time()
        self.active_cpu = ActiveCpu()
        self._stall_reported = False
        # Wall-clock timers: the plant owns time, it never follows /clock.
        self.create_timer(0.02, self.supervise)
        self.step_timer = None
        self.get_logger().info(
            f"plant: {system} in {self.mode} mode, x0={self.x.tolist()}, dt={self.dt}, "
            f"t_final={self.t_final}, effort order {list(self.layout.effort_joints)}"
        )

    @property
    def lockstep(self) -> bool:
        return self.mode == "lockstep"

    # ------------------------------------------------------------------ start
    def supervise(self) -> None:
        """Start once the graph is connected; in lockstep, watch for a stalled command."""
        now = time.monotonic()
        if not self.started:
            connected = (self.js_pub.get_subscription_count() >= self.expected_subscribers
                         and self.odom_pub.get_subscription_count() >= self.expected_subscribers
                         and (self.expected_subscribers == 0
                              or self.count_publishers("effort_controller/commands") >= 1)
                         # a recorder's /clock reader may match after its state readers
                         and (self.clock_pub is None or self.clock_pub.get_subscription_count()
                              >= self.expected_clock_subscribers))
            if not connected:
                self._ready_since = None
                if not self._waiting_logged and now - self._created > 5.0:
                    self._waiting_logged = True
                    clock = (f", {self.clock_pub.get_subscription_count()} of "
                             f"{self.expected_clock_subscribers} /clock subscribers"
                             if self.clock_pub is not None and self.expected_clock_subscribers
                             else "")
                    self.get_logger().warn(
                        f"waiting for the graph: {self.js_pub.get_subscription_count()} of "
                        f"{self.expected_subscribers} state subscribers, "
                        f"{self.count_publishers('effort_controller/commands')} command "
                        f"publishers{clock} (check that all nodes use the same "
                        "qos_reliability and ROS_DOMAIN_ID)")
                return
            if self._ready_since is None:
                self._ready_since = now
            if now - self._ready_since < self.startup_delay:
                return
            self.started = True
            self.wall_start = now
            self._open_window(now)
            self.cpu_start = time.process_time()
            self.active_cpu.mark()
            self.get_logger().info("plant: graph connected, starting")
            self.publish_state()
            if not self.lockstep:
                self.step_timer = self.create_timer(self.dt, self.realtime_tick)
                # The plant's period grid is the timer's: a grid started before the log
                # line and the first publish would sit up to a period ahead of the
                # timer's wake-ups, and any jitter then reads as a missed deadline.
                until_ns = self.step_timer.time_until_next_call() or 0
                self.wall_start = time.monotonic() + until_ns * 1e-9 - self.dt
            return
        if now - self._window["wall"] >= self.stats_window:
            self._close_window(now)
        if self.lockstep and self.publisher_watch.refusing:
            self.get_logger().error(
                f"lockstep: more publishers on the command topic than expected_publishers "
                f"({self.publisher_watch.expected}) and extra_publisher_policy refuse: stopping "
                f"at step {self.k}")
            self.exit_code = EXIT_RUNTIME_FAILURE
            self.done = True
            return
        if self.lockstep and not self._answered and now - self._state_wall > self.lockstep_timeout:
            self.get_logger().error(
                f"lockstep: no effort command for step {self.k} (t={self.k * self.dt:.3f} s) "
                f"within {self.lockstep_timeout} s: a message was lost or a node stopped"
                + (f" ({self.states_dropped} state messages dropped by drop_probability)"
                   if self.states_dropped else "")
            )
            self.exit_code = EXIT_RUNTIME_FAILURE
            self.done = True

    # --------------------------------------------------------------- commands
    def _valid_command(self, msg: Float64MultiArray) -> np.ndarray | None:
        data = msg.data
        if len(data) != self.system.p:
            reason = "command_length"
            detail = (f"effort command has {len(data)} entries, expected {self.system.p} "
                      f"{list(self.layout.effort_joints)}")
        elif not all(map(math.isfinite, data)):
            reason = "non_finite"
            detail = f"effort command {list(data)} is not finite"
        elif max(map(abs, data)) <= self.effort_limit:  # (p >= 1 entries: checked above)
            return np.array(data, dtype=float)
        else:
            self.out_of_limit_commands += 1
            if self.clip_out_of_limit:
                self.get_logger().warn(
                    f"effort command {list(data)} beyond effort_limit +-{self.effort_limit:g}: "
                    f"clipped (command_limit_policy clip; out-of-limit command "
                    f"{self.out_of_limit_commands})", throttle_duration_sec=1.0)
                return np.array(data, dtype=float)  # advance() clips it
            reason = "out_of_limit"
            detail = (f"effort command {list(data)} is beyond effort_limit "
                      f"+-{self.effort_limit:g} (command_limit_policy reject)")
        self.rejected_commands += 1
        self.rejected_by[reason] += 1
        self.reject_log(reason, f"{detail}; not applied")
        return None

    def on_command(self, msg: Float64MultiArray) -> None:
        now = time.monotonic()
        data = self._valid_command(msg)
        self.commands_received += 1
        if data is None:
            # Never applied, and in lockstep not an answer: the step waits for a
            # valid command (or the lockstep timeout reports the loss).
            return
        if self.started and self._answered is False:
            self._add_latency(now - self._state_wall)
        if self.lockstep:
            if not self.started or self._answered or self.publisher_watch.refusing:
                return  # not an answer to a published state (e.g. a stale duplicate)
            self._answered = True
            self.advance(data)
            if not self.done:
                self.publish_state()
            return
        self._answered = True
        if self.command is not None:
            self.longest_command_gap = max(self.longest_command_gap, now - self.command_wall)
        self.command = data
        self.command_wall = now

    # -------------------------------------------------------------- statistics
    def _add_latency(self, seconds: float) -> None:
        self.latencies.add(seconds)
        self._window_lat.append(seconds)

    def _counters(self) -> dict:
        return {"steps": self.k, "late_commands": self.late_commands,
                "missed_deadlines": self.missed_deadlines,
                "missed_deadline_events": self.missed_deadline_events,
                "command_timeouts": self.timeouts,
                "rejected_commands": self.rejected_commands,
                "states_dropped": self.states_dropped, "decode_errors": decode_errors(self)}

    def _open_window(self, now: float) -> None:
        self._window = {"wall": now, **self._counters()}
        self._window_lat = array("d")

    def _close_window(self, now: float) -> None:
        """One window of statistics (counters as differences), logged and kept."""
        start = self._window
        counts = self._counters()
        entry = {"t_wall": now - self.wall_start, "duration_s": now - start["wall"]}
        entry.update({k: counts[k] - start[k] for k in counts})
        if len(self._window_lat):
            entry["latency_ms"] = _percentiles_ms(np.frombuffer(self._window_lat, dtype=float))
        self.windows.append(entry)
        lat = entry.get("latency_ms", {})
        self.get_logger().info(
            f"window {len(self.windows)}: {entry['steps']} steps, latency p50 "
            f"{lat.get('p50', float('nan')):.3f} ms p99 {lat.get('p99', float('nan')):.3f} ms, "
            f"{entry['late_commands']} late, {entry['missed_deadlines']} missed deadlines "
            f"({entry['missed_deadline_events']} events), "
            f"{entry['command_timeouts']} timeouts"
        )
        self._open_window(now)

    # ---------------------------------------------------------------- stepping
    def realtime_tick(self) -> None:
        """Advance to wall-clock time: one step per elapsed period (catching up if late).

        Like hardware, simulated time keeps pace with the wall clock: if the
        process was descheduled, the missed periods are integrated (with the
        held command) and counted as missed deadlines.
        """
        now = time.monotonic()
        # Half a period of slack: a timer firing a little early still steps.
        due = int((now - self.wall_start) / self.dt + 0.5)
        if due <= self.k:
            return
        if self._last_tick is not None:
            self.periods.add(now - self._last_tick)
            self._period_sum += now - self._last_tick
        self._last_tick = now
        if due > self.k + 1:
            skipped = due - self.k - 1
            self.missed_deadlines += skipped
            self.missed_deadline_events += 1
            self.longest_missed_periods = max(self.longest_missed_periods, skipped)
        if not self._answered:
            self.late_commands += 1
        # A late tick (this process was descheduled) measures the command's age
        # from when the tick was due: the answers may be queued behind this timer.
        lateness = max(0.0, (due - self.k - 1) * self.dt)
        fresh = (self.command is not None
                 and now - self.command_wall <= self.command_timeout + lateness)
        if not fresh and not self._in_timeout and self.command is not None:
            self.timeouts += 1
            self.get_logger().warn(
                f"no effort command for {self.command_timeout} s: applying zero effort "
                f"(timeout {self.timeouts})"
            )
        if fresh and self._in_timeout and self.command is not None:
            self.get_logger().info("effort commands resumed")
        self._in_timeout = not fresh
        refusing = self.publisher_watch.refusing
        effort = self.command if fresh and not refusing else np.zeros(self.system.p)
        if not fresh or refusing:
            self.zero_effort_steps += due - self.k
        if refusing:
            self.refused_steps += due - self.k
        while self.k < due and not self.done:
            self.advance(effort)
        if not self.done:
            self.publish_state()

    def advance(self, effort: np.ndarray) -> None:
        """Integrate one period with the effort held; stop at t_final."""
        d = self.disturbance.value(self.k) if self.disturbance is not None else None
        try:
            # The plant core clips to the effort limits and raises (never returns NaN)
            # if the state leaves its domain.
            x, v = self.core.step(self.x, self.v, effort, dt=self.dt,
                                   substeps=self.substeps, disturbance=d)
        except PlantInputError as exc:
            self.get_logger().error(f"plant step {self.k} failed: {exc}; stopping")
            self.exit_code = EXIT_RUNTIME_FAILURE
            self.done = True
            return
        # Wheel (and drive) joint angles: trapezoid of their velocities B^T v
        # (the previous step's end rate is this step's start rate).
        qdot1 = self.system.joint_rates(x, v)
        self.wheel_angles += 0.5 * self.dt * (self._joint_rates + qdot1)
        self._joint_rates = qdot1
        T = self.core.last_effort
        self.x, self.v, self.applied = x, v, T
        self.max_applied_effort = max(self.max_applied_effort, *map(abs, T.tolist()))
        self.k += 1
        if self.t_final > 0 and self.k * self.dt >= self.t_final - 1e-12:
            self.publish_state()
            self.done = True

    def publish_state(self) -> None:
        # One message object per topic, refilled each step (publish serializes
        # at once): building a fresh Odometry costs more than filling it.
        js, odom = self._js, self._odom
        if self.lockstep:
            stamp = self.k * self.dt_ns
            # /clock goes to whoever listens (a recorder, a sim-time node, ros2 topic):
            # the graph's own loop reads the state stamps, and an unread clock costs
            # each step its encode and write. A listener gets it from the next step on,
            # as a late subscriber always did.
            if self.clock_pub.get_subscription_count():
                set_stamp(self._clock_msg.clock, stamp)
                self.clock_pub.publish(self._clock_msg)
                self.clocks_published += 1
        else:
            stamp = self.get_clock().now().nanoseconds
        state = encode_state(self.system, self.x, self.v, self.wheel_angles, self._joint_rates)
        set_stamp(js.header.stamp, stamp)
        fill_joint_state(js, self.system, state, self.applied)
        set_stamp(odom.header.stamp, stamp)
        fill_odometry(odom, self.system, state)
        self._answered = False
        self.states_published += 1
        self._state_wall = time.monotonic()
        self.active_cpu.mark()  # the steady-state CPU window ends at the last state
        if self.drop_probability > 0.0:  # test-only loss injection, per message
            for pub, msg in ((self.js_pub, js), (self.odom_pub, odom)):
                if self._drop_rng.random() < self.drop_probability:
                    self.states_dropped += 1
                else:
                    pub.publish(msg)
            return
        self.js_pub.publish(js)
        self.odom_pub.publish(odom)

    # ---------------------------------------------------------------- summary
    def summary(self) -> dict:
        wall = time.monotonic() - self.wall_start if self.started else 0.0
        out = {
            "node": "plant",
            "system": self.system.name,
            "mode": self.mode,
            "core": self.core_name,
            "steps": self.k,
            "states_published": self.states_published,
            "clocks_published": self.clocks_published,
            "states_dropped": self.states_dropped,
            "t_sim": self.k * self.dt,
            "x0": self.x0.tolist(),
            "x_final": self.x.tolist(),
            "v_final": self.v.tolist(),
            "goal": self.system.goal.tolist(),
            "commands_received": self.commands_received,
            "rejected_commands": self.rejected_commands,
            "rejected": dict(self.rejected_by),
            "out_of_limit_commands": self.out_of_limit_commands,
            "command_limit_policy": "clip" if self.clip_out_of_limit else "reject",
            "refused_steps": self.refused_steps,
            **self.publisher_watch.summary(),
            "decode_errors": decode_errors(self),
            "late_commands": self.late_commands,
            "command_timeouts": self.timeouts,
            "zero_effort_steps": self.zero_effort_steps,
            "max_applied_effort": self.max_applied_effort,
            "effort_limit": self.effort_limit,
            "wall_time_s": wall,
            "steps_per_s": self.k / wall if wall > 0 else 0.0,
            "real_time_factor": self.k * self.dt / wall if wall > 0 else 0.0,
            "cpu_s": time.process_time() - self.cpu_start,
            "exit_code": self.exit_code,
            **process_stats(self.active_cpu),
        }
        if self.latencies.count:
            out["latency_ms"] = _percentiles_ms(self.latencies.array())
        if self.periods.count > 1:
            periods = self.periods.array()
            jitter = np.abs(periods - self.dt) * 1e3
            out["period_ms"] = {"mean": self._period_sum / self.periods.count * 1e3,
                                "jitter_p99": float(np.percentile(jitter, 99))}
        if not self.lockstep:
            out["missed_deadlines"] = self.missed_deadlines
            out["missed_deadline_fraction"] = self.missed_deadlines / max(self.k, 1)
            out["missed_deadline_events"] = self.missed_deadline_events
            out["longest_missed_periods"] = self.longest_missed_periods
            out["longest_command_gap_ms"] = self.longest_command_gap * 1e3
        out["windows"] = list(self.windows)
        return out

    def on_shutdown(self) -> None:
        if self.started and time.monotonic() - self._window["wall"] > 0.5 * self.stats_window:
            self._close_window(time.monotonic())  # a last, partial window if it is substantial
        summary = self.summary()
        write_node_summary(self, self.summary_file, summary)
        self.get_logger().info(
            f"plant: stopped after {summary['steps']} steps (t={summary['t_sim']:.3f} s), "
            f"x={np.round(self.x, 6).tolist()}"
        )


def main(args: list[str] | None = None) -> None:
    raise SystemExit(run_node(PlantNode, "plant", args))


if __name__ == "__main__":
    main()
