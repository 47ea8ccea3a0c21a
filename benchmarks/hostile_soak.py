"""Realtime soak under attack: the graph beside hostile publishers, against an unattacked run.

    ./nh python benchmarks/hostile_soak.py [--minutes 5] [--rate 1000]

Runs the two-wheel realtime graph (three processes, no recorder) for ``--minutes``
twice from the same start: once alone and once while separate processes
(``tests/reliability/hostile_publisher.py``) publish a mix of hostile messages at
``--rate`` Hz in all: states with hostile stamps (far future, an hour old, negative,
zero), states and desired velocities with 1e308 values, and [1e308, -1e308] effort
commands. The plant runs with ``command_limit_policy: reject`` (out-of-limit
commands are refused, not clipped: a clipped rogue command would still steer the
robot). It prints and writes (``results/hostile_soak.{json,md}``) the final
distance of both runs (the attacked one should be within 2x), every node's
rejection counters, peak memory and log sizes (bounded logs: rejections are logged
at most once a second per reason).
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

from nh_bringup.graph_config import CONFIG_DIR, GraphRun
from nh_bringup.graph_supervisor import run_graph

ROOT = Path(__file__).resolve().parents[1]
HOSTILE = ROOT / "tests" / "reliability" / "hostile_publisher.py"
MODES = ("stamps", "huge", "commands")


def _total(rejected: object) -> int:
    """A node's rejection count, whether it reports a total or counts per reason."""
    if isinstance(rejected, dict):
        return int(sum(rejected.values()))
    return int(rejected or 0)


def _run(seconds: float, domain_id: int, run_dir: Path, rate: float | None) -> dict:
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain_id), "NH_ROS_BACKEND": "dds",
           "PYTHONPATH": os.pathsep.join([str(HOSTILE.parent),
                                          os.environ.get("PYTHONPATH", "")])}
    attackers = []
    if rate:
        # The attackers run a little longer than the graph: the whole run is attacked.
        attackers = [subprocess.Popen([sys.executable, str(HOSTILE), mode, str(seconds + 30),
                                       str(rate / len(MODES))], env=env,
                                      stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                      text=True) for mode in MODES]
    run = GraphRun(system="two_wheel", run_dir=run_dir, params_file=CONFIG_DIR /
                   "two_wheel.yaml", overrides=["system:=two_wheel", "mode:=realtime",
                                                f"t_final:={seconds}",
                                                "plant:command_limit_policy:=reject"],
                   record=False, quiet=True, timeout=seconds + 300, domain_id=domain_id)
    try:
        code, summary = run_graph(run)
    finally:
        sent = {}
        for mode, proc in zip(MODES, attackers, strict=False):  # none when calm
            proc.kill()  # its lines are flushed as printed; nothing else is needed of it
            out = proc.communicate(timeout=30)[0]
            sent[mode] = out.strip().splitlines()[-1] if out.strip() else ""
    nodes = summary["nodes"]
    return {
        "exit_code": code, "final_distance": summary.get("final_distance"),
        "attack": sent,
        "rejected": {name: _total(n.get("rejected")) for name, n in nodes.items()},
        "rejected_by_reason": {name: n.get("rejected_by_reason") or n.get("rejected")
                               for name, n in nodes.items()},
        "rejected_commands": nodes.get("plant", {}).get("rejected_commands"),
        "out_of_limit_commands": nodes.get("plant", {}).get("out_of_limit_commands"),
        "max_rss_mb": {name: n.get("max_rss_mb") for name, n in nodes.items()},
        "log_bytes": {p.name: p.stat().st_size for p in sorted(run_dir.glob("*.log"))},
        "steps": nodes.get("plant", {}).get("steps"),
        "late_commands": nodes.get("plant", {}).get("late_commands"),
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=5.0)
    ap.add_argument("--rate", type=float, default=1000.0, help="hostile messages per second")
    ap.add_argument("--out", type=Path, default=ROOT / "results")
    ns = ap.parse_args(argv)
    seconds = 60.0 * ns.minutes
    base = 150 + os.getpid() % 20
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.monotonic()
        calm = _run(seconds, base, Path(tmp) / "calm", None)
        attacked = _run(seconds, base + 1, Path(tmp) / "attacked", ns.rate)
        wall = time.monotonic() - t0
    ratio = (attacked["final_distance"] / calm["final_distance"]
             if calm["final_distance"] else float("inf"))
    result = {"minutes": ns.minutes, "rate_hz": ns.rate, "wall_s": wall, "calm": calm,
              "attacked": attacked, "distance_ratio": ratio}
    lines = [
        f"two-wheel realtime graph, {ns.minutes:g} min, hostile mix of {', '.join(MODES)} "
        f"at {ns.rate:g} Hz in all",
        "",
        "| run | exit | final distance | rejected (stabilizer / tracker) | plant: rejected "
        "commands | peak RSS MB (plant / stabilizer / tracker) | log bytes |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, r in (("unattacked", calm), ("attacked", attacked)):
        rej = r["rejected"]
        rss = r["max_rss_mb"]
        lines.append(
            f"| {name} | {r['exit_code']} | {r['final_distance']:.3g} | "
            f"{rej.get('kinematic_stabilizer')} / {rej.get('adaptive_tracker')} | "
            f"{r['rejected_commands']} | "
            f"{rss.get('plant', 0):.0f} / {rss.get('kinematic_stabilizer', 0):.0f} / "
            f"{rss.get('adaptive_tracker', 0):.0f} | {sum(r['log_bytes'].values())} |")
    lines += ["", f"attacked / unattacked final distance: {ratio:.2f} (target <= 2)"]
    report = "\n".join(lines)
    print(report)
    ns.out.mkdir(parents=True, exist_ok=True)
    (ns.out / "hostile_soak.json").write_text(json.dumps(result, indent=2))
    (ns.out / "hostile_soak.md").write_text("## Realtime soak under attack\n\n" + report + "\n")


if __name__ == "__main__":
    main()
