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

Plus what the machine itself allows, measured in the same run (the figures
above are only meaningful next to it):

- ``machine``: a bare Python loop sleeping to 500 Hz deadlines, counted
  exactly as the plant counts missed deadlines, with its CPU per wake-up;
  and a busy loop that records every gap over 1 ms (the virtual CPU was
  not running: no program can meet a deadline then).
- ``relay`` once more with all three processes on one CPU (wake-ups
  without cross-CPU interrupts), and a node with only a 100 Hz timer
  (the issue's yardstick: stock rclpy needs about 16% of a core for it).

Usage: ``./nh python -m nh_bringup.graph_bench [--seconds 20] [--json FILE]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from nh_bringup.graph import CONFIG_DIR, GraphRun, run_graph

RING = ("relay_a", "relay_b", "relay_c")


def _relay_role(role: str, loops: int) -> None:
    """One process of the ring (run as ``python -m nh_bringup.graph_bench --relay ROLE``)."""
    from nh_dds_runtime.seam import Node, QoSProfile, import_message, rclpy

    joint_state = import_message("sensor_msgs/msg/JointState")
    rclpy.init(args=[])
    node = Node(role)
    i = RING.index(role)
    qos = QoSProfile(depth=100)
    pub = node.create_publisher(joint_state, f"/ring{(i + 1) % 3}", qos)
    state = {"n": 0, "t0": 0.0, "done": False}
    msg = joint_state()
    msg.name = ["a", "b"]
    msg.position, msg.velocity, msg.effort = [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]

    def on_msg(m) -> None:
        if role == "relay_a":
            state["n"] += 1
            if state["n"] >= loops:
                state["done"] = True
                return
        pub.publish(m)

    node.create_subscription(joint_state, f"/ring{i}", on_msg, qos)
    deadline = time.monotonic() + 20.0
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    if role == "relay_a":
        time.sleep(1.0)  # let the whole ring match
        state["t0"] = time.perf_counter()
        pub.publish(msg)
        while not state["done"]:
            rclpy.spin_once(node, timeout_sec=1.0)
        elapsed = time.perf_counter() - state["t0"]
        print(json.dumps({"loops": loops, "seconds": elapsed, "loops_per_s": loops / elapsed}))
    else:
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.5)
            if time.monotonic() > deadline + 120:
                break
    node.destroy_node()
    rclpy.try_shutdown()


def relay_benchmark(loops: int = 5000, domain_id: int = 210,
                    cpus: set[int] | None = None) -> dict:
    """Round trips per second of the three-hop ring (the lockstep transport limit),
    optionally with all three processes pinned to ``cpus``."""
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain_id)}
    cmd = [sys.executable, "-m", "nh_bringup.graph_bench", "--relay"]

    def pin() -> None:
        if cpus:
            os.sched_setaffinity(0, cpus)

    others = [subprocess.Popen([*cmd, r, str(loops)], env=env, preexec_fn=pin)
              for r in RING[1:]]
    try:
        out = subprocess.run([*cmd, RING[0], str(loops)], env=env, capture_output=True,
                             text=True, timeout=300, preexec_fn=pin)
    finally:
        for p in others:
            p.terminate()
            p.wait(timeout=10)
    return json.loads(out.stdout.strip().splitlines()[-1])


def machine_floor(seconds: float = 3.0, hz: float = 500.0) -> dict:
    """What any 500 Hz program gets from this machine (module docstring, ``machine``)."""
    dt = 1.0 / hz
    # 1. Sleep to each deadline; count periods skipped the way the plant does
    #    (a wake-up more than half a period late skips the periods in between).
    start = time.monotonic()
    cpu0 = time.process_time()
    k = missed = wakes = 0
    while k * dt < seconds:
        time.sleep(max(0.0, start + (k + 1) * dt - time.monotonic()))
        wakes += 1
        due = int((time.monotonic() - start) / dt + 0.5)
        if due > k + 1:
            missed += due - k - 1
        k = max(k + 1, due)
    cpu_per_wake = (time.process_time() - cpu0) / wakes
    # 2. Gaps in a busy loop: time the virtual CPU was not running this process.
    gaps = []
    t_end = time.monotonic() + seconds
    last = time.monotonic()
    while last < t_end:
        now = time.monotonic()
        if now - last > 1e-3:
            gaps.append(now - last)
        last = now
    return {"sleep_loop_missed_deadlines": missed, "sleep_loop_periods": k,
            "sleep_loop_missed_fraction": missed / k, "cpu_per_wake_us": cpu_per_wake * 1e6,
            "stalls_over_1ms_per_s": len(gaps) / seconds,
            "stall_max_ms": max(gaps, default=0.0) * 1e3}


def _timer_node(hz: float, seconds: float) -> None:
    """A node with one empty timer (run as ``--timer-node HZ``); prints its CPU use."""
    from nh_dds_runtime.seam import Node, rclpy

    rclpy.init(args=[])
    node = Node("timer_only")
    node.create_timer(1.0 / hz, lambda: None)
    for _ in range(20):  # settle (first wait, discovery traffic)
        rclpy.spin_once(node, timeout_sec=0.01)
    cpu0, wall0 = time.process_time(), time.monotonic()
    while time.monotonic() < wall0 + seconds:
        rclpy.spin_once(node, timeout_sec=0.1)
    fraction = (time.process_time() - cpu0) / (time.monotonic() - wall0)
    print(json.dumps({"hz": hz, "cpu_fraction": fraction}))
    node.destroy_node()
    rclpy.try_shutdown()


def timer_node_cpu(hz: float = 100.0, seconds: float = 5.0, domain_id: int = 211) -> float:
    """CPU fraction of a node that only runs an empty ``hz`` timer."""
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain_id)}
    out = subprocess.run([sys.executable, "-m", "nh_bringup.graph_bench", "--timer-node",
                          str(hz), str(seconds)], env=env, capture_output=True, text=True,
                         timeout=120, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])["cpu_fraction"]


def graph_benchmark(mode: str, seconds: float, domain_id: int) -> dict:
    """One graph run (two-wheel robot, no recorder) and the figures of its summary."""
    with tempfile.TemporaryDirectory() as tmp:
        run = GraphRun(system="two_wheel", run_dir=Path(tmp), params_file=CONFIG_DIR /
                       "two_wheel.yaml", overrides=["system:=two_wheel", f"mode:={mode}",
                                                    f"t_final:={seconds}"],
                       record=False, quiet=True, timeout=600.0, domain_id=domain_id)
        code, summary = run_graph(run)
    plant = summary["nodes"]["plant"]
    # Steady state: from each node's first step, without start-up (imports, discovery).
    cpu = {name: round(node.get("active_cpu_fraction") or node.get("cpu_fraction", 0.0), 4)
           for name, node in summary["nodes"].items()}
    out = {"exit_code": code, "steps": plant.get("steps"), "wall_s": plant.get("wall_time_s"),
           "steps_per_s": plant.get("steps_per_s"),
           "real_time_factor": plant.get("real_time_factor"),
           "cpu_fraction_per_node": cpu, "cpu_fraction_total": round(sum(cpu.values()), 4)}
    if mode == "realtime":
        out.update({
            "latency_ms": plant.get("latency_ms"),
            "period_ms": plant.get("period_ms"),
            "missed_deadlines": plant.get("missed_deadlines"),
            "missed_deadline_fraction": plant.get("missed_deadline_fraction"),
            "late_commands": plant.get("late_commands"),
            "late_command_fraction": plant.get("late_commands", 0) / max(plant.get("steps", 1), 1),
        })
    return out


def run_all(seconds: float = 20.0) -> dict:
    base = 200 + os.getpid() % 20
    machine = machine_floor(3.0 if seconds >= 10 else 1.0)
    relay = relay_benchmark(domain_id=base)
    one_cpu = {min(os.sched_getaffinity(0))} if hasattr(os, "sched_getaffinity") else None
    relay_one_cpu = relay_benchmark(domain_id=base, cpus=one_cpu)
    timer_cpu = timer_node_cpu(domain_id=base + 3, seconds=5.0 if seconds >= 10 else 2.0)
    lockstep = graph_benchmark("lockstep", seconds, base + 1)
    realtime = graph_benchmark("realtime", seconds, base + 2)
    ratio = lockstep["steps_per_s"] / relay["loops_per_s"] if relay["loops_per_s"] else 0.0
    return {"machine": machine, "relay_three_hop": relay, "relay_one_cpu": relay_one_cpu,
            "timer_node_100hz_cpu": timer_cpu, "lockstep": lockstep, "realtime": realtime,
            "lockstep_vs_relay": ratio}


def report_rows(r: dict) -> list[tuple[str, str]]:
    """(figure, value) rows of :func:`run_all`'s result."""
    lock, rt, relay = r["lockstep"], r["realtime"], r["relay_three_hop"]
    lat, per = rt.get("latency_ms") or {}, rt.get("period_ms") or {}
    m = r["machine"]
    rows = [
        ("machine: bare 500 Hz sleep loop", f"{100 * m['sleep_loop_missed_fraction']:.2f}% "
                                             f"missed deadlines, {m['cpu_per_wake_us']:.0f} us "
                                             "CPU per wake-up"),
        ("machine: vCPU stalls > 1 ms", f"{m['stalls_over_1ms_per_s']:.1f} per s, longest "
                                        f"{m['stall_max_ms']:.1f} ms"),
        ("runtime: node with a 100 Hz timer", f"{100 * r['timer_node_100hz_cpu']:.1f}% of a core"),
        ("raw DDS three-hop relay", f"{relay['loops_per_s']:.0f} loops/s (on one CPU: "
                                    f"{r['relay_one_cpu']['loops_per_s']:.0f})"),
        ("lockstep graph", f"{lock['steps_per_s']:.0f} steps/s = {lock['real_time_factor']:.2f}x "
                           f"real time ({100 * r['lockstep_vs_relay']:.0f}% of the relay)"),
        ("lockstep CPU per node", json.dumps(lock["cpu_fraction_per_node"])),
        ("real-time latency state->command", f"p50 {lat.get('p50', float('nan')):.3f} ms, "
                                             f"p99 {lat.get('p99', float('nan')):.3f} ms"),
        ("real-time plant period", f"mean {per.get('mean', float('nan')):.3f} ms, jitter p99 "
                                   f"{per.get('jitter_p99', float('nan')):.3f} ms"),
        ("missed deadlines", f"{rt.get('missed_deadlines')} "
                             f"({100 * (rt.get('missed_deadline_fraction') or 0):.2f}%)"),
        ("late commands", f"{rt.get('late_commands')} "
                          f"({100 * rt.get('late_command_fraction', 0):.2f}%)"),
        ("real-time CPU per node", json.dumps(rt["cpu_fraction_per_node"])),
        ("real-time CPU, whole graph", f"{rt['cpu_fraction_total']:.2f} cores"),
    ]
    return rows


def format_report(r: dict) -> str:
    rows = report_rows(r)
    width = max(len(a) for a, _ in rows)
    return "\n".join(f"{a:<{width}}  {b}" for a, b in rows)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per run")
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
    result = run_all(ns.seconds)
    print(format_report(result))
    if ns.json:
        ns.json.parent.mkdir(parents=True, exist_ok=True)
        ns.json.write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()


def _bench_section(ctx):  # noqa: ANN001 - BenchContext, imported lazily (no cycle)
    """``./nh bench`` section: the three runs above (shorter with --quick)."""
    from nh_bringup.bench import SectionOutput

    result = run_all(3.0 if ctx.quick else 20.0)
    body = "| figure | value |\n|---|---|\n" + "\n".join(
        f"| {a} | {b} |" for a, b in report_rows(result))
    return SectionOutput(markdown=body, data=result)


def four_system_runs(t_final: float = 60.0, run_root: Path | None = None) -> list[dict]:
    """Each seed system through the recorded lockstep graph, compared with the
    in-process simulator for the same parameters (the README's first table)."""
    import numpy as np

    from nh_bringup.closed_loop import simulate
    from nh_bringup.params import closed_loop_config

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
    from nh_bringup.bench import SectionOutput

    rows = four_system_runs(2.0 if ctx.quick else 60.0)
    head = ("| system | x0 | max abs error at start | at the end | final rho | graph vs "
            "in-process | recorded, dropped |\n|---|---|---|---|---|---|---|\n")
    body = "\n".join(
        f"| {r['system']} | {[round(a, 3) for a in r['x0']]} | {r['max_abs_error_start']:.3g} "
        f"| {r['max_abs_error_final']:.2g} | {r['rho_final']:.2g} | "
        f"{r['graph_vs_in_process']:.1g} | {r['recorded']}, {r['dropped']} |" for r in rows)
    return SectionOutput(markdown=head + body, data={"runs": rows})


def bench_sections() -> list[tuple[str, str, object]]:
    """(name, title, run) of the graph sections of ``./nh bench`` (nh_bringup.bench
    registers them)."""
    return [
        ("graph", "Node graph: lockstep throughput, real-time latency, CPU", _bench_section),
        ("graph_runs", "The four systems through the recorded lockstep graph", _runs_section),
    ]

