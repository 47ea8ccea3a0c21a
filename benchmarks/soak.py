"""Soak benchmark: one long real-time graph run, watched for slow degradation.

``./nh python benchmarks/soak.py --minutes 10`` runs plant, stabilizer and
tracker (realtime mode, the system's shipped params) for that long and
reports what a short run cannot show:

- memory growth per node: RSS sampled every ``--sample`` seconds (psutil);
  growth from the end of the warm-up (first minute) to the end, and the
  slope of a least-squares line through the post-warm-up samples (MB/h);
- latency drift: state -> command latency p50/p99 per minute (the plant's
  ``stats_window`` statistics), and the change from the first to the last
  full minute;
- late commands, missed deadlines and command timeouts per minute;
- drops: messages one node published that the next did not use
  (plant states vs stabilizer outputs vs tracker commands vs commands the
  plant received), unpaired halves, malformed samples and stale periods.

Writes ``results/soak.json`` and ``results/soak.md``. A benchmark, not a
test: it asserts nothing; the numbers go into the README.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
import psutil
from nh_bringup.graph_config import CONFIG_DIR, GraphRun
from nh_bringup.graph_processes import start_child, stop_children
from nh_bringup.graph_summary import collect_summary

WARMUP_S = 60.0


def _rss_mb(proc: psutil.Process) -> float | None:
    try:
        return proc.memory_info().rss / 2**20
    except (psutil.NoSuchProcess, psutil.AccessDenied):
        return None


def _memory_report(samples: dict[str, list[tuple[float, float]]], warmup: float) -> dict:
    out = {}
    for name, pts in samples.items():
        if not pts:
            continue
        t = np.array([p[0] for p in pts])
        rss = np.array([p[1] for p in pts])
        post = t >= min(warmup, t[-1] * 0.5)
        tp, rp = t[post], rss[post]
        slope = float(np.polyfit(tp, rp, 1)[0] * 3600.0) if tp.size >= 3 else float("nan")
        out[name] = {
            "rss_first_mb": float(rss[0]),
            "rss_after_warmup_mb": float(rp[0]),
            "rss_end_mb": float(rss[-1]),
            "rss_max_mb": float(rss.max()),
            "growth_after_warmup_mb": float(rp[-1] - rp[0]),
            "slope_mb_per_hour": slope,
            "samples": len(pts),
        }
    return out


def _latency_report(windows: list[dict]) -> dict:
    full = [w for w in windows if "latency_ms" in w and w.get("duration_s", 0) >= 30]
    per_minute = [{
        "minute": i + 1,
        "p50_ms": w["latency_ms"]["p50"],
        "p99_ms": w["latency_ms"]["p99"],
        "max_ms": w["latency_ms"]["max"],
        "steps": w["steps"],
        "late_commands": w["late_commands"],
        "missed_deadlines": w["missed_deadlines"],
        "command_timeouts": w["command_timeouts"],
    } for i, w in enumerate(full)]
    out: dict = {"per_minute": per_minute}
    if len(per_minute) >= 2:
        p50 = np.array([m["p50_ms"] for m in per_minute])
        p99 = np.array([m["p99_ms"] for m in per_minute])
        minutes = np.arange(1, len(per_minute) + 1)
        out["p50_drift_ms"] = float(p50[-1] - p50[0])
        out["p99_drift_ms"] = float(p99[-1] - p99[0])
        out["p50_slope_ms_per_min"] = float(np.polyfit(minutes, p50, 1)[0])
        out["p99_slope_ms_per_min"] = float(np.polyfit(minutes, p99, 1)[0])
    return out


def _drops(nodes: dict) -> dict:
    plant = nodes.get("plant", {})
    stab = nodes.get("kinematic_stabilizer", {})
    trk = nodes.get("adaptive_tracker", {})
    states = plant.get("states_published", 0)
    v_d = stab.get("published_total", 0)
    cmds = trk.get("commands", 0)
    stale_cmds = trk.get("stale_commands", 0)
    return {
        "states_published": states,
        "states_without_v_d": states - v_d - stab.get("stale", 0),
        "stabilizer_stale_states": stab.get("stale", 0),
        "v_d_published": v_d,
        "v_d_without_command": v_d - (cmds - stale_cmds),
        "commands_published": cmds,
        "commands_not_received": cmds - plant.get("commands_received", 0),
        "unpaired_stabilizer": stab.get("unpaired", 0),
        "unpaired_tracker": trk.get("unpaired", 0),
        "decode_errors": sum(n.get("decode_errors", 0) for n in nodes.values()),
        "rejected": {"plant": plant.get("rejected_commands", 0),
                     "stabilizer": stab.get("rejected_total", 0),
                     "tracker": trk.get("rejected", 0)},
        "tracker_stale_events": trk.get("stale_events", 0),
        "stabilizer_stale_events": stab.get("stale_events", 0),
        "command_timeouts": plant.get("command_timeouts", 0),
    }


def run_soak(minutes: float, system: str, run_dir: Path, sample: float,
             domain_id: int | None, record: bool) -> dict:
    run_dir.mkdir(parents=True, exist_ok=True)
    t_final = minutes * 60.0
    run = GraphRun(system=system, run_dir=run_dir, params_file=CONFIG_DIR / f"{system}.yaml",
                   overrides=[f"system:={system}", "mode:=realtime", f"t_final:={t_final}",
                              "stats_window:=60.0"],
                   record=record, quiet=True, domain_id=domain_id)
    env = dict(os.environ)
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    children = []
    started = time.monotonic()
    failure = ""
    samples: dict[str, list[tuple[float, float]]] = {}
    cpu: dict[str, float] = {}
    try:
        if record:
            from nh_bringup.graph_supervisor import write_run_metadata

            write_run_metadata(run)
        for nodes in run.processes():
            children.append(start_child(run, nodes, env))
        procs = {c.name: psutil.Process(c.proc.pid) for c in children}
        samples = {name: [] for name in procs}
        plant = next(c for c in children if "plant" in c.nodes)
        next_sample = time.monotonic()
        next_print = time.monotonic() + 60.0
        deadline = started + t_final + 120.0
        while True:
            now = time.monotonic()
            if now >= next_sample:
                next_sample += sample
                for name, proc in procs.items():
                    rss = _rss_mb(proc)
                    if rss is not None and rss > 1.0:  # (0 while the child execs)
                        samples[name].append((now - started, rss))
                        try:
                            times = proc.cpu_times()
                            cpu[name] = times.user + times.system
                        except psutil.Error:
                            pass
            if now >= next_print:
                next_print += 60.0
                line = ", ".join(f"{n} {s[-1][1]:.1f} MB" for n, s in samples.items() if s)
                print(f"[soak] {(now - started) / 60:.1f} min: {line}", flush=True)
            dead = [c for c in children if c.proc.poll() is not None]
            if plant in dead and plant.proc.returncode == 0:
                break
            bad = [c for c in dead if c is not plant or c.proc.returncode != 0]
            if bad:
                failure = f"node '{bad[0].name}' died (exit code {bad[0].proc.returncode})"
                break
            if now > deadline:
                failure = "plant did not reach t_final in time"
                break
            time.sleep(0.5)
    except KeyboardInterrupt:
        failure = "interrupted"
    finally:
        stop_children([c for c in children if c.name != "recorder"])
        stop_children([c for c in children if c.name == "recorder"])
    summary = collect_summary(run, children, time.monotonic() - started)
    nodes = summary["nodes"]
    plant_s = nodes.get("plant", {})
    result = {
        "system": system,
        "minutes": minutes,
        "wall_s": summary["wall_time_s"],
        "failure": failure or None,
        "machine": {"cpus": os.cpu_count(), "load_avg_end": list(os.getloadavg())},
        "memory": _memory_report(samples, WARMUP_S),
        "cpu_s": cpu,
        "latency": _latency_report(plant_s.get("windows", [])),
        "overall": {
            "steps": plant_s.get("steps"),
            "t_sim": plant_s.get("t_sim"),
            "latency_ms": plant_s.get("latency_ms"),
            "period_ms": plant_s.get("period_ms"),
            "late_commands": plant_s.get("late_commands"),
            "missed_deadlines": plant_s.get("missed_deadlines"),
            "missed_deadline_fraction": plant_s.get("missed_deadline_fraction"),
            "command_timeouts": plant_s.get("command_timeouts"),
            "final_distance": summary.get("final_distance"),
            "final_rho": nodes.get("kinematic_stabilizer", {}).get("last_rho"),
        },
        "drops": _drops(nodes),
    }
    if "recording" in summary:
        result["recording"] = summary["recording"]
    return result


def _fmt(v: object, spec: str = ".3f") -> str:
    return format(v, spec) if isinstance(v, int | float) else str(v)


def format_markdown(r: dict) -> str:
    lines = [f"# Soak: {r['system']}, {r['minutes']:g} min real time", ""]
    if r["failure"]:
        lines += [f"**FAILED:** {r['failure']}", ""]
    lines += [f"Machine: {r['machine']['cpus']} CPUs, load average at the end "
              f"{', '.join(f'{a:.2f}' for a in r['machine']['load_avg_end'])}.", "",
              "## Memory (RSS)", "",
              "| node | first MB | after warm-up MB | end MB | growth after warm-up MB "
              "| slope MB/h |", "|---|---|---|---|---|---|"]
    for name, m in r["memory"].items():
        lines.append(f"| {name} | {m['rss_first_mb']:.1f} | {m['rss_after_warmup_mb']:.1f} | "
                     f"{m['rss_end_mb']:.1f} | {m['growth_after_warmup_mb']:+.2f} | "
                     f"{m['slope_mb_per_hour']:+.2f} |")
    lat = r["latency"]
    lines += ["", "## State -> command latency per minute", "",
              "| minute | p50 ms | p99 ms | max ms | late commands | missed deadlines "
              "| timeouts |", "|---|---|---|---|---|---|---|"]
    for m in lat["per_minute"]:
        lines.append(f"| {m['minute']} | {m['p50_ms']:.3f} | {m['p99_ms']:.3f} | "
                     f"{m['max_ms']:.1f} | {m['late_commands']} | {m['missed_deadlines']} | "
                     f"{m['command_timeouts']} |")
    if "p99_drift_ms" in lat:
        lines += ["", f"Drift first -> last minute: p50 {lat['p50_drift_ms']:+.3f} ms, "
                  f"p99 {lat['p99_drift_ms']:+.3f} ms (slopes {lat['p50_slope_ms_per_min']:+.4f}"
                  f" and {lat['p99_slope_ms_per_min']:+.4f} ms/min)."]
    o = r["overall"]
    lines += ["", "## Whole run", "",
              f"- steps {o['steps']} ({_fmt(o['t_sim'], '.1f')} s simulated), final distance "
              f"to goal {_fmt(o['final_distance'], '.3e')}, "
              f"final rho {_fmt(o['final_rho'], '.3e')}",
              f"- latency {o['latency_ms']}", f"- plant period {o['period_ms']}",
              f"- late commands {o['late_commands']}, missed deadlines {o['missed_deadlines']} "
              f"({_fmt(o['missed_deadline_fraction'], '.2%')}), command timeouts "
              f"{o['command_timeouts']}", "", "## Drops", ""]
    for k, v in r["drops"].items():
        lines.append(f"- {k}: {v}")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="soak", description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--system", default="two_wheel",
                    choices=("two_wheel", "car", "hopping", "space"))
    ap.add_argument("--out", type=Path, default=Path("results"))
    ap.add_argument("--sample", type=float, default=5.0, help="RSS sampling period, s")
    ap.add_argument("--domain-id", type=int, default=None)
    ap.add_argument("--record", action="store_true", help="also run the MCAP recorder")
    ap.add_argument("--run-dir", type=Path, default=None,
                    help="node logs and summaries (default runs/soak-<time>)")
    ns = ap.parse_args(argv)
    ns.out.mkdir(parents=True, exist_ok=True)
    run_dir = ns.run_dir or Path("runs") / time.strftime(f"soak-%Y%m%d-%H%M%S-{ns.system}")
    result = run_soak(ns.minutes, ns.system, run_dir, ns.sample, ns.domain_id, ns.record)
    result["run_dir"] = str(run_dir)
    (ns.out / "soak.json").write_text(json.dumps(result, indent=2))
    md = format_markdown(result)
    (ns.out / "soak.md").write_text(md)
    print(md, flush=True)
    raise SystemExit(1 if result["failure"] else 0)


if __name__ == "__main__":
    sys.exit(main())
