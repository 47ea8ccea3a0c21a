"""What compiled controller shells would buy the three-process graph, measured.

The graph's three-process figures (results/graph.md: lockstep against the relay,
realtime CPU) are bound by the Python nodes' per-message shells (decode, checks,
pairing, fill, encode, the executor and a Python wake-up per message), not by the
laws (~1 us compiled). This bench replaces the stabilizer, the tracker or both by the
rclcpp probes of ``benchmarks/probes/rclcpp_shells`` (the same topics, types, QoS,
checks and pairing, v_d = 0 and zero effort in place of the laws: the robot is held),
or composes the two controllers in one process (the Python container against the
probe's ``both``: the robot layout), and runs the graph beside the Python nodes and
the relays, interleaved:

- lockstep (three processes, the plant's steps per second, against the ring relay
  and the graph-topics relay of the same repeat, ``graph_bench.relay_benchmark``);
- realtime 500 Hz (CPU of each process over a steady window, the plant's missed
  deadlines).

The plant stays the Python simulator (on a robot it is the hardware driver). A
probe, not a product: it answers "is a compiled shell the lever?" for the planners.

Usage: ``./nh python benchmarks/shell_probe_bench.py [--repeats 3] [--seconds 10]
[--out results/shell_probe.md]``. Needs a ROS 2 Jazzy with rclcpp and colcon
(``./nh ros2`` finds one); builds the probe into a temporary workspace (~40 s).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from graph_bench import relay_benchmark, spread  # noqa: E402
from nh_bringup.graph_processes import Child, cpu_ticks, stop_children  # noqa: E402

PROBE = ROOT / "benchmarks" / "probes" / "rclcpp_shells"
CONFIG = ROOT / "src" / "nh_bringup" / "config" / "two_wheel.yaml"
NH = str(ROOT / "nh")
#: node name, package, script, probe role
CONTROLLERS = (("kinematic_stabilizer", "nh_kinematic_stabilizer", "stabilizer_node",
                "stabilizer"),
               ("adaptive_tracker", "nh_adaptive_tracker", "tracker_node", "tracker"))


@dataclass(frozen=True)
class Variant:
    """Which controllers are rclcpp probes, and whether the two share a process."""

    stabilizer: str  # "python" (the shipped node) or "rclcpp" (the probe)
    tracker: str
    # the two controllers in one process (the Python container or `shell_probe both`),
    # the plant apart: the README's layout for a robot
    composed: bool = False

    @property
    def kinds(self) -> tuple[str, str]:
        return self.stabilizer, self.tracker

    @property
    def label(self) -> str:
        if self.composed:
            return f"controllers composed, {self.stabilizer}"
        return f"stabilizer {self.stabilizer}, tracker {self.tracker}"


VARIANTS = (Variant("python", "python"), Variant("rclcpp", "python"),
            Variant("rclcpp", "rclcpp"), Variant("python", "python", composed=True),
            Variant("rclcpp", "rclcpp", composed=True))
TICK = os.sysconf("SC_CLK_TCK")  # /proc CPU ticks per second


def build_probe(workspace: Path) -> Path:
    """colcon build of nh_msgs and the probe (Release); the probe's executable."""
    src = workspace / "src"
    src.mkdir(parents=True)
    (src / "nh_msgs").symlink_to(ROOT / "src" / "nh_msgs")
    (src / "probe").symlink_to(PROBE)
    cmd = (f"cd {workspace} && colcon build --cmake-args -DCMAKE_BUILD_TYPE=Release "
           "> build.log 2>&1 || { tail -30 build.log; exit 1; }")
    built = subprocess.run([NH, "ros2", "--quiet", "bash", "-c", cmd], timeout=900)
    if built.returncode:  # ./nh ros2 said why (no Jazzy: exit 3; a failed build: its log)
        raise SystemExit(f"shell_probe_bench: could not build the probe in {workspace} "
                         f"(exit {built.returncode}); it needs a ROS 2 Jazzy with rclcpp")
    return workspace / "install" / "nh_rclcpp_shell_probe" / "lib" / "nh_rclcpp_shell_probe" \
        / "shell_probe"


def graph_run(variant: Variant, mode: str, seconds: float, domain_id: int,
              executable: Path, run_dir: Path) -> dict:
    """One graph run (the plant and the controllers' one or two processes); the plant's
    summary and each process's CPU."""
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain_id), "NH_ROS_BACKEND": "dds",
           "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    t_final = seconds + 6.0  # realtime: 6 s to settle before the window

    def ros_args(*nodes: str) -> list[str]:
        out = ["--ros-args", "--params-file", str(CONFIG)]
        for node in nodes:
            out += ["-p", f"{node}:mode:={mode}", "-p", f"{node}:t_final:={t_final}",
                    "-p", f"{node}:summary_file:={run_dir / node}.json"]
        return out

    def probe(role: str, args: list[str]) -> list[str]:
        setup = executable.parents[3] / "setup.bash"
        return [NH, "ros2", "--quiet", "bash", "-c",
                f"source {setup} && exec {executable} {role} " + " ".join(args)]

    if variant.composed:  # one process: the name its CPU is reported under
        nodes = [node for node, *_ in CONTROLLERS]
        both = ros_args(*nodes)
        commands = {"controllers": [NH, "run", "nh_bringup", "container", *nodes, *both]
                    if variant.stabilizer == "python" else probe("both", both)}
    else:
        commands = {node: [NH, "run", pkg, script, *ros_args(node)] if kind == "python"
                    else probe(role, ros_args(node))
                    for (node, pkg, script, role), kind in zip(CONTROLLERS, variant.kinds,
                                                               strict=True)}
    procs: dict[str, subprocess.Popen] = {}
    logs = contextlib.ExitStack()  # each process's stderr, closed when the run ends
    for name, cmd in commands.items():
        log = logs.enter_context(open(run_dir / f"{name}.log", "w"))
        procs[name] = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=log)
    plant_log = logs.enter_context(open(run_dir / "plant.log", "w"))
    procs["plant"] = subprocess.Popen(
        [NH, "run", "nh_plant", "plant_node", *ros_args("plant"),
         "-p", "plant:expected_subscribers:=2", "-p", "plant:expected_clock_subscribers:=0"],
        env=env, stdout=subprocess.DEVNULL, stderr=plant_log)
    cpu: dict[str, float] = {}
    try:
        if mode == "realtime":
            time.sleep(6.0)
            # (./nh and the ros2 wrapper exec: each pid is the node's process)
            before = {n: cpu_ticks(p.pid) or 0 for n, p in procs.items()}
            t0 = time.monotonic()
            time.sleep(seconds)
            wall = time.monotonic() - t0
            cpu = {n: ((cpu_ticks(p.pid) or 0) - before[n]) / TICK / wall
                   for n, p in procs.items()}
        procs["plant"].wait(timeout=t_final + 300)
    finally:  # the controllers outlive the plant: stopped as the graph runner stops nodes
        stop_children([Child(n, p, run_dir / f"{n}.log", {}) for n, p in procs.items()],
                      grace=30.0)
        logs.close()
    if procs["plant"].returncode != 0 or not (run_dir / "plant.json").exists():
        tail = (run_dir / "plant.log").read_text().splitlines()[-5:]
        raise RuntimeError(f"{variant.label}, {mode}: the plant exited "
                           f"{procs['plant'].returncode} without a summary: " + " | ".join(tail))
    summary = json.loads((run_dir / "plant.json").read_text())
    out = {"steps_per_s": summary["steps_per_s"], "steps": summary["steps"],
           "missed_fraction": summary.get("missed_deadline_fraction"),
           "latency_p99_ms": (summary.get("latency_ms") or {}).get("p99")}
    if cpu:
        out["cpu"] = cpu
        out["cpu_total"] = sum(cpu.values())
    return out


def run_all(repeats: int, seconds: float, executable: Path) -> dict:
    """Relays and every variant in both modes, ``repeats`` times interleaved."""
    base = 150 + os.getpid() % 20
    relays: dict[str, list[float]] = {"ring": [], "graph": []}
    runs: dict[str, dict[str, list[dict]]] = {
        mode: {v.label: [] for v in VARIANTS} for mode in ("lockstep", "realtime")}
    for _ in range(repeats):
        for topology, loops in relays.items():
            loops.append(relay_benchmark(domain_id=base, topology=topology)["loops_per_s"])
        for mode in ("lockstep", "realtime"):
            for i, variant in enumerate(VARIANTS):
                with tempfile.TemporaryDirectory() as tmp:
                    runs[mode][variant.label].append(
                        graph_run(variant, mode, seconds, base + 1 + i, executable, Path(tmp)))
    return {"repeats": repeats, "seconds": seconds, "relays": relays, "runs": runs}


def report(r: dict) -> str:
    """Markdown: each figure min / median / max over the repeats (ratios repeat by repeat)."""

    def fmt(values: list[float], scale: float = 1.0, digits: int = 0) -> str:
        s = spread([v * scale for v in values])
        return " / ".join(f"{s[k]:.{digits}f}" for k in ("min", "median", "max"))

    three = {v.label for v in VARIANTS if not v.composed}  # the targets are theirs
    lines = [
        "## Compiled controller shells (rclcpp probes) in the node graph",
        "",
        f"`benchmarks/shell_probe_bench.py`: {r['repeats']} interleaved repeats, two-wheel "
        "robot, plant = the Python simulator on the runtime (dds) in its own process, "
        "controllers as named (python = the shipped nodes on the runtime; rclcpp = "
        "`benchmarks/probes/rclcpp_shells`, the same topics, checks and pairing with zero in "
        "place of the laws), each in its own process or both in one (\"controllers "
        "composed\": the Python container or the probe's `both`, the robot layout); the "
        "targets are the three-process ones; min / median / max.",
        "",
        "| figure | value |",
        "|---|---|",
        f"| ring relay (three hops, no node code) | {fmt(r['relays']['ring'])} loops/s |",
        f"| relay with the graph's topics | {fmt(r['relays']['graph'])} loops/s |",
    ]
    for name, runs in r["runs"]["lockstep"].items():
        steps = [run["steps_per_s"] for run in runs]
        ring = [s / loops for s, loops in zip(steps, r["relays"]["ring"], strict=True)]
        graph = [s / loops for s, loops in zip(steps, r["relays"]["graph"], strict=True)]
        target = " (target >= 70 %)" if name in three else ""
        lines.append(f"| lockstep, {name}: steps/s | {fmt(steps)}; {fmt(ring, 100)} % of the "
                     f"ring relay{target}, {fmt(graph, 100)} % of the graph relay |")
    for name, runs in r["runs"]["realtime"].items():
        per = {n: [run["cpu"][n] for run in runs] for n in runs[0]["cpu"]}
        split = ", ".join(f"{n} {fmt(v, 1, 3)}" for n, v in per.items())
        missed = [run["missed_fraction"] or 0.0 for run in runs]
        p99 = [run["latency_p99_ms"] or float("nan") for run in runs]
        target = "target < 0.5; " if name in three else ""
        lines.append(f"| realtime 500 Hz, {name}: cores | "
                     f"{fmt([run['cpu_total'] for run in runs], 1, 2)} ({target}"
                     f"{split}); missed {fmt(missed, 100, 2)} %; state -> command p99 "
                     f"{fmt(p99, 1, 2)} ms |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=10.0,
                    help="realtime CPU window; lockstep runs seconds + 6 simulated seconds")
    ap.add_argument("--out", type=Path, help="write the markdown here (and .json beside it)")
    a = ap.parse_args(argv)
    workspace = Path(tempfile.mkdtemp(prefix="nh-shell-probe-"))
    try:
        result = run_all(a.repeats, a.seconds, build_probe(workspace))
    finally:
        shutil.rmtree(workspace, ignore_errors=True)
    text = report(result)
    print(text)
    if a.out:
        a.out.write_text(text)
        a.out.with_suffix(".json").write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
