"""Node-graph benchmarks: lockstep throughput, real-time latency/jitter, CPU per node.

Figures, not pass/fail tests (the machine is shared and noisy). Three runs:

- ``relay``: the transport's limit. Three processes pass one JointState
  around a ring (A -> B -> C -> A) as fast as possible, through the same
  runtime API and QoS as the nodes: the lockstep graph also needs three
  hops per step (plant -> stabilizer -> tracker -> plant).
- ``lockstep``: the real graph (plant, stabilizer, tracker; no recorder),
  steps per second and CPU per node.
- ``realtime``: the graph on the wall clock at 500 Hz: state -> command
  latency p50/p99, plant period jitter p99, missed deadlines, late
  commands and CPU per node.
- ``live view``: the realtime graph with ``--live`` and one Foxglove WebSocket
  viewer on every topic: the bridge's CPU (``benchmarks/live_view_bench.py``).

Plus what the machine itself allows, measured in the same run (the figures
above are only meaningful next to it):

- ``machine``: a bare Python loop sleeping to 500 Hz deadlines, counted
  exactly as the plant counts missed deadlines, with its CPU per wake-up;
  and a busy loop that records every gap over 1 ms (the virtual CPU was
  not running: no program can meet a deadline then).
- ``relay`` with the graph's own topics, types and QoS (``RELAYS["graph"]``: what
  the messages of a lockstep step cost without the nodes' code), and once more the
  ring with all three processes on one CPU (wake-ups
  without cross-CPU interrupts), and a node with only a 100 Hz timer
  (the issue's yardstick: stock rclpy needs about 16% of a core for it).

Usage: ``./nh python benchmarks/graph_bench.py [--seconds 20] [--json FILE]``; ``./nh bench
--only graph`` runs it into ``results/graph.md``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from unittest import mock

import targets
from nh_bringup.graph_config import CONFIG_DIR, NODES, GraphRun
from nh_bringup.graph_supervisor import run_graph
from nh_compiled.module_cache import numba_installed

#: Relay topologies, role -> (topics it waits for, topics it then publishes). A role
#: publishes once it holds one new sample of every topic it waits for; the first role
#: starts the loop and counts it. ``ring``: one message per hop, three hops (the
#: transport's limit for three hops). ``graph``: the lockstep graph's own topics, types
#: and QoS, without the nodes' code: six deliveries and four writes per step, as the
#: plant (joint_states, odom), the stabilizer and the tracker (command) make them in the
#: bench's unrecorded runs (the plant's /clock and the tracker's diagnostics go only to
#: a listener, and there is none).
RELAYS: dict[str, dict[str, tuple[tuple[str, ...], tuple[str, ...]]]] = {
    "ring": {"relay_a": (("/ring0",), ("/ring1",)),
             "relay_b": (("/ring1",), ("/ring2",)),
             "relay_c": (("/ring2",), ("/ring0",))},
    "graph": {"plant": (("/effort_controller/commands",), ("/joint_states", "/odom")),
              "kinematic_stabilizer": (("/joint_states", "/odom"), ("/desired_velocity",)),
              "adaptive_tracker": (("/joint_states", "/odom", "/desired_velocity"),
                                   ("/effort_controller/commands",))},
}
_RELAY_TYPES = {"/ring0": "sensor_msgs/msg/JointState", "/ring1": "sensor_msgs/msg/JointState",
                "/ring2": "sensor_msgs/msg/JointState",
                "/joint_states": "sensor_msgs/msg/JointState", "/odom": "nav_msgs/msg/Odometry",
                "/desired_velocity": "nh_msgs/msg/ReducedVelocityStamped",
                "/effort_controller/commands": "std_msgs/msg/Float64MultiArray"}


def _relay_topology(role: str) -> dict[str, tuple[tuple[str, ...], tuple[str, ...]]]:
    return next(t for t in RELAYS.values() if role in t)


def _relay_role(role: str, loops: int) -> None:
    """One process of a relay (run as ``python benchmarks/graph_bench.py --relay ROLE``)."""
    from nh_dds_runtime.seam import (
        ExternalShutdownException,
        Node,
        QoSProfile,
        import_message,
        rclpy,
    )
    from nh_node_tools.node_tools import single_threaded_executor

    topology = _relay_topology(role)
    inputs, outputs = topology[role]
    driver = role == next(iter(topology))
    rclpy.init(args=[])
    node = Node(role)
    executor = single_threaded_executor()  # the nodes' own (on rclpy: the lean one)
    executor.add_node(node)
    qos = QoSProfile(depth=100)  # the nodes' default (reliable, keep-last 100)
    messages = {}
    for topic in outputs:
        msg = import_message(_RELAY_TYPES[topic])()
        if hasattr(msg, "position"):  # a JointState the size of the robots' (two joints)
            msg.name = ["a", "b"]
            msg.position, msg.velocity, msg.effort = [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]
        messages[topic] = msg
    pubs = [(node.create_publisher(type(msg), topic, qos), msg)
            for topic, msg in messages.items()]
    state = {"n": 0, "t0": 0.0, "done": False}
    held: set[str] = set()

    def publish_all() -> None:
        for pub, msg in pubs:
            pub.publish(msg)

    def on_msg(topic: str) -> None:
        held.add(topic)
        if len(held) < len(inputs):
            return
        held.clear()
        if driver:
            state["n"] += 1
            if state["n"] >= loops:
                state["done"] = True
                return
        publish_all()

    for topic in inputs:
        node.create_subscription(import_message(_RELAY_TYPES[topic]), topic,
                                 lambda _m, topic=topic: on_msg(topic), qos)
    # wait until each output topic has as many readers as the topology gives it
    readers = {topic: sum(topic in ins for ins, _ in topology.values()) for topic in outputs}
    deadline = time.monotonic() + 20.0
    while (any(pub.get_subscription_count() < readers[pub.topic_name] for pub, _ in pubs)
           and time.monotonic() < deadline):
        executor.spin_once(timeout_sec=0.05)
    if driver:
        time.sleep(1.0)  # let the whole relay match
        state["t0"] = time.perf_counter()
        publish_all()
        while not state["done"]:
            executor.spin_once(timeout_sec=1.0)
        elapsed = time.perf_counter() - state["t0"]
        print(json.dumps({"loops": loops, "seconds": elapsed, "loops_per_s": loops / elapsed}))
    else:
        # Relays run until the benchmark terminates them (rclpy turns SIGTERM into a
        # shutdown of the context, seen here as an exception: the normal end).
        with contextlib.suppress(ExternalShutdownException, KeyboardInterrupt):
            while rclpy.ok():
                executor.spin_once(timeout_sec=0.5)
                if time.monotonic() > deadline + 120:
                    break
    node.destroy_node()
    rclpy.try_shutdown()


def relay_benchmark(loops: int = 5000, domain_id: int = 210,
                    cpus: set[int] | None = None, backend: str = "dds",
                    topology: str = "ring") -> dict:
    """Loops per second of a relay (:data:`RELAYS`; ``ring``: the three-hop lockstep
    transport limit), optionally with all three processes pinned to ``cpus``."""
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain_id), "NH_ROS_BACKEND": backend}
    cmd = [sys.executable, __file__, "--relay"]
    roles = list(RELAYS[topology])

    def pin() -> None:
        if cpus:
            os.sched_setaffinity(0, cpus)

    others = [subprocess.Popen([*cmd, r, str(loops)], env=env, preexec_fn=pin)
              for r in roles[1:]]
    try:
        out = subprocess.run([*cmd, roles[0], str(loops)], env=env, capture_output=True,
                             text=True, timeout=300, preexec_fn=pin)
    finally:
        for p in others:
            p.terminate()
            p.wait(timeout=10)
    return json.loads(out.stdout.strip().splitlines()[-1])


class _Clock:
    """``clock_nanosleep`` to absolute CLOCK_MONOTONIC deadlines (TIMER_ABSTIME), as a
    real-time loop sleeps: no drift from the time the call itself takes. The ctypes
    structure is built once (building one per call cost ~55 us, more than the wake-up
    it was measuring)."""

    def __init__(self) -> None:
        import ctypes

        class Timespec(ctypes.Structure):
            _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]

        self._nanosleep = ctypes.CDLL("libc.so.6", use_errno=True).clock_nanosleep
        self._ts = Timespec()
        self._ref = ctypes.byref(self._ts)

    def sleep_until(self, deadline_ns: int) -> None:
        self._ts.tv_sec, self._ts.tv_nsec = divmod(deadline_ns, 1_000_000_000)
        self._nanosleep(time.CLOCK_MONOTONIC, 1, self._ref, None)  # 1: TIMER_ABSTIME


def _thread_cpu_s() -> float:
    import resource

    ru = resource.getrusage(resource.RUSAGE_THREAD)
    return ru.ru_utime + ru.ru_stime


def sleep_loop(seconds: float = 3.0, hz: float = 500.0, priority: int = 0) -> dict:
    """What any 500 Hz program gets from this machine: a loop sleeping to absolute
    deadlines, its periods counted exactly as the realtime plant counts them (a
    wake-up more than half a period late misses that period), its CPU per wake-up from
    getrusage (user + system: the kernel's share of a wake-up counts). ``priority``
    > 0 runs it in a thread under SCHED_FIFO at that priority, as the nodes'
    ``thread_priority`` does (the figures say ``fifo: False`` where that is refused)."""
    out: dict = {}

    def loop() -> None:
        fifo = False
        if priority:
            with contextlib.suppress(PermissionError, AttributeError, OSError):
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
                fifo = True
        clock = _Clock()
        period_ns = int(1e9 / hz)
        start = time.monotonic_ns()
        cpu0 = _thread_cpu_s()
        k = missed = late = 0
        periods = int(seconds * hz)
        while k < periods:
            deadline = start + (k + 1) * period_ns
            clock.sleep_until(deadline)
            woke = time.monotonic_ns()
            if woke - deadline > 1_000_000:
                late += 1
            due = (woke - start + period_ns // 2) // period_ns
            if due > k + 1:
                missed += due - k - 1
            k = max(k + 1, due)
        out.update({"fifo": fifo, "periods": k, "late_over_1ms": late,
                    "late_fraction": late / max(k, 1), "missed": missed,
                    "missed_fraction": missed / max(k, 1),
                    "cpu_per_wake_us": (_thread_cpu_s() - cpu0) / max(k, 1) * 1e6})

    if priority:
        import threading

        worker = threading.Thread(target=loop, name="sleep_loop_fifo")
        worker.start()
        worker.join()
    else:
        loop()
    return out


def busy_gaps(seconds: float = 3.0) -> dict:
    """A busy loop recording every gap over 1 ms, split by cause: the guest kernel ran
    another task (this thread's involuntary context switches went up across the gap:
    SCHED_FIFO removes those) or nothing of the guest ran (the hypervisor stopped the
    virtual CPU: nothing in the guest can help)."""
    import resource

    preempted = stalled = 0
    longest = 0.0
    t_end = time.monotonic() + seconds
    last = time.monotonic()
    switches = resource.getrusage(resource.RUSAGE_THREAD).ru_nivcsw
    while last < t_end:
        now = time.monotonic()
        if now - last > 1e-3:
            after = resource.getrusage(resource.RUSAGE_THREAD).ru_nivcsw
            if after > switches:
                preempted += 1
            else:
                stalled += 1
            switches = after
            longest = max(longest, now - last)
            now = time.monotonic()
        last = now
    return {"gaps_preempted_per_s": preempted / seconds,
            "gaps_vcpu_stopped_per_s": stalled / seconds,
            "stalls_over_1ms_per_s": (preempted + stalled) / seconds,
            "stall_max_ms": longest * 1e3}


def machine_floor(seconds: float = 3.0, hz: float = 500.0) -> dict:
    """The sleep loop under normal scheduling and the busy loop's gaps (module
    docstring, ``machine``); the bench also runs the sleep loop beside every repeat
    of the graph runs, with and without SCHED_FIFO (:func:`run_all`)."""
    loop = sleep_loop(seconds, hz)
    return {"sleep_loop_periods": loop["periods"],
            "sleep_loop_late_over_1ms": loop["late_over_1ms"],
            "sleep_loop_late_fraction": loop["late_fraction"],
            "sleep_loop_missed_deadlines": loop["missed"],
            "sleep_loop_missed_fraction": loop["missed_fraction"],
            "cpu_per_wake_us": loop["cpu_per_wake_us"], **busy_gaps(seconds)}


def _timer_node(hz: float, seconds: float) -> None:
    """A node with one empty timer (run as ``--timer-node HZ``); prints its CPU use."""
    from nh_dds_runtime.seam import Node, rclpy
    from nh_node_tools.node_tools import single_threaded_executor

    rclpy.init(args=[])
    node = Node("timer_only")
    node.create_timer(1.0 / hz, lambda: None)
    executor = single_threaded_executor()  # the nodes' own (on rclpy: the lean one)
    executor.add_node(node)
    for _ in range(20):  # settle (first wait, discovery traffic)
        executor.spin_once(timeout_sec=0.01)
    cpu0, wall0 = time.process_time(), time.monotonic()
    while time.monotonic() < wall0 + seconds:
        executor.spin_once(timeout_sec=0.1)
    fraction = (time.process_time() - cpu0) / (time.monotonic() - wall0)
    print(json.dumps({"hz": hz, "cpu_fraction": fraction}))
    node.destroy_node()
    rclpy.try_shutdown()


def timer_node_cpu(hz: float = 100.0, seconds: float = 5.0, domain_id: int = 211,
                   backend: str = "dds") -> float:
    """CPU fraction of a node that only runs an empty ``hz`` timer."""
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain_id), "NH_ROS_BACKEND": backend}
    out = subprocess.run([sys.executable, __file__, "--timer-node",
                          str(hz), str(seconds)], env=env, capture_output=True, text=True,
                         timeout=120, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])["cpu_fraction"]


@dataclass(frozen=True)
class GraphConfig:
    """One way to run the graph: backend, process layout, time mode, scheduling."""

    backend: str  # "dds" (this runtime) or "rclpy" (real ROS 2)
    composed: bool  # the three nodes in one process (container) or three processes
    mode: str  # "lockstep" or "realtime"
    priority: int = 0  # thread_priority (SCHED_FIFO) of every node, realtime only
    # rclpy only: "stock" runs the nodes on rclpy's own SingleThreadedExecutor instead of
    # the project's lean one (nh_node_tools.rclpy_executor), the A/B of that choice
    executor: str = ""
    # with composed: only the two controllers share a process, the plant runs alone (the
    # README's layout for a robot: the driver separate, the controllers composed)
    plant_apart: bool = False
    # with composed on the runtime: False sends the container's samples over DDS (the A/B
    # of intra-process delivery, nh_dds_runtime.intra_process)
    intra_process: bool = True
    # the plant's and the stabilizer's core (parameter core): "compiled" runs their
    # one-state paths compiled by numba (nh_*/compiled_core.py)
    core: str = "python"

    @property
    def label(self) -> str:
        layout = ("plant + composed controllers" if self.composed and self.plant_apart
                  else "composed" if self.composed else "3 processes")
        fifo = f", SCHED_FIFO {self.priority}" if self.priority else ""
        stock = ", rclpy's own executor" if self.executor == "stock" else ""
        dds = ", over DDS (no intra-process)" if not self.intra_process else ""
        core = ", core compiled" if self.core == "compiled" else ""
        return f"{self.mode}, {self.backend}, {layout}{fifo}{stock}{dds}{core}"


def graph_benchmark(config: GraphConfig, seconds: float, domain_id: int) -> dict:
    """One graph run (two-wheel robot, no recorder) and the figures of its summary."""
    names = [name for name, _ in NODES]
    overrides = ["system:=two_wheel", f"mode:={config.mode}", f"t_final:={seconds}"]
    if config.priority:
        overrides.append(f"thread_priority:={config.priority}")
    if config.core != "python":
        overrides += [f"plant:core:={config.core}", f"kinematic_stabilizer:core:={config.core}"]
    with tempfile.TemporaryDirectory() as tmp:
        run = GraphRun(system="two_wheel", run_dir=Path(tmp), params_file=CONFIG_DIR /
                       "two_wheel.yaml", overrides=overrides, record=False, quiet=True,
                       timeout=600.0, domain_id=domain_id,
                       backends=dict.fromkeys(names, config.backend),
                       compose=[[n for n in names if n != "plant"] if config.plant_apart
                                else names]
                       if config.composed else [], intra_process=config.intra_process)
        with mock.patch.dict(os.environ):  # the runner's children inherit it; restored after
            os.environ.pop("NH_RCLPY_EXECUTOR", None)
            if config.executor:
                os.environ["NH_RCLPY_EXECUTOR"] = config.executor
            code, summary = run_graph(run)
    plant = summary["nodes"]["plant"]
    # Steady state: from each node's first step to its last, without start-up (imports,
    # discovery) or the idle tail after the run.
    # Composed nodes share one process: its CPU is counted once.
    cpu: dict[str, float] = {}
    for name, node in summary["nodes"].items():
        process = node.get("process", name)
        cpu[process] = round(node.get("active_cpu_fraction") or node.get("cpu_fraction", 0.0), 4)
    steps = max(plant.get("steps", 0), 1)
    out = {"config": config.label, "exit_code": code, "steps": plant.get("steps"),
           "wall_s": plant.get("wall_time_s"), "steps_per_s": plant.get("steps_per_s"),
           "real_time_factor": plant.get("real_time_factor"),
           "cpu_fraction_per_process": cpu, "cpu_fraction_total": round(sum(cpu.values()), 4),
           "samples_in_process": {name: node.get("samples_in_process")
                                  for name, node in summary["nodes"].items()}}
    if config.mode == "realtime":
        out.update({
            "latency_ms": plant.get("latency_ms"),
            "period_ms": plant.get("period_ms"),
            "missed_deadlines": plant.get("missed_deadlines"),
            "missed_deadline_fraction": plant.get("missed_deadline_fraction"),
            "late_commands": plant.get("late_commands"),
            "late_command_fraction": plant.get("late_commands", 0) / steps,
        })
    return out


def rclpy_available() -> str:
    """"" when real rclpy can be used (a sourced or installable Jazzy), else why not."""
    from nh_bringup.graph_environment import jazzy_environment

    try:
        env = jazzy_environment(dict(os.environ))
    except SystemExit as exc:
        return str(exc)
    os.environ.update(env)  # the runner and its children inherit the sourced Jazzy
    return ""


def configurations(with_rclpy: bool) -> list[GraphConfig]:
    """The graph runs of the bench: both backends, both layouts, both modes, the
    composed real-time graph under SCHED_FIFO where the process may use it, the
    robot's layout (the plant alone, the controllers composed) in real time, and the
    composed lockstep and SCHED_FIFO runs again without intra-process delivery; with
    numba, the target runs again with the plant's and the stabilizer's core compiled."""
    backends = ("dds", "rclpy") if with_rclpy else ("dds",)
    out = [GraphConfig(b, composed, mode) for mode in ("lockstep", "realtime")
           for b in backends for composed in (False, True)]
    out += [GraphConfig(b, True, "realtime", priority=FIFO_PRIORITY) for b in backends]
    out.append(GraphConfig("dds", True, "realtime", plant_apart=True))  # the robot layout
    # intra-process delivery's A/B: the composed runs of the two targets over DDS
    out += [GraphConfig("dds", True, "lockstep", intra_process=False),
            GraphConfig("dds", True, "realtime", priority=FIFO_PRIORITY, intra_process=False)]
    if with_rclpy:  # the lean executor's A/B: the same runs on rclpy's own
        out += [GraphConfig("rclpy", True, "lockstep", executor="stock"),
                GraphConfig("rclpy", False, "realtime", executor="stock")]
    if numba_installed():  # core: compiled's A/B, where it runs
        out += [GraphConfig("dds", True, "lockstep", core="compiled"),
                GraphConfig("dds", False, "lockstep", core="compiled"),
                GraphConfig("dds", True, "realtime", priority=FIFO_PRIORITY, core="compiled"),
                GraphConfig("dds", False, "realtime", core="compiled")]
    return out


FIFO_PRIORITY = 50


def spread(values: list[float]) -> dict[str, float]:
    """min / median / max of repeated runs."""
    a = sorted(v for v in values if v is not None)
    if not a:
        return {"min": float("nan"), "median": float("nan"), "max": float("nan"), "n": 0}
    mid = a[len(a) // 2] if len(a) % 2 else 0.5 * (a[len(a) // 2 - 1] + a[len(a) // 2])
    return {"min": a[0], "median": mid, "max": a[-1], "n": len(a)}


def _figures(run: dict) -> dict[str, float | None]:
    lat = run.get("latency_ms") or {}
    return {"steps_per_s": run.get("steps_per_s"), "cpu_total": run.get("cpu_fraction_total"),
            "latency_p50_ms": lat.get("p50"), "latency_p99_ms": lat.get("p99"),
            "missed_fraction": run.get("missed_deadline_fraction"),
            "late_fraction": run.get("late_command_fraction")}


def lockstep_over_relay(lockstep: list[dict], relays: list[dict]) -> dict[str, float]:
    """Lockstep steps/s over the relay's loops/s, repeat by repeat: each run against the
    relay of its own repeat (one relay sample swung 2x between repeats)."""
    return spread([run.get("steps_per_s", 0.0) / relay["loops_per_s"]
                   for run, relay in zip(lockstep, relays, strict=False)
                   if relay["loops_per_s"]])


def run_all(seconds: float = 20.0, repeats: int = 3, with_rclpy: bool = True) -> dict:
    """The machine floor, the relays and every graph configuration, ``repeats`` times
    interleaved (config A, B, C, A, B, C, ...: a slow minute hits them all alike)."""
    base = 200 + os.getpid() % 20
    why_not = rclpy_available() if with_rclpy else "not requested"
    machine = machine_floor(3.0 if seconds >= 10 else 1.0)
    one_cpu = {min(os.sched_getaffinity(0))} if hasattr(os, "sched_getaffinity") else None
    relay_one_cpu = relay_benchmark(domain_id=base, cpus=one_cpu)
    relay_rclpy = (relay_benchmark(domain_id=base, backend="rclpy") if not why_not else None)
    timer_cpu = timer_node_cpu(domain_id=base + 3, seconds=5.0 if seconds >= 10 else 2.0)
    timer_cpu_rclpy = (timer_node_cpu(domain_id=base + 3, seconds=5.0 if seconds >= 10 else 2.0,
                                      backend="rclpy") if not why_not else None)
    configs = configurations(not why_not)
    runs: dict[str, list[dict]] = {c.label: [] for c in configs}
    # The floor beside the graph figures: the bare sleep loop as long as one graph run,
    # with and without SCHED_FIFO, in every repeat (rare long stalls dominate misses).
    floors: dict[str, list[dict]] = {"normal": [], f"SCHED_FIFO {FIFO_PRIORITY}": []}
    # The relays too in every repeat: the three-process ratio is taken pair by pair
    # (lockstep_over_relay).
    relays: dict[str, list[dict]] = {"ring": [], "graph": []}
    for _ in range(repeats):
        for topology, samples in relays.items():
            samples.append(relay_benchmark(domain_id=base, topology=topology))
        for i, config in enumerate(configs):
            runs[config.label].append(graph_benchmark(config, seconds, base + 4 + i % 8))
        floors["normal"].append(sleep_loop(seconds))
        floors[f"SCHED_FIFO {FIFO_PRIORITY}"].append(sleep_loop(seconds, priority=FIFO_PRIORITY))
    table = {label: {key: spread([_figures(r)[key] for r in rs])
                     for key in _figures(rs[0])} for label, rs in runs.items()}
    from live_view_bench import live_view_benchmark

    live = [live_view_benchmark(seconds, base + 13) for _ in range(repeats)]
    lock3 = runs.get(GraphConfig("dds", False, "lockstep").label, [])
    # the same layout with the plant's and the stabilizer's core compiled (with numba)
    lock3_compiled = runs.get(GraphConfig("dds", False, "lockstep", core="compiled").label, [])

    def relay_figures(topology: str) -> dict:
        loops = spread([relay["loops_per_s"] for relay in relays[topology]])
        return {"loops_per_s": loops["median"], "spread": loops, "runs": relays[topology]}

    ratio = lockstep_over_relay(lock3, relays["ring"])
    ratio_graph = lockstep_over_relay(lock3, relays["graph"])
    compiled = ({"lockstep_vs_relay_compiled_spread":
                 lockstep_over_relay(lock3_compiled, relays["ring"])} if lock3_compiled else {})
    return {"machine": machine, "relay_three_hop": relay_figures("ring"),
            "relay_one_cpu": relay_one_cpu, "relay_graph_topics": relay_figures("graph"),
            "lockstep_vs_graph_relay": ratio_graph["median"],
            "lockstep_vs_graph_relay_spread": ratio_graph,
            "relay_three_hop_rclpy": relay_rclpy, "timer_node_100hz_cpu": timer_cpu,
            "timer_node_100hz_cpu_rclpy": timer_cpu_rclpy, "rclpy": why_not or "used",
            "seconds": seconds, "repeats": repeats, "runs": runs, "table": table,
            "sleep_loops": floors,
            "lockstep_vs_relay": ratio["median"], "lockstep_vs_relay_spread": ratio,
            **compiled,
            "live_view": live}


#: The issue's targets, next to the figures they judge (declared in ``targets.py``).
TARGETS = {key: target.text for key, target in targets.GRAPH.items()}


def _fmt(key: str, s: dict[str, float]) -> str:
    if not s.get("n"):
        return "-"
    scale, unit, digits = {"steps_per_s": (1, "", 0), "cpu_total": (1, "", 2),
                           "latency_p50_ms": (1, "", 2), "latency_p99_ms": (1, "", 2),
                           "missed_fraction": (100, "%", 2),
                           "late_fraction": (100, "%", 2)}[key]
    vals = [s["min"] * scale, s["median"] * scale, s["max"] * scale]
    return " / ".join(f"{v:.{digits}f}" for v in vals) + unit


def _sleep_loop_row(policy: str, loops: list[dict], seconds: float) -> tuple[str, str]:
    def figure(key: str) -> str:
        return _fmt(key, spread([loop[key] for loop in loops]))

    cpu = spread([loop["cpu_per_wake_us"] for loop in loops])["median"]
    refused = policy != "normal" and not all(loop["fifo"] for loop in loops)
    return (f"machine: 500 Hz sleep loop, {policy}, {len(loops)} x {seconds:g} s beside the "
            "graph runs", f"missed {figure('missed_fraction')}, > 1 ms late "
            f"{figure('late_fraction')}, {cpu:.0f} us CPU per wake-up"
            + (" (FIFO refused)" if refused else ""))


def _loops(relay: dict) -> str:
    """A relay's loops/s: min / median / max of its repeats where it has them."""
    s = relay.get("spread")
    if not s:
        return f"{relay['loops_per_s']:.0f}"
    return f"{s['min']:.0f} / {s['median']:.0f} / {s['max']:.0f}"


def _ratio(r: dict, key: str) -> str:
    """A lockstep-to-relay ratio in percent, pair by pair where the repeats give it."""
    s = r.get(f"{key}_spread")
    if not s or not s.get("n"):
        return f"{100 * r[key]:.0f}%"
    return f"{100 * s['min']:.0f} / {100 * s['median']:.0f} / {100 * s['max']:.0f}%"


def report_rows(r: dict) -> list[tuple[str, str]]:
    """(figure, value) rows of :func:`run_all`'s result: the floor, then min / median /
    max of every graph configuration with its target where the issue sets one."""
    m, relay = r["machine"], r["relay_three_hop"]
    rows = [
        ("machine: 500 Hz absolute-deadline sleep loop",
         f"{100 * m['sleep_loop_late_fraction']:.2f}% of periods > 1 ms late, "
         f"{m['cpu_per_wake_us']:.0f} us CPU per wake-up"),
        *[_sleep_loop_row(policy, loops, r["seconds"])
          for policy, loops in r.get("sleep_loops", {}).items() if loops],
        ("machine: busy-loop gaps > 1 ms", f"{m['gaps_preempted_per_s']:.1f}/s another task ran, "
                                           f"{m['gaps_vcpu_stopped_per_s']:.1f}/s vCPU stopped; "
                                           f"longest {m['stall_max_ms']:.1f} ms"),
        ("node with a 100 Hz timer", f"{100 * r['timer_node_100hz_cpu']:.1f}% of a core (dds)"
         + (f", {100 * r['timer_node_100hz_cpu_rclpy']:.1f}% (rclpy)"
            if r.get("timer_node_100hz_cpu_rclpy") is not None else "")),
        ("raw three-hop relay", f"{_loops(relay)} loops/s dds (one CPU: "
                                f"{r['relay_one_cpu']['loops_per_s']:.0f})"
         + (f", {r['relay_three_hop_rclpy']['loops_per_s']:.0f} rclpy"
            if r.get("relay_three_hop_rclpy") else "")),
        ("3-process dds lockstep vs relay",
         f"{_ratio(r, 'lockstep_vs_relay')} (target {targets.RELAY_RATIO.text})"),
    ]
    if r.get("lockstep_vs_relay_compiled_spread", {}).get("n"):
        rows.append(("3-process dds lockstep vs relay, core compiled",
                     f"{_ratio(r, 'lockstep_vs_relay_compiled')} "
                     f"(target {targets.RELAY_RATIO.text})"))
    if r.get("relay_graph_topics"):  # the same processes passing the graph's own messages
        rows += [("relay with the graph's topics (6 deliveries per loop, no node code)",
                  f"{_loops(r['relay_graph_topics'])} loops/s dds"),
                 ("3-process dds lockstep vs that relay", _ratio(r, "lockstep_vs_graph_relay"))]
    if r.get("rclpy") not in ("used", None):
        rows.append(("real rclpy", f"not measured: {r['rclpy']}"))
    if r.get("live_view"):
        cpu = spread([run["bridge_cpu_fraction"] for run in r["live_view"]])
        fps = spread([run["viewer"].get("frames_per_s") for run in r["live_view"]])
        rows.append(("live view (foxglove_bridge, one viewer on every topic, realtime dds)",
                     f"{_fmt('cpu_total', cpu)} cores, {fps['median']:.0f} frames/s "
                     f"(target {targets.LIVE_VIEW.text})"))
    for label, figs in r["table"].items():
        keys = (["steps_per_s", "cpu_total"] if label.startswith("lockstep") else
                ["latency_p50_ms", "latency_p99_ms", "missed_fraction", "late_fraction",
                 "cpu_total"])
        for key in keys:
            target = TARGETS.get((label, key))
            rows.append((f"{label}: {key}",
                         _fmt(key, figs[key]) + (f" (target {target})" if target else "")))
    return rows


def format_report(r: dict) -> str:
    rows = report_rows(r)
    width = max(len(a) for a, _ in rows)
    return "\n".join(f"{a:<{width}}  {b}" for a, b in rows)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per run")
    ap.add_argument("--repeats", type=int, default=3, help="interleaved runs per configuration")
    ap.add_argument("--no-rclpy", action="store_true", help="the runtime only")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--relay", nargs=2, metavar=("ROLE", "LOOPS"), help=argparse.SUPPRESS)
    ap.add_argument("--timer-node", nargs=2, metavar=("HZ", "SECONDS"), help=argparse.SUPPRESS)
    ns = ap.parse_args(argv)
    if ns.relay:
        _relay_role(ns.relay[0], int(ns.relay[1]))
        return
    if ns.timer_node:
        _timer_node(float(ns.timer_node[0]), float(ns.timer_node[1]))
        return
    result = run_all(ns.seconds, ns.repeats, not ns.no_rclpy)
    print(format_report(result))
    if ns.json:
        ns.json.parent.mkdir(parents=True, exist_ok=True)
        ns.json.write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()


def _bench_section(ctx):  # noqa: ANN001 - BenchContext, imported lazily (no cycle)
    """``./nh bench`` section: the three runs above (shorter with --quick)."""
    from sections import SectionOutput

    result = run_all(3.0 if ctx.quick else 20.0, 1 if ctx.quick else 3)
    body = "| figure | value |\n|---|---|\n" + "\n".join(
        f"| {a} | {b} |" for a, b in report_rows(result))
    return SectionOutput(markdown=body, data=result)


def four_system_runs(t_final: float = 60.0, run_root: Path | None = None) -> list[dict]:
    """Each seed system through the recorded lockstep graph, compared with the
    in-process simulator for the same parameters (the README's first table)."""
    import numpy as np
    from nh_bringup.params import closed_loop_config
    from nh_experiments.closed_loop import simulate

    rows = []
    base = 230 - os.getpid() % 20
    with tempfile.TemporaryDirectory() as tmp:
        root = run_root or Path(tmp)
        for i, system in enumerate(("two_wheel", "car", "hopping", "space")):
            params = CONFIG_DIR / f"{system}.yaml"
            overrides = [f"system:={system}", f"t_final:={t_final}"]
            run = GraphRun(system=system, run_dir=root / system, params_file=params,
                           overrides=overrides, record=True, quiet=True, timeout=900.0,
                           domain_id=base - i)
            code, summary = run_graph(run)
            plant = summary["nodes"]["plant"]
            ref = simulate(closed_loop_config(params, overrides))
            goal = np.array(plant["goal"])
            x0, xf = ref.x[0], np.array(plant["x_final"])
            rows.append({
                "system": system, "exit_code": code, "x0": x0.tolist(), "x_final": xf.tolist(),
                "max_abs_error_start": float(np.max(np.abs(x0 - goal))),
                "max_abs_error_final": float(np.max(np.abs(xf - goal))),
                "rho_final": summary["nodes"]["kinematic_stabilizer"].get("last_rho"),
                "graph_vs_in_process": float(np.max(np.abs(xf - ref.x_final))),
                "recorded": summary["nodes"].get("recorder", {}).get("recorded"),
                "dropped": summary.get("recording", {}).get("dropped"),
                "steps_per_s": plant.get("steps_per_s"),
            })
    return rows


def _runs_section(ctx):  # noqa: ANN001 - BenchContext
    from sections import SectionOutput

    rows = four_system_runs(2.0 if ctx.quick else 60.0)
    head = ("| system | x0 | max abs error at start | at the end | final rho | graph vs "
            "in-process | recorded, dropped |\n|---|---|---|---|---|---|---|\n")
    body = "\n".join(
        f"| {r['system']} | {[round(a, 3) for a in r['x0']]} | {r['max_abs_error_start']:.3g} "
        f"| {r['max_abs_error_final']:.2g} | {r['rho_final']:.2g} | "
        f"{r['graph_vs_in_process']:.1g} | {r['recorded']}, {r['dropped']} |" for r in rows)
    return SectionOutput(markdown=head + body, data={"runs": rows})


def bench_sections() -> list[tuple[str, str, object]]:
    """(name, title, run) of the graph sections of ``./nh bench`` (benchmarks/bench.py
    registers them)."""
    return [
        ("graph", "Node graph: lockstep throughput, real-time latency, CPU", _bench_section),
        ("graph_runs", "The four systems through the recorded lockstep graph", _runs_section),
    ]

