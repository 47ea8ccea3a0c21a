"""Helpers for the reliability tests: nodes in this process, a fake robot, process graphs.

In-process tests build the real node classes (PlantNode, StabilizerNode,
TrackerNode) in this process with ``-p node:name:=value`` arguments and spin
them together with a :class:`FakeRobot` that stands in for the hardware (or
for the other nodes) and records what the nodes publish. Process tests start
the real executables as the graph runner does.
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import subprocess
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from nh_bringup.graph_config import CONFIG_DIR, NODES, GraphRun
from nh_bringup.graph_processes import Child, stop_children
from nh_dds_runtime.seam import Node, QoSProfile, ReliabilityPolicy, import_message, rclpy
from nh_kinematics.ros_interface import encode_state
from nh_kinematics.ros_messages import fill_joint_state, fill_odometry, set_stamp, stamp_ns

from nh_kinematics import make_system

JointState = import_message("sensor_msgs/msg/JointState")
Odometry = import_message("nav_msgs/msg/Odometry")
Float64MultiArray = import_message("std_msgs/msg/Float64MultiArray")
ReducedVelocityStamped = import_message("nh_msgs/msg/ReducedVelocityStamped")
TrackerDiagnostics = import_message("nh_msgs/msg/TrackerDiagnostics")

MODULES = dict(NODES)


def ros_args(params: Iterable[str]) -> list[str]:
    args = ["nh_test", "--ros-args"]
    for p in params:
        args += ["-p", p]
    return args


class InProcess:
    """rclpy initialised on the test's domain with parameters; one executor for all nodes."""

    def __init__(self, domain_id: int, params: Iterable[str] = ()) -> None:
        rclpy.init(args=ros_args(params), domain_id=domain_id)
        self.executor = rclpy.executors.SingleThreadedExecutor()
        self.nodes: list[Any] = []

    def add(self, node: Any) -> Any:
        self.executor.add_node(node)
        self.nodes.append(node)
        return node

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.005)

    def spin_until(self, predicate: Callable[[], Any], timeout: float = 10.0) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.005)
        return bool(predicate())

    def close(self) -> None:
        self.executor.shutdown()
        for node in self.nodes:
            node.destroy_node()
        rclpy.try_shutdown()

    def __enter__(self) -> InProcess:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


@dataclass
class Received:
    wall: float
    msg: Any


class FakeRobot(Node):
    """Publishes states (and v_d) like a robot/stabilizer; records what the nodes publish."""

    def __init__(self, system: str, name: str = "fake_robot", publish: bool = True,
                 reliability: str = "reliable",
                 listen: tuple[str, ...] = ("v_d", "commands", "diagnostics", "states")) -> None:
        super().__init__(name)
        self.system = make_system(system)
        policy = (ReliabilityPolicy.RELIABLE if reliability == "reliable"
                  else ReliabilityPolicy.BEST_EFFORT)
        qos = QoSProfile(depth=1000, reliability=policy)
        if publish:
            self.js_pub = self.create_publisher(JointState, "/joint_states", qos)
            self.odom_pub = self.create_publisher(Odometry, "/odom", qos)
            self.vd_pub = self.create_publisher(ReducedVelocityStamped, "/desired_velocity", qos)
            self.cmd_pub = self.create_publisher(Float64MultiArray,
                                                 "/effort_controller/commands", qos)
        self.v_d: list[Received] = []
        self.commands: list[Received] = []
        self.diagnostics: list[Received] = []
        self.states: list[Received] = []
        topics = {"v_d": (ReducedVelocityStamped, "/desired_velocity", self.v_d),
                  "commands": (Float64MultiArray, "/effort_controller/commands", self.commands),
                  "diagnostics": (TrackerDiagnostics, "/adaptive_tracker/diagnostics",
                                  self.diagnostics),
                  "states": (JointState, "/joint_states", self.states)}
        for key in listen:
            cls, topic, store = topics[key]
            self.create_subscription(
                cls, topic, lambda m, store=store: store.append(Received(time.time(), m)), qos)

    # ------------------------------------------------------------ messages
    def state_msgs(self, x: Iterable[float], v: Iterable[float] | None = None,
                   stamp: int | None = None) -> tuple[Any, Any]:
        x = np.asarray(list(x), dtype=float)
        v = np.zeros(self.system.r) if v is None else np.asarray(list(v), dtype=float)
        stamp = time.time_ns() if stamp is None else stamp
        state = encode_state(self.system, x, v)
        js, od = JointState(), Odometry()
        set_stamp(js.header.stamp, stamp)
        set_stamp(od.header.stamp, stamp)
        fill_joint_state(js, self.system, state, np.zeros(self.system.p))
        fill_odometry(od, self.system, state)
        return js, od

    def send_state(self, x: Iterable[float], v: Iterable[float] | None = None,
                   stamp: int | None = None) -> int:
        js, od = self.state_msgs(x, v, stamp)
        self.js_pub.publish(js)
        self.odom_pub.publish(od)
        return stamp_ns(js.header.stamp)

    def vd_msg(self, v_d: Iterable[float], stamp: int, vdot_d: Iterable[float] | None = None,
               system: str | None = None, frame: str = "base_link") -> Any:
        out = ReducedVelocityStamped()
        set_stamp(out.header.stamp, stamp)
        out.header.frame_id = frame
        out.system = system or self.system.name
        out.law = "test"
        out.v_d = [float(a) for a in v_d]
        out.vdot_d = [0.0] * len(out.v_d) if vdot_d is None else [float(a) for a in vdot_d]
        out.rho = 1.0
        return out

    def send_vd(self, v_d: Iterable[float], stamp: int, **kw: Any) -> None:
        self.vd_pub.publish(self.vd_msg(v_d, stamp, **kw))

    def v_d_for(self, stamp: int) -> list[Any]:
        return [r.msg for r in self.v_d if stamp_ns(r.msg.header.stamp) == stamp]


# ------------------------------------------------------------------ processes
@dataclass
class ProcessGraph:
    """The three nodes as processes (started one by one, killable, restartable)."""

    system: str
    run_dir: Path
    domain_id: int
    overrides: list[str] = field(default_factory=list)
    env_extra: dict[str, str] = field(default_factory=dict)
    prefix: dict[str, list[str]] = field(default_factory=dict)  # e.g. ip netns exec
    children: dict[str, Child] = field(default_factory=dict)
    retired: list[Child] = field(default_factory=list)
    generation: dict[str, int] = field(default_factory=dict)

    def run(self) -> GraphRun:
        return shipped_graph_run(self.system, self.run_dir, self.domain_id,
                                 [f"system:={self.system}", *self.overrides])

    def env(self) -> dict[str, str]:
        env = dict(os.environ)
        env.update({"ROS_DOMAIN_ID": str(self.domain_id), "NH_ROS_BACKEND": "dds",
                    "PYTHONUNBUFFERED": "1", **self.env_extra})
        return env

    def start(self, name: str, extra: list[str] | None = None) -> Child:
        gen = self.generation.get(name, 0) + 1
        self.generation[name] = gen
        run = self.run()
        # The graph's start condition first: ``extra`` may override it (a plant alone).
        args = (["-p", "plant:expected_subscribers:=2"] if name == "plant" else []) + list(
            extra or [])
        child = _start(run, name, MODULES[name], self.env(), args, gen,
                       self.prefix.get(name, []))
        self.children[name] = child
        return child

    def start_all(self, extra: dict[str, list[str]] | None = None) -> None:
        for name in MODULES:
            self.start(name, (extra or {}).get(name))

    def kill(self, name: str) -> None:
        child = self.children.pop(name)
        child.proc.send_signal(signal.SIGKILL)
        child.proc.wait(timeout=10)
        child.exit_code = child.proc.returncode
        self.retired.append(child)

    def alive(self) -> dict[str, bool]:
        return {n: c.proc.poll() is None for n, c in self.children.items()}

    def stop(self) -> None:
        stop_children(list(self.children.values()), grace=10.0)

    def summary(self, name: str, wait: float = 15.0) -> dict:
        """The node's summary once it is complete: the nodes write it atomically (temp +
        rename) at shutdown, so this waits (up to ``wait`` s, while the process runs) for
        the file instead of racing the writer; {} if there is none."""
        from nh_node_tools.files import read_summary

        child = self.children[name]
        path = child.summary_paths[name]
        return read_summary(path, wait, lambda: child.proc.poll() is None) or {}

    def summary_of(self, name: str, *keys: str) -> dict:
        """:meth:`summary`, asserting that it has ``keys``; a failure says what the summary
        held, the exit code and the end of the node's log."""
        got = self.summary(name)
        missing = [k for k in keys if k not in got]
        assert not missing, (
            f"{name} summary lacks {missing} (exit code {self.children[name].proc.poll()}): "
            f"{got or 'no summary file'}\n--- end of {name}'s log ---\n{self.log(name)[-1500:]}")
        return got

    def log(self, name: str) -> str:
        return "\n".join(c.log_path.read_text(errors="replace")
                         for c in [*self.retired, self.children.get(name)]
                         if c is not None and c.name == name and c.log_path.exists())


def shipped_graph_run(system: str, run_dir: Path, domain_id: int, overrides: list[str], *,
                      timeout: float = 0.0) -> GraphRun:
    """A quiet, unrecorded graph run of ``system`` with its shipped parameter file."""
    return GraphRun(system=system, run_dir=run_dir, params_file=CONFIG_DIR / f"{system}.yaml",
                    overrides=overrides, record=False, quiet=True, timeout=timeout,
                    domain_id=domain_id)


@contextlib.contextmanager
def monitored_graph(tmp_path: Path, domain_id: int, overrides: Iterable[str] = ()
                    ) -> Iterator[tuple[ProcessGraph, InProcess, FakeRobot]]:
    """The realtime two_wheel graph as processes, started and publishing, with a monitor
    in this process listening to v_d, diagnostics and states: yields (graph, in-process
    executor, monitor); the graph is stopped when the block ends."""
    graph = ProcessGraph("two_wheel", tmp_path, domain_id,
                         overrides=["mode:=realtime", "t_final:=0.0", *overrides])
    with InProcess(domain_id) as g:
        mon = g.add(FakeRobot("two_wheel", name="monitor", publish=False,
                              listen=("v_d", "diagnostics", "states")))
        graph.start_all()
        try:
            assert g.spin_until(lambda: len(mon.states) > 100, 40), "graph did not start"
            yield graph, g, mon
        finally:
            graph.stop()
        g.spin_for(0.2)


def _start(run: GraphRun, name: str, module: str, env: dict[str, str], extra: list[str],
           gen: int, prefix: list[str]) -> Child:
    """Start one node as the graph runner does, with a per-generation log/summary
    (``plant.log``, then ``plant.2.log`` after a restart) and an optional command prefix."""
    import sys

    from nh_bringup.graph_processes import _die_with_parent

    tag = name if gen == 1 else f"{name}.{gen}"
    log_path = run.run_dir / f"{tag}.log"
    summary = run.run_dir / f"{tag}.summary.json"
    cmd = [*prefix, sys.executable, "-u", "-m", module, *run.node_args(name, summary), *extra]
    log = open(log_path, "w")  # noqa: SIM115
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                            preexec_fn=_die_with_parent)
    return Child(name, proc, log_path, {name: summary})


MARK = "\x01\x01"


def bad_utf8(msg: Any) -> bytes:
    """A structurally valid XCDR1 sample of ``msg`` whose string ``MARK`` is invalid UTF-8.

    Cyclone DDS itself drops samples that are not valid CDR for the type (on
    write and on receive); what reaches the runtime's decoder is valid CDR
    with bad contents, such as this.
    """
    data = msg.serialize()
    assert MARK.encode() in data
    data = data.replace(MARK.encode(), b"\xff\xfe")
    return data + b"\0" * ((-len(data)) % 4)


def garbage_joint_state() -> bytes:
    js = JointState(name=["a", "b"], position=[1.0, 2.0], velocity=[0.0, 0.0])
    js.header.frame_id = MARK
    return bad_utf8(js)


def garbage_command() -> bytes:
    MultiArrayDimension = import_message("std_msgs/msg/MultiArrayDimension")
    msg = Float64MultiArray(data=[1.0, 2.0])
    msg.layout.dim = [MultiArrayDimension(label=MARK, size=2, stride=2)]
    return bad_utf8(msg)


def finite_and_within(values: Iterable[Iterable[float]], limit: float) -> bool:
    arr = [list(v) for v in values]
    return all(math.isfinite(a) and abs(a) <= limit + 1e-9 for v in arr for a in v)
