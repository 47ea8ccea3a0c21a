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

Usage: ``./nh graph --system car [--mode realtime] [--t-final 30] [-p beta:=30]``.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

CONFIG_DIR = Path(__file__).resolve().parent.parent / "config"
NODES = (
    ("plant", "nh_plant.plant_node"),
    ("kinematic_stabilizer", "nh_kinematic_stabilizer.stabilizer_node"),
    ("adaptive_tracker", "nh_adaptive_tracker.tracker_node"),
)
RECORDER = ("recorder", "nh_bringup.recorder_node")
NODE_NAMES = frozenset(name for name, _ in (*NODES, RECORDER))
SYSTEMS = ("two_wheel", "car", "hopping", "space")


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
    name: str
    proc: subprocess.Popen
    log_path: Path
    summary_path: Path
    exit_code: int | None = None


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


def start_child(run: GraphRun, name: str, module: str, env: dict[str, str],
                extra: list[str] | None = None) -> Child:
    log_path = run.run_dir / f"{name}.log"
    summary = run.run_dir / f"{name}.summary.json"
    cmd = [sys.executable, "-u", "-m", module, *run.node_args(name, summary), *(extra or [])]
    log = open(log_path, "w")  # noqa: SIM115 - closed when the run ends
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                            preexec_fn=_die_with_parent)
    return Child(name, proc, log_path, summary)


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
        self.node.create_subscription(msg_type, "/desired_velocity", self.on_msg, qos)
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

    params = yaml.safe_load(run.params_file.read_text())
    meta = {"system": run.system, "params_file": str(run.params_file),
            "parameters": params, "overrides": list(run.overrides)}
    path = run.run_dir / "run_params.yaml"
    path.write_text(yaml.safe_dump(meta, sort_keys=False))
    return path


def run_graph(run: GraphRun) -> tuple[int, dict]:
    """Start the graph, supervise it and return (exit code, summary)."""
    run.run_dir.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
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
            meta = write_run_metadata(run)
            children.append(start_child(run, *RECORDER, env,
                                        ["-p", f"recorder:bag_path:={run.run_dir / 'run.mcap'}",
                                         "-p", f"recorder:metadata_file:={meta}"]))
        for name, module in NODES:
            # The plant starts once stabilizer, tracker (and recorder) subscribe.
            extra = ["-p", f"plant:expected_subscribers:={3 if run.record else 2}"]
            children.append(start_child(run, name, module, env,
                                        extra if name == "plant" else None))
        say(f"[graph] {run.system}: started {', '.join(c.name for c in children)} "
            f"(logs in {run.run_dir})")
        monitor = ProgressMonitor(run) if not run.quiet else None
        last_print = time.monotonic()
        plant = next(c for c in children if c.name == "plant")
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
                failure = f"node '{c.name}' died (exit code {c.proc.returncode})"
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
    finally:
        # Producers first; the recorder last, after a short drain, so that it
        # receives everything that was published.
        stop_children([c for c in children if c.name != "recorder"])
        recorder = [c for c in children if c.name == "recorder"]
        if recorder:
            time.sleep(0.5)
            stop_children(recorder)
        if monitor is not None:
            monitor.close()
    summary = collect_summary(run, children, time.monotonic() - started)
    if failure:
        summary["failure"] = failure
        print(f"[graph] FAILED: {failure}", file=sys.stderr, flush=True)
        for c in children:
            if c.exit_code not in (0, None, -2):
                print(f"--- last lines of {c.name}.log ---\n{_tail(c.log_path)}", file=sys.stderr)
    (run.run_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    return code, summary


def collect_summary(run: GraphRun, children: list[Child], wall: float) -> dict:
    out: dict = {"system": run.system, "run_dir": str(run.run_dir), "wall_time_s": wall,
                 "nodes": {}}
    for c in children:
        entry = {"exit_code": c.exit_code}
        if c.summary_path.exists():
            try:
                entry.update(json.loads(c.summary_path.read_text()))
            except json.JSONDecodeError as exc:
                entry["summary_error"] = str(exc)
        out["nodes"][c.name] = entry
    plant = out["nodes"].get("plant", {})
    if "x_final" in plant:
        err = np.array(plant["x_final"]) - np.array(plant["goal"])
        out["final_error"] = err.tolist()
        out["final_distance"] = float(np.linalg.norm(err))
    if run.record and (run.run_dir / "run.mcap").exists():
        out["bag"] = str(run.run_dir / "run.mcap")
    rec = out["nodes"].get("recorder", {})
    if "per_topic" in rec:
        out["recording"] = recording_check(out["nodes"], rec["per_topic"])
    return out


def recording_check(nodes: dict, recorded: dict[str, int]) -> dict:
    """Published (from the nodes' own counters) vs recorded, per topic."""
    plant = nodes.get("plant", {})
    stab = nodes.get("kinematic_stabilizer", {})
    trk = nodes.get("adaptive_tracker", {})
    states = plant.get("states_published")
    published = {
        "/clock": states if plant.get("mode") == "lockstep" else 0,
        "/joint_states": states,
        "/odom": states,
        "/desired_velocity": stab.get("published_total"),
        "/effort_controller/commands": trk.get("commands"),
        "/adaptive_tracker/diagnostics": trk.get("diagnostics_published"),
    }
    table = {}
    for topic, n in published.items():
        got = recorded.get(topic, 0)
        table[topic] = {"published": n, "recorded": got,
                        "dropped": None if n is None else n - got}
    dropped = [t["dropped"] for t in table.values() if t["dropped"] is not None]
    return {"per_topic": table, "dropped": sum(dropped) if dropped else None}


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
                     f"{p.get('command_timeouts', 0)} timeouts")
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
    for name, n in summary["nodes"].items():
        if n.get("exit_code") not in (0, None):
            lines.append(f"node {name:<13} exit code {n.get('exit_code')}")
    return "\n".join(lines)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="graph", description=__doc__.split("\n\n")[0])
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
    ap.add_argument("--domain-id", type=int, default=None)
    ap.add_argument("--quiet", action="store_true")
    ap.add_argument("--timeout", type=float, default=0.0, help="wall-clock limit, s")
    return ap.parse_args(argv)


def graph_run_from_args(ns: argparse.Namespace) -> GraphRun:
    overrides = list(ns.overrides)
    for ov in overrides:
        if ":=" not in ov:
            raise SystemExit(f"graph: malformed override {ov!r}: expected NAME:=VALUE")
    if ns.mode:
        overrides.append(f"mode:={ns.mode}")
    if ns.t_final is not None:
        overrides.append(f"t_final:={ns.t_final}")
    params = ns.params_file or CONFIG_DIR / f"{ns.system}.yaml"
    if not params.exists():
        raise SystemExit(f"graph: params file {params} does not exist")
    overrides.insert(0, f"system:={ns.system}")
    run_dir = ns.run_dir or Path("runs") / time.strftime(f"%Y%m%d-%H%M%S-{ns.system}")
    return GraphRun(system=ns.system, run_dir=run_dir, params_file=params, overrides=overrides,
                    record=not ns.no_record, domain_id=ns.domain_id, quiet=ns.quiet,
                    timeout=ns.timeout)


def main(argv: list[str] | None = None) -> None:
    run = graph_run_from_args(parse_args(argv))
    code, summary = run_graph(run)
    print(format_summary(summary), flush=True)
    raise SystemExit(code)


if __name__ == "__main__":
    main()
