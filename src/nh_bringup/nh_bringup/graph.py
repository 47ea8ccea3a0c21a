"""Graph runner: starts plant, stabilizer and tracker (and the recorder) as processes.

This replaces a launch file (unavailable here). Each node runs in its own
Python process over DDS, exactly as ``ros2 run`` would start it, with the
system's params YAML and any ``-p name:=value`` overrides (given to every
node; each node applies the ones it declares). The runner

- shows progress (sim time, rho, distance to goal) on long runs,
- stops everything cleanly on completion (the plant reaches t_final),
  Ctrl-C, or the death of any node: no orphans (children also get SIGTERM
  if the runner itself is killed), and a non-zero exit naming the node,
- prints and writes a summary (``summary.json`` in the run directory).

Each node (or composed group, ``--compose``) can run on either backend
(``--backend rclpy`` for all, ``--backend plant=dds`` for one): real rclpy needs a
sourced ROS 2 Jazzy; without one the runner sources it through
``scripts/ros2_jazzy.sh`` when the repository has it.

``--namespace /robot1`` runs the robot under a namespace (its topics follow, several
robots share a domain); ``--live`` adds the Foxglove WebSocket bridge (live view). The
run directory holds the rosbag2 bag directory ``bag/`` with summaries and logs beside it.

Usage: ``./nh graph --system car [--mode realtime] [--t-final 30] [-p beta:=30]``.
"""

from __future__ import annotations

import argparse
import ctypes
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import NoReturn

import numpy as np
from nh_node_tools.files import EXIT_DISK_FULL, describe_os_error, read_summary, write_summary
from nh_node_tools.schema import load_schema

CONFIG_DIR = Path(__file__).resolve().parent.parent / "config"
NODES = (
    ("plant", "nh_plant.plant_node"),
    ("kinematic_stabilizer", "nh_kinematic_stabilizer.stabilizer_node"),
    ("adaptive_tracker", "nh_adaptive_tracker.tracker_node"),
)
RECORDER = ("recorder", "nh_bringup.recorder_node")
LIVE = ("foxglove_bridge", "nh_bringup.foxglove_bridge_node")
NODE_NAMES = frozenset(name for name, _ in (*NODES, RECORDER, LIVE))
BAG_DIR = "bag"  # the run's rosbag2 bag directory: <run>/bag/{metadata.yaml,bag_0.mcap}
SYSTEMS = tuple(load_schema("plant")["system"].choices or ())  # plant_parameters.yaml
BACKENDS = ("rclpy", "dds")
DEFAULT_COMPOSE = "plant,kinematic_stabilizer,adaptive_tracker"
JAZZY_SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "ros2_jazzy.sh"


def _die_with_parent() -> None:
    """Child-side: receive SIGTERM when the runner dies (Linux prctl PR_SET_PDEATHSIG)."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)
    except OSError:
        pass
    os.setsid()  # own process group: a Ctrl-C reaches the runner, which stops the nodes


@dataclass
class Child:
    """One process of the graph: a node, or a container of several (``--compose``)."""

    name: str  # the node's name, or "container_<node>+<node>..."
    proc: subprocess.Popen
    log_path: Path
    summary_paths: dict[str, Path]  # node -> the summary file it writes at the end
    exit_code: int | None = None

    @property
    def nodes(self) -> list[str]:
        return list(self.summary_paths)


@dataclass
class GraphRun:
    """Configuration of one graph run."""

    system: str
    run_dir: Path
    params_file: Path
    overrides: list[str] = field(default_factory=list)
    record: bool = True
    progress_period: float = 2.0
    domain_id: int | None = None
    quiet: bool = False
    timeout: float = 0.0  # wall seconds, 0 = none
    #: node name -> "rclpy" or "dds"; nodes not named inherit NH_ROS_BACKEND.
    backends: dict[str, str] = field(default_factory=dict)
    #: groups of nodes that share one process (a container); others run alone.
    compose: list[list[str]] = field(default_factory=list)
    #: the robot's namespace ("" = none): every node runs under it (``__ns``), topics are
    #: relative, and a lockstep plant's /clock becomes <namespace>/clock.
    namespace: str = ""
    #: serve the graph's topics to Foxglove / Lichtblick (foxglove_bridge node)
    live: bool = False
    live_port: int = 8765

    @property
    def bag_dir(self) -> Path:
        return self.run_dir / BAG_DIR

    def processes(self) -> list[list[str]]:
        """The nodes of each process, recorder first (it must subscribe before the
        plant starts), in the order they are started."""
        names = (([RECORDER[0]] if self.record else []) + [name for name, _ in NODES]
                 + ([LIVE[0]] if self.live else []))
        groups = [[n for n in g if n in names] for g in self.compose]
        grouped = {n for g in groups for n in g}
        out, seen = [], set()
        for n in names:
            if n in seen:
                continue
            group = next((g for g in groups if n in g), [n]) if n in grouped else [n]
            out.append(group)
            seen.update(group)
        return out

    def node_args(self, name: str, summary: Path) -> list[str]:
        # Overrides are addressed to the node (``node:name:=value``) so that they
        # win over the node's own section of the params file on both backends.
        # ``node:name:=value`` in the overrides is for that node only.
        args = ["--ros-args", "--params-file", str(self.params_file)]
        for ov in [*self.overrides, f"summary_file:={summary}"]:
            target, sep, rest = ov.partition(":")
            if sep and target in NODE_NAMES and not rest.startswith("="):
                if target == name:
                    args += ["-p", ov]
                continue
            args += ["-p", f"{name}:{ov}"]
        return args


MODULES = dict((*NODES, RECORDER, LIVE))


def namespaced_args(run: GraphRun, args: list[str], child: str) -> list[str]:
    """A namespaced process's arguments: rcl matches a params file's ``plant:`` section and
    a ``-p plant:x:=v`` against ``/plant`` only, not ``/robot1/plant``; so the runner
    writes one params file per process with the shipped sections keyed by the
    namespaced node names and every ``-p`` merged in, and passes ``__ns`` (and, in
    lockstep, ``/clock:=<ns>/clock``: this robot's plant owns its simulated time)."""
    import yaml
    from nh_dds_runtime.params_yaml import parse_param_value, read_params_document

    ns = "/" + run.namespace.strip("/")
    doc = read_params_document(run.params_file)
    out: dict[str, dict] = {}
    for key, section in doc.items():
        fqn = key if key.startswith("/*") else f"{ns}/{key.lstrip('/')}"  # wildcards stay
        out.setdefault(fqn, {"ros__parameters": {}})["ros__parameters"].update(
            section.get("ros__parameters", {}))
    rest: list[str] = []
    i = 0
    while i < len(args):
        if args[i] == "-p" and i + 1 < len(args):
            target, _, rule = args[i + 1].partition(":")
            name, _, text = rule.partition(":=")
            value = parse_param_value(text, f"-p {args[i + 1]}")
            out.setdefault(f"{ns}/{target}", {"ros__parameters": {}})[
                "ros__parameters"][name] = value
            i += 2
        elif args[i] in ("--ros-args",):
            i += 1
        elif args[i] == "--params-file":
            i += 2
        else:
            rest.append(args[i])
            i += 1
    path = run.run_dir / f"{child}.params.yaml"
    path.write_text(yaml.safe_dump(out, sort_keys=False))
    remaps = ["-r", f"__ns:={ns}", "-r", f"/clock:={ns}/clock"]
    return [*rest, "--ros-args", "--params-file", str(path), *remaps]


def node_extra_args(run: GraphRun, name: str) -> list[str]:
    """Arguments the runner adds for one node (its bag path, the plant's start condition)."""
    if name == "plant":
        # The plant starts once stabilizer, tracker (and recorder) subscribe.
        return ["-p", f"plant:expected_subscribers:={3 if run.record else 2}"]
    if name == RECORDER[0]:
        return ["-p", f"recorder:bag_path:={run.bag_dir}",
                "-p", f"recorder:metadata_file:={run.run_dir / 'run_params.yaml'}"]
    if name == LIVE[0]:
        return ["-p", f"foxglove_bridge:port:={run.live_port}"]
    return []


def start_child(run: GraphRun, nodes: list[str], env: dict[str, str]) -> Child:
    """Start one process: a node alone (its own module, as ``ros2 run`` does) or a
    container holding several nodes."""
    args: list[str] = []
    summaries = {node: run.run_dir / f"{node}.summary.json" for node in nodes}
    for i, node in enumerate(nodes):
        node_args = run.node_args(node, summaries[node])
        args += (node_args if i == 0 else node_args[3:]) + node_extra_args(run, node)
    name = nodes[0] if len(nodes) == 1 else "container_" + "+".join(nodes)
    if run.namespace:
        args = namespaced_args(run, args, name)
    if len(nodes) == 1:
        cmd = [sys.executable, "-u", "-m", MODULES[name], *args]
    else:
        cmd = [sys.executable, "-u", "-m", "nh_bringup.container", *nodes, *args]
    backends = {run.backends[n] for n in nodes if n in run.backends}
    if len(backends) > 1:
        raise SystemExit(f"graph: nodes {nodes} share a process but not a backend "
                         f"({sorted(backends)})")
    if backends:
        env = {**env, "NH_ROS_BACKEND": backends.pop()}
    log_path = run.run_dir / f"{name}.log"
    log = open(log_path, "w")  # noqa: SIM115 - closed when the run ends
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                            preexec_fn=_die_with_parent)
    return Child(name, proc, log_path, summaries)


def stop_children(children: list[Child], grace: float = 10.0) -> None:
    """SIGINT (clean shutdown with summaries), then SIGTERM, then SIGKILL."""
    for sig, wait in ((signal.SIGINT, grace), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
        alive = [c for c in children if c.proc.poll() is None]
        if not alive:
            break
        for c in alive:
            try:
                c.proc.send_signal(sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + wait
        for c in alive:
            try:
                c.proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
    for c in children:
        c.exit_code = c.proc.poll()


def _tail(path: Path, lines: int = 15) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return ""


class ProgressMonitor:
    """Listens to /desired_velocity (best effort, depth 1) for progress lines."""

    def __init__(self, run: GraphRun) -> None:
        from nh_dds_runtime.seam import (
            Node,
            QoSProfile,
            ReliabilityPolicy,
            import_message,
            rclpy,
        )

        self.rclpy = rclpy
        rclpy.init(args=[])
        msg_type = import_message("nh_msgs/msg/ReducedVelocityStamped")
        self.node = Node("graph_monitor")
        qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
        ns = "/" + run.namespace.strip("/") if run.namespace.strip("/") else ""
        self.node.create_subscription(msg_type, f"{ns}/desired_velocity", self.on_msg, qos)
        self.last: tuple[float, float, list[float]] | None = None
        self.t0: int | None = None

    def on_msg(self, msg) -> None:
        ns = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
        if self.t0 is None:
            self.t0 = ns
        self.last = ((ns - self.t0) * 1e-9, float(msg.rho), list(msg.z))

    def spin(self, seconds: float) -> None:
        """Sleep, then take the latest sample: the reader keeps only one (keep-last 1),
        so the monitor wakes twice a second instead of once per message."""
        time.sleep(seconds)
        self.rclpy.spin_once(self.node, timeout_sec=0.0)

    def close(self) -> None:
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def write_run_metadata(run: GraphRun) -> Path:
    """The run's parameters (params file + overrides) as YAML, stored in the bag."""
    import yaml
    from nh_dds_runtime.params_yaml import read_params_document

    params = read_params_document(run.params_file)  # the nodes' reader: rcl typing
    meta = {"system": run.system, "params_file": str(run.params_file),
            "parameters": params, "overrides": list(run.overrides)}
    path = run.run_dir / "run_params.yaml"
    path.write_text(yaml.safe_dump(meta, sort_keys=False))
    return path


def replace_old_bag(bag_dir: Path) -> None:
    """A run directory used again: its previous bag goes (the recorder, like ``ros2 bag
    record``, refuses to write into an existing bag directory); anything else is kept."""
    import shutil

    if bag_dir.is_dir():
        names = {p.name for p in bag_dir.iterdir()}
        if names <= {"metadata.yaml", ".metadata.yaml.tmp", f"{bag_dir.name}_0.mcap"}:
            shutil.rmtree(bag_dir)


def _cpu_ticks(pid: int) -> int | None:
    """User + system clock ticks of a process so far (Linux /proc), None if it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return int(fields[11]) + int(fields[12])


def wait_until_idle(pid: int, quiet_s: float = 0.5, limit_s: float = 30.0) -> None:
    """Wait until a process has used (almost) no CPU for ``quiet_s``: a recorder that
    has written the backlog its reliable readers still held (on a loaded machine it may
    lag the producers by seconds). At least ``quiet_s``, at most ``limit_s``."""
    tick = 1.0 / os.sysconf("SC_CLK_TCK")
    deadline = time.monotonic() + limit_s
    before = _cpu_ticks(pid)
    while before is not None and time.monotonic() < deadline:
        time.sleep(quiet_s)
        now = _cpu_ticks(pid)
        if now is None or (now - before) * tick < 0.05 * quiet_s:
            return
        before = now


def rclpy_importable(env: dict[str, str]) -> bool:
    """Whether a child with this environment can import the real rclpy."""
    probe = subprocess.run([sys.executable, "-c", "import rclpy"], env=env,
                           capture_output=True, timeout=60)
    return probe.returncode == 0


def script_environment(env: dict[str, str]) -> dict[str, str] | str:
    """The environment ``scripts/ros2_jazzy.sh`` makes (a Jazzy sourced, ``ros2_ws``
    built and sourced), or the one line saying why there is none."""
    if not JAZZY_SCRIPT.exists():
        return f"{JAZZY_SCRIPT} is not there (not a repository checkout)"
    proc = subprocess.run(["bash", str(JAZZY_SCRIPT), "--quiet", "env"], env=env,
                          capture_output=True, timeout=1200)
    if proc.returncode != 0:
        why = proc.stderr.decode(errors="replace").strip().splitlines()
        return why[-1] if why else f"ros2_jazzy.sh exited {proc.returncode}"
    return dict(item.split("=", 1) for item in proc.stdout.decode().split("\0") if "=" in item)


def jazzy_environment(env: dict[str, str]) -> dict[str, str]:
    """``env`` with a real ROS 2 Jazzy sourced (for nodes on the rclpy backend).

    Kept as is when rclpy already imports (a sourced ROS machine); otherwise sourced
    through the repository's ``scripts/ros2_jazzy.sh`` (which builds ``ros2_ws``), or a
    clear error saying what to source.
    """
    if rclpy_importable(env):
        return env
    if not JAZZY_SCRIPT.exists():
        raise SystemExit("graph: --backend rclpy needs a sourced ROS 2 Jazzy "
                         "(source /opt/ros/jazzy/setup.bash and your workspace first)")
    sourced = script_environment(env)
    if isinstance(sourced, str):
        raise SystemExit(f"graph: --backend rclpy: {sourced}")
    # The runner's own choices (domain, discovery range, backend) win over the script's.
    for key in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS",
                "CYCLONEDDS_URI", "NH_ROS_BACKEND"):
        if key in env:
            sourced[key] = env[key]
        elif key in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS"):
            # Sourcing sets ROS's default range (SUBNET); the project's default stays:
            # nothing leaves localhost unless the user opted in before starting the run.
            sourced.pop(key, None)
            if key == "ROS_AUTOMATIC_DISCOVERY_RANGE":
                sourced[key] = "LOCALHOST"
    return sourced


def run_graph(run: GraphRun) -> tuple[int, dict]:
    """Start the graph, supervise it and return (exit code, summary)."""
    run.run_dir.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    if "rclpy" in run.backends.values():
        env = jazzy_environment(env)
    if run.domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(run.domain_id)
    os.environ.update({k: env[k] for k in ("ROS_DOMAIN_ID",) if k in env})
    children: list[Child] = []
    say = (lambda *a: None) if run.quiet else (lambda *a: print(*a, flush=True))
    monitor = None
    code = 0
    failure = ""
    started = time.monotonic()
    try:
        if run.record:
            write_run_metadata(run)
            replace_old_bag(run.bag_dir)
        for nodes in run.processes():
            children.append(start_child(run, nodes, env))
        say(f"[graph] {run.system}: started {', '.join(c.name for c in children)} "
            f"(logs in {run.run_dir})")
        monitor = ProgressMonitor(run) if not run.quiet else None
        last_print = time.monotonic()
        plant = next(c for c in children if "plant" in c.nodes)
        while True:
            if monitor is not None:
                monitor.spin(0.25)
            else:
                time.sleep(0.05)
            dead = [c for c in children if c.proc.poll() is not None]
            if plant in dead and plant.proc.returncode == 0:
                break  # completion: the plant reached t_final
            bad = [c for c in dead if c is not plant or c.proc.returncode != 0]
            if bad:
                c = bad[0]
                failure = (disk_full_failure(run, c) if c.proc.returncode == EXIT_DISK_FULL
                           else f"node '{c.name}' died (exit code {c.proc.returncode})")
                code = 1
                break
            if run.timeout and time.monotonic() - started > run.timeout:
                failure = f"run exceeded the wall-clock timeout of {run.timeout} s"
                code = 1
                break
            if monitor is not None and time.monotonic() - last_print >= run.progress_period:
                last_print = time.monotonic()
                if monitor.last is not None:
                    t, rho, z = monitor.last
                    say(f"[graph] t={t:8.2f} s  rho={rho:.3e}  |z|={np.linalg.norm(z):.3e}")
    except KeyboardInterrupt:
        failure = "interrupted (Ctrl-C)"
        code = 130
    except OSError as exc:  # e.g. the run directory full before the start
        failure = f"{describe_os_error(exc)}: {exc.filename or run.run_dir}"
        code = 1
    finally:
        # Producers first; the recorder last, once it has written its backlog, so
        # that it records everything that was published.
        stop_children([c for c in children if c.nodes != [RECORDER[0]]])
        recorder = [c for c in children if c.nodes == [RECORDER[0]]]
        if recorder:
            wait_until_idle(recorder[0].proc.pid)
            stop_children(recorder)
        if monitor is not None:
            monitor.close()
    summary = collect_summary(run, children, time.monotonic() - started)
    if not failure and "recording" in summary:
        rec = summary["nodes"].get("recorder", {})
        # A best_effort graph may lose messages (reported, not a failure); nothing else.
        lossy = any("best_effort" in q for q in rec.get("requested_qos", {}).values())
        problem = recording_problem(summary["recording"], allow_drops=lossy)
        if problem:
            failure = f"recording check: {problem}"
            code = 1
    if failure:
        summary["failure"] = failure
        print(f"[graph] FAILED: {failure}", file=sys.stderr, flush=True)
        for c in children:
            if c.exit_code not in (0, None, -2):
                print(f"--- last lines of {c.name}.log ---\n{_tail(c.log_path)}", file=sys.stderr)
    write_summary(run.run_dir / "summary.json", summary,
                  lambda line: print(f"[graph] {line}", file=sys.stderr, flush=True))
    return code, summary


def disk_full_failure(run: GraphRun, child: Child) -> str:
    """The one line for a node that stopped because it could not write (EXIT_DISK_FULL)."""
    where = run.bag_dir if RECORDER[0] in child.nodes else run.run_dir
    try:
        st = os.statvfs(where if where.exists() else run.run_dir)
        free = f"{st.f_bavail * st.f_frsize} bytes free"
    except OSError:
        free = "free space unknown"
    return (f"disk full: node '{child.name}' could not write {where} ({free}; exit code "
            f"{EXIT_DISK_FULL}); graph stopped")


def collect_summary(run: GraphRun, children: list[Child], wall: float) -> dict:
    out: dict = {"system": run.system, "run_dir": str(run.run_dir), "wall_time_s": wall,
                 "nodes": {}}
    for c in children:
        for node, path in c.summary_paths.items():
            entry: dict = {"exit_code": c.exit_code, "process": c.name}
            # Written atomically (temp + rename) by the node: present means complete.
            found = read_summary(path, wait=2.0, running=lambda c=c: c.proc.poll() is None)
            if found is None:
                entry["summary_error"] = f"no summary written ({path})"
            else:
                entry.update(found)
            out["nodes"][node] = entry
    plant = out["nodes"].get("plant", {})
    if "x_final" in plant:
        from nh_kinematics import make_system

        # Headings wrapped to (-pi, pi], as the experiments' distance to the goal.
        err = make_system(run.system, goal=plant["goal"]).goal_offset(np.array(plant["x_final"]))
        out["final_error"] = err.tolist()
        out["final_distance"] = float(np.linalg.norm(err))
    if run.record and run.bag_dir.is_dir():
        out["bag"] = str(run.bag_dir)
    rec = out["nodes"].get("recorder", {})
    if "per_topic" in rec:
        out["recording"] = recording_check(out["nodes"], rec["per_topic"], run.namespace)
    return out


#: The node whose own counter says how many messages it published on each topic.
_OWNERS = {"/clock": "plant", "/joint_states": "plant", "/odom": "plant",
           "/desired_velocity": "kinematic_stabilizer",
           "/effort_controller/commands": "adaptive_tracker",
           "/adaptive_tracker/diagnostics": "adaptive_tracker"}


def recording_check(nodes: dict, recorded: dict[str, int], namespace: str = "") -> dict:
    """Published (from the nodes' own counters) vs recorded, per topic (the bag's names:
    ``/robot1/odom`` in a namespaced run) and per publisher.

    When the recorder knows each message's writer (``per_publisher``, the runtime) and the
    publishing node its writers' GUIDs (``publisher_gids``), a topic's ``dropped`` counts
    only that node's messages, and any other writer's are listed under ``foreign``:
    another process publishing on the topic can no longer hide a drop (it used to make
    ``dropped`` negative). Without that (a node on real rclpy, whose MessageInfo and
    Publisher carry no GUID) a topic with more publishers than its node is marked
    ``unattributed`` instead. ``ok`` is False on a drop, a foreign or unattributed
    publisher."""
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    plant = nodes.get("plant", {})
    stab = nodes.get("kinematic_stabilizer", {})
    trk = nodes.get("adaptive_tracker", {})
    rec = nodes.get("recorder", {})
    states = plant.get("states_published")
    published = {
        "/clock": states if plant.get("mode") == "lockstep" else 0,
        "/joint_states": states,
        "/odom": states,
        "/desired_velocity": stab.get("published_total"),
        "/effort_controller/commands": trk.get("commands"),
        "/adaptive_tracker/diagnostics": trk.get("diagnostics_published"),
    }
    per_publisher = rec.get("per_publisher", {})
    seen = rec.get("publishers_seen", {})
    table, foreign_all, unattributed = {}, {}, []
    for topic, n in published.items():
        owner = nodes.get(_OWNERS[topic], {})
        topic = ns + topic
        got = recorded.get(topic, 0)
        row: dict = {"published": n, "recorded": got}
        own_gids = set(owner.get("publisher_gids", {}).get(topic, []))
        by_gid = per_publisher.get(topic)
        if by_gid is not None and own_gids and "unknown" not in by_gid:
            own = sum(c for g, c in by_gid.items() if g in own_gids)
            foreign = {g: c for g, c in by_gid.items() if g not in own_gids}
            row["recorded_from_node"] = own
            if foreign:
                row["foreign"] = foreign
                foreign_all[topic] = foreign
        else:
            own = got
            if seen.get(topic, 0) > 1:
                row["unattributed"] = seen[topic]
                unattributed.append(topic)
        row["dropped"] = None if n is None else n - own
        table[topic] = row
    dropped = [t["dropped"] for t in table.values() if t["dropped"] is not None]
    total = sum(dropped) if dropped else None
    out = {"per_topic": table, "dropped": total,
           "ok": not any(dropped) and not foreign_all and not unattributed}
    if foreign_all:
        out["foreign_publishers"] = foreign_all
    if unattributed:
        out["unattributed"] = unattributed
    if rec.get("undecodable"):
        out["undecodable"] = rec["undecodable"]
    return out


def recording_problem(check: dict, allow_drops: bool = False) -> str | None:
    """One line naming what the recording check found, or None when all is well
    (``allow_drops``: messages lost by a best_effort graph are not a problem)."""
    parts = []
    drops = {t: r["dropped"] for t, r in check.get("per_topic", {}).items() if r.get("dropped")}
    if drops and not (allow_drops and all(d > 0 for d in drops.values())):
        parts.append(f"published but not recorded: {drops}")
    for topic, gids in check.get("foreign_publishers", {}).items():
        parts.append(f"{sum(gids.values())} messages on {topic} from {len(gids)} publisher(s) "
                     f"not in the graph ({', '.join(sorted(gids))})")
    if check.get("unattributed"):
        parts.append(f"more publishers than the graph's on {check['unattributed']} (not "
                     "attributable per publisher on this backend)")
    if check.get("undecodable"):
        parts.append(f"undecodable messages recorded: {check['undecodable']}")
    return "; ".join(parts) or None


def format_summary(summary: dict) -> str:
    p = summary["nodes"].get("plant", {})
    lines = [f"system            {summary['system']}"]
    if p:
        lines += [
            f"mode              {p.get('mode')}",
            f"sim time          {p.get('t_sim', 0):.3f} s in {p.get('steps', 0)} steps",
            f"wall time         {p.get('wall_time_s', 0):.2f} s "
            f"({p.get('real_time_factor', 0):.2f}x real time, {p.get('steps_per_s', 0):.0f} "
            "steps/s)",
            f"final state       {np.round(p.get('x_final', []), 6).tolist()}",
            f"goal              {p.get('goal')}",
        ]
    if "final_distance" in summary:
        lines.append(f"distance to goal  {summary['final_distance']:.3e} "
                     f"(per coordinate {np.round(summary['final_error'], 6).tolist()})")
    s = summary["nodes"].get("kinematic_stabilizer", {})
    if s:
        lines.append(f"final rho         {s.get('last_rho')}")
    t = summary["nodes"].get("adaptive_tracker", {})
    if t:
        lines.append(f"peak effort       {t.get('peak_effort', 0):.3f}  (saturation events "
                     f"{t.get('saturation_events', 0)}, stale events {t.get('stale_events', 0)})")
    if p:
        lines.append(f"commands          {p.get('commands_received', 0)} received, "
                     f"{p.get('rejected_commands', 0)} rejected, {p.get('late_commands', 0)} late, "
                     f"{p.get('command_timeouts', 0)} timeouts, "
                     f"{p.get('out_of_limit_commands', 0)} beyond effort_limit")
        if "latency_ms" in p:
            lat = p["latency_ms"]
            lines.append(f"state->command    p50 {lat['p50']:.3f} ms, p99 {lat['p99']:.3f} ms")
        if "period_ms" in p:
            lines.append(f"plant period      mean {p['period_ms']['mean']:.3f} ms, jitter p99 "
                         f"{p['period_ms']['jitter_p99']:.3f} ms, missed deadlines "
                         f"{p.get('missed_deadlines', 0)}")
    rec = summary["nodes"].get("recorder", {})
    if rec.get("recorded") is not None:
        dropped = summary.get("recording", {}).get("dropped")
        lines.append(f"recorded          {rec['recorded']} messages, dropped "
                     f"{'n/a' if dropped is None else dropped} -> {summary.get('bag')}")
        problem = recording_problem(summary.get("recording", {}))
        if problem:
            lines.append(f"recording check   {problem}")
    for name, n in summary["nodes"].items():
        if n.get("extra_publisher_events"):
            extra = {t: e["seen"] for t, e in n.get("publishers", {}).items()
                     if e["max_publishers"] > e["expected"]}
            lines.append(f"node {name:<13} more publishers than expected on its inputs: {extra}")
        if n.get("exit_code") not in (0, None):
            lines.append(f"node {name:<13} exit code {n.get('exit_code')}")
        if n.get("summary_error"):
            lines.append(f"node {name:<13} {n['summary_error']}")
    return "\n".join(lines)


def refuse(message: str) -> NoReturn:
    """A refusal before anything starts: one line on stderr, exit code 2."""
    print(f"graph: {message}", file=sys.stderr, flush=True)
    raise SystemExit(2)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line (no usage block), exit code 2
        refuse(f"{message} (see --help)")


def _domain_id(text: str) -> int:
    from nh_dds_runtime.network import MAX_DOMAIN_ID

    try:
        value = int(text, 10)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 0 <= value <= MAX_DOMAIN_ID:
        raise argparse.ArgumentTypeError(f"{value} is out of range; expected 0..{MAX_DOMAIN_ID}")
    return value


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"{text} must be a finite number >= 0 (0 = none)")
    return value


def check_overrides(params_file: Path, overrides: list[str], record: bool = True) -> list[str]:
    """The graph's parameters checked with the node schemas before anything starts.

    Refused (``refuse``: one line naming the parameter, exit 2): a params file or an
    override value the nodes' reader rejects, an override for a node the graph does
    not have, and any value a node's schema refuses (for the node's effective
    parameters: params file sections, then the overrides). Returned as warnings:
    overrides no node of the graph uses, a node-scoped override the node does not
    declare, empty or mis-targeted params files (the nodes say the same in their logs).
    """
    from nh_analysis.run_params import RunParameters
    from nh_dds_runtime.params_yaml import ParamsFileError, load_params_file, parse_param_value
    from nh_node_tools.schema import declared_anywhere, override_warnings

    try:
        table = load_params_file(params_file)
    except ParamsFileError as exc:
        refuse(str(exc))
    nodes = [name for name, _ in NODES] + ([RECORDER[0]] if record else [])
    warnings: list[str] = []
    for ov in overrides:
        lhs, _, text = ov.partition(":=")
        target, sep, name = lhs.rpartition(":")
        if sep and target not in NODE_NAMES:
            refuse(f"-p {ov!r}: {target!r} is no node of the graph "
                   f"({', '.join(sorted(NODE_NAMES))})")
        try:
            parse_param_value(text, f"-p {ov!r}")
        except ParamsFileError as exc:
            refuse(str(exc))
        if name not in declared_anywhere():
            warnings.append(f"-p {ov!r}: parameter {name!r} is declared by no node of this "
                            "project: ignored")
    try:
        params = RunParameters.from_params_file(params_file, overrides)
    except (ValueError, ParamsFileError) as exc:
        refuse(str(exc))
    for node in nodes:
        values = params.node(node)
        try:
            resolved = load_schema(node).resolve(values, machine=True)
        except ValueError as exc:
            refuse(f"invalid parameters for node {node!r}: {exc}")
        system = resolved.get("system")
        schema = load_schema(node)
        for ov in overrides:
            lhs = ov.partition(":=")[0]
            target, sep, name = lhs.rpartition(":")
            if sep and target == node and not schema.declares(name, system):
                why = (f"declares {name!r} only for systems {sorted(schema[name].per_system)}"
                       if name in schema else f"does not declare {name!r}")
                warnings.append(f"-p {ov!r}: node {node!r} {why}: ignored")
        for line in override_warnings(node, f"/{node}", system, table,
                                      lambda n, s=schema, y=system: s.declares(n, y)):
            if line not in warnings:
                warnings.append(line)
    return warnings


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = _Parser(prog="graph", description=__doc__.split("\n\n")[0])
    ap.add_argument("--system", choices=SYSTEMS, default="two_wheel")
    ap.add_argument("--mode", choices=("lockstep", "realtime"), default=None)
    ap.add_argument("--t-final", type=float, default=None, help="simulated seconds")
    ap.add_argument("--params-file", type=Path, default=None,
                    help="ros__parameters YAML (default: the system's shipped file)")
    ap.add_argument("-p", dest="overrides", action="append", default=[],
                    metavar="[NODE:]NAME:=VALUE",
                    help="parameter override for every node, or for NODE only")
    ap.add_argument("--run-dir", type=Path, default=None)
    ap.add_argument("--no-record", action="store_true")
    ap.add_argument("--domain-id", type=_domain_id, default=None,
                    help="ROS_DOMAIN_ID of the run (0..232)")
    ap.add_argument("--quiet", action="store_true")
    ap.add_argument("--timeout", type=_seconds, default=0.0,
                    help="wall-clock limit, s (0 = none)")
    ap.add_argument("--compose", action="append", nargs="?", const=DEFAULT_COMPOSE,
                    default=[], metavar="NODE,NODE,...",
                    help="run these nodes in one process on one executor (repeatable; "
                         f"alone: {DEFAULT_COMPOSE})")
    ap.add_argument("--backend", action="append", default=[], metavar="[NODE=]BACKEND",
                    help="rclpy or dds, for every node or for NODE only (repeatable); "
                         "default: NH_ROS_BACKEND, else rclpy if it imports")
    ap.add_argument("--namespace", default="", metavar="NS",
                    help="run the robot under this namespace (e.g. /robot1: topics "
                         "/robot1/joint_states, ...); several robots share one domain")
    ap.add_argument("--live", action="store_true",
                    help="serve every graph topic to Foxglove / Lichtblick over the Foxglove "
                         "WebSocket protocol (ws://127.0.0.1:PORT)")
    ap.add_argument("--live-port", type=int, default=8765, metavar="PORT",
                    help="port of the live view (default 8765, Foxglove's)")
    return ap.parse_args(argv)


def parse_compose(specs: list[str]) -> list[list[str]]:
    """``["plant,kinematic_stabilizer"]`` -> [["plant", "kinematic_stabilizer"]]."""
    groups: list[list[str]] = []
    for spec in specs:
        group = [n.strip() for n in spec.split(",") if n.strip()]
        unknown = [n for n in group if n not in NODE_NAMES]
        if unknown or len(group) < 2 or len(set(group)) != len(group):
            raise SystemExit(f"graph: --compose {spec!r}: give two or more distinct nodes of "
                             f"{', '.join(sorted(NODE_NAMES))}")
        if any(set(group) & set(g) for g in groups):
            raise SystemExit(f"graph: --compose {spec!r}: a node is in two groups")
        groups.append(group)
    return groups


def parse_backends(specs: list[str]) -> dict[str, str]:
    """``["rclpy", "plant=dds"]`` -> {node: backend} (later entries win)."""
    out: dict[str, str] = {}
    for spec in specs:
        node, sep, backend = spec.rpartition("=")
        if backend not in BACKENDS:
            raise SystemExit(f"graph: --backend {spec!r}: backend must be one of {BACKENDS}")
        if sep and node not in NODE_NAMES:
            raise SystemExit(f"graph: --backend {spec!r}: no node {node!r} "
                             f"(nodes: {', '.join(sorted(NODE_NAMES))})")
        for name in ([node] if sep else sorted(NODE_NAMES)):
            out[name] = backend
    return out


def graph_run_from_args(ns: argparse.Namespace) -> GraphRun:
    overrides = list(ns.overrides)
    for ov in overrides:
        if ":=" not in ov:
            refuse(f"malformed override {ov!r}: expected [NODE:]NAME:=VALUE")
    if ns.mode:
        overrides.append(f"mode:={ns.mode}")
    if ns.t_final is not None:
        overrides.append(f"t_final:={ns.t_final}")
    params = ns.params_file or CONFIG_DIR / f"{ns.system}.yaml"
    if not params.exists():
        refuse(f"params file {params} does not exist")
    overrides.insert(0, f"system:={ns.system}")
    for line in check_overrides(params, overrides, record=not ns.no_record):
        print(f"graph: warning: {line}", file=sys.stderr, flush=True)
    run_dir = ns.run_dir or Path("runs") / time.strftime(f"%Y%m%d-%H%M%S-{ns.system}")
    return GraphRun(system=ns.system, run_dir=run_dir, params_file=params, overrides=overrides,
                    record=not ns.no_record, domain_id=ns.domain_id, quiet=ns.quiet,
                    timeout=ns.timeout, backends=parse_backends(ns.backend),
                    compose=parse_compose(ns.compose), namespace=_namespace(ns.namespace),
                    live=ns.live, live_port=ns.live_port)


def _namespace(text: str) -> str:
    """``robot1`` or ``/robot1`` -> ``/robot1``; "" -> "" (a valid ROS namespace or a refusal)."""
    import re

    text = text.strip()
    if not text or text == "/":
        return ""
    ns = "/" + text.strip("/")
    if not re.fullmatch(r"(/[A-Za-z_][A-Za-z0-9_]*)+", ns):
        refuse(f"--namespace {text!r} is not a ROS namespace (e.g. /robot1)")
    return ns


def main(argv: list[str] | None = None) -> None:
    run = graph_run_from_args(parse_args(argv))
    code, summary = run_graph(run)
    print(format_summary(summary), flush=True)
    raise SystemExit(code)


if __name__ == "__main__":
    main()
