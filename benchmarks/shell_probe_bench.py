"""What compiled controller shells would buy the three-process graph, measured.

The graph's three-process figures (results/graph.md: lockstep against the relay,
realtime CPU) are bound by the Python nodes' per-message shells (decode, checks,
pairing, fill, encode, the executor and a Python wake-up per message), not by the
laws (~1 us compiled). This bench replaces the stabilizer, the tracker or both by the
rclcpp probes of ``benchmarks/probes/rclcpp_shells`` (the same topics, types, QoS,
checks and pairing, v_d = 0 and zero effort in place of the laws: the robot is held)
and runs the graph beside the Python nodes and the relays, interleaved:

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
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from graph_bench import relay_benchmark, spread  # noqa: E402

PROBE = ROOT / "benchmarks" / "probes" / "rclcpp_shells"
CONFIG = ROOT / "src" / "nh_bringup" / "config" / "two_wheel.yaml"
NH = str(ROOT / "nh")
#: which controllers run as rclcpp probes: (stabilizer, tracker)
VARIANTS = (("python", "python"), ("rclcpp", "python"), ("rclcpp", "rclcpp"))
#: node name, package, script, probe role
CONTROLLERS = (("kinematic_stabilizer", "nh_kinematic_stabilizer", "stabilizer_node",
                "stabilizer"),
               ("adaptive_tracker", "nh_adaptive_tracker", "tracker_node", "tracker"))
TICK = os.sysconf("SC_CLK_TCK")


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


def _tree(pid: int) -> list[int]:
    """pid and its descendants (the ./nh and ros2 wrappers exec, but be sure)."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    parent = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(parent, []).append(int(entry))
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        todo += children.get(p, [])
    return out


def _cpu_s(pid: int) -> float:
    total = 0
    for p in _tree(pid):
        try:
            with open(f"/proc/{p}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        total += int(fields[11]) + int(fields[12])
    return total / TICK


def graph_run(variant: tuple[str, str], mode: str, seconds: float, domain_id: int,
              executable: Path, run_dir: Path) -> dict:
    """One three-process graph run; the plant's summary and each process's CPU."""
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain_id), "NH_ROS_BACKEND": "dds",
           "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    t_final = seconds + 6.0  # realtime: 6 s to settle before the window

    def ros_args(node: str) -> list[str]:
        return ["--ros-args", "--params-file", str(CONFIG), "-p", f"{node}:mode:={mode}",
                "-p", f"{node}:t_final:={t_final}",
                "-p", f"{node}:summary_file:={run_dir / node}.json"]

    procs: dict[str, subprocess.Popen] = {}
    for (node, pkg, script, role), kind in zip(CONTROLLERS, variant, strict=True):
        log = open(run_dir / f"{node}.log", "w")  # noqa: SIM115 - closed with the run
        if kind == "python":
            cmd = [NH, "run", pkg, script, *ros_args(node)]
        else:
            setup = executable.parents[3] / "setup.bash"
            cmd = [NH, "ros2", "--quiet", "bash", "-c",
                   f"source {setup} && exec {executable} {role} " + " ".join(ros_args(node))]
        procs[node] = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=log)
    plant_log = open(run_dir / "plant.log", "w")  # noqa: SIM115
    procs["plant"] = subprocess.Popen(
        [NH, "run", "nh_plant", "plant_node", *ros_args("plant"),
         "-p", "plant:expected_subscribers:=2", "-p", "plant:expected_clock_subscribers:=0"],
        env=env, stdout=subprocess.DEVNULL, stderr=plant_log)
    cpu: dict[str, float] = {}
    try:
        if mode == "realtime":
            time.sleep(6.0)
            before = {n: _cpu_s(p.pid) for n, p in procs.items()}
            t0 = time.monotonic()
            time.sleep(seconds)
            wall = time.monotonic() - t0
            cpu = {n: (_cpu_s(p.pid) - before[n]) / wall for n, p in procs.items()}
        procs["plant"].wait(timeout=t_final + 300)
    finally:
        for p in procs.values():  # the controllers outlive the plant: stop them
            if p.poll() is None:
                for pid in reversed(_tree(p.pid)):
                    try:
                        os.kill(pid, signal.SIGINT)
                    except OSError:
                        pass
        for p in procs.values():
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
    summary = json.loads((run_dir / "plant.json").read_text())
    out = {"steps_per_s": summary["steps_per_s"], "steps": summary["steps"],
           "missed_fraction": summary.get("missed_deadline_fraction"),
           "latency_p99_ms": (summary.get("latency_ms") or {}).get("p99")}
    if cpu:
        out["cpu"] = cpu
        out["cpu_total"] = sum(cpu.values())
    return out


def label(variant: tuple[str, str]) -> str:
    names = [f"{what} {kind}" for what, kind in zip(("stabilizer", "tracker"), variant,
                                                    strict=True)]
    return ", ".join(names)


def run_all(repeats: int, seconds: float, executable: Path) -> dict:
    """Relays and every variant in both modes, ``repeats`` times interleaved."""
    base = 150 + os.getpid() % 20
    relays: dict[str, list[float]] = {"ring": [], "graph": []}
    runs: dict[str, dict[str, list[dict]]] = {
        mode: {label(v): [] for v in VARIANTS} for mode in ("lockstep", "realtime")}
    for _ in range(repeats):
        for topology, loops in relays.items():
            loops.append(relay_benchmark(domain_id=base, topology=topology)["loops_per_s"])
        for mode in ("lockstep", "realtime"):
            for i, variant in enumerate(VARIANTS):
                with tempfile.TemporaryDirectory() as tmp:
                    runs[mode][label(variant)].append(
                        graph_run(variant, mode, seconds, base + 1 + i, executable, Path(tmp)))
    return {"repeats": repeats, "seconds": seconds, "relays": relays, "runs": runs}


def report(r: dict) -> str:
    """Markdown: each figure min / median / max over the repeats (ratios repeat by repeat)."""

    def fmt(values: list[float], scale: float = 1.0, digits: int = 0) -> str:
        s = spread([v * scale for v in values])
        return " / ".join(f"{s[k]:.{digits}f}" for k in ("min", "median", "max"))

    lines = [
        "## Compiled controller shells (rclcpp probes) in the three-process graph",
        "",
        f"`benchmarks/shell_probe_bench.py`: {r['repeats']} interleaved repeats, two-wheel "
        "robot, plant = the Python simulator on the runtime (dds), controllers as named "
        "(python = the shipped nodes on the runtime; rclcpp = `benchmarks/probes/"
        "rclcpp_shells`, the same topics, checks and pairing with zero in place of the "
        "laws); min / median / max.",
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
        lines.append(f"| lockstep, {name}: steps/s | {fmt(steps)}; {fmt(ring, 100)} % of the "
                     f"ring relay (target >= 70 %), {fmt(graph, 100)} % of the graph relay |")
    for name, runs in r["runs"]["realtime"].items():
        per = {n: [run["cpu"][n] for run in runs] for n in runs[0]["cpu"]}
        split = ", ".join(f"{n} {fmt(v, 1, 3)}" for n, v in per.items())
        missed = [run["missed_fraction"] or 0.0 for run in runs]
        p99 = [run["latency_p99_ms"] or float("nan") for run in runs]
        lines.append(f"| realtime 500 Hz, {name}: cores | "
                     f"{fmt([run['cpu_total'] for run in runs], 1, 2)} (target < 0.5; "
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
