"""Instructions per composed lockstep step, counted by valgrind: an A/B that noise cannot move.

    ./nh python benchmarks/instructions.py                  # this checkout
    ./nh python benchmarks/instructions.py --tree /tmp/old  # another checkout's src/

Why: this VM's speed swings up to 1.5x between runs a minute apart, which hides a
change of a few percent in whole-graph timings, and it has no hardware counters
(``perf stat`` reads "not supported"). valgrind's callgrind counts every instruction
the container's main thread executes (the one that runs the nodes; Cyclone's threads
are counted apart and left out): a run of ``--long`` steps less one of ``--short``
steps is ``long - short`` steps' worth with start-up taken out. The lockstep graph is
event-driven, but the main thread also runs wall-clock timers, which valgrind's
slowness stretches: the long run repeats to ~0.5 % (~20 M instructions), so 2000 steps
resolve ~1 % per step. Run each side at least twice, interleaved (the first run after a
checkout also compiles its bytecode). Figures are instructions, not time: a change that
trades instructions for cache misses still needs a timed A/B.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NODES = ("plant", "kinematic_stabilizer", "adaptive_tracker")
DT = 0.002  # the two-wheel config's step


def instruction_total(callgrind_out: str) -> int:
    """The instruction total of one thread's callgrind file (its ``summary:`` line)."""
    match = re.search(r"^(?:summary|totals):\s+(\d+)", callgrind_out, re.MULTILINE)
    if not match:
        raise RuntimeError("no 'summary:' line in the callgrind file:\n" + callgrind_out[-500:])
    return int(match.group(1))


def count_run(steps: int, tree: Path, domain_id: int, core: str = "python",
              counted: bool = True) -> tuple[int, int]:
    """(instructions, plant steps) of one composed two-wheel lockstep run of ``steps``,
    the plant's and the stabilizer's ``core`` as given; ``counted=False`` runs it without
    valgrind (instructions 0): to fill numba's disk cache before the counted runs."""
    overrides = []
    for node in NODES:
        overrides += ["-p", f"{node}:system:=two_wheel", "-p", f"{node}:mode:=lockstep"]
    if core != "python":
        overrides += ["-p", f"plant:core:={core}", "-p", f"kinematic_stabilizer:core:={core}"]
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    if tree != ROOT:  # the other checkout's packages ahead of this one's
        env["PYTHONPATH"] = os.pathsep.join(
            str(p) for p in sorted((tree / "src").iterdir()) if (p / "setup.py").exists())
    with tempfile.TemporaryDirectory() as tmp:
        summary, out = Path(tmp) / "plant.json", Path(tmp) / "callgrind.out"
        valgrind = ["valgrind", "--tool=callgrind", "--separate-threads=yes",
                    f"--callgrind-out-file={out}"] if counted else []
        cmd = [*valgrind, sys.executable, "-m", "nh_bringup.container",
               *NODES, "--ros-args", "--params-file",
               str(ROOT / "src/nh_bringup/config/two_wheel.yaml"), *overrides,
               "-p", f"plant:t_final:={steps * DT}", "-p", f"plant:summary_file:={summary}"]
        done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=3600)
        if done.returncode != 0 or not summary.exists():
            raise RuntimeError(f"run failed ({done.returncode}):\n{done.stderr[-2000:]}")
        if not counted:
            return 0, int(json.loads(summary.read_text())["steps"])
        main_thread = Path(f"{out}-01")  # callgrind numbers the threads from 1
        return (instruction_total(main_thread.read_text(errors="replace")),
                int(json.loads(summary.read_text())["steps"]))


def per_step(short: tuple[int, int], long: tuple[int, int]) -> float:
    """Instructions per step from a short and a long run's (instructions, steps)."""
    if long[1] <= short[1]:
        raise ValueError(f"the long run has {long[1]} steps, the short one {short[1]}")
    return (long[0] - short[0]) / (long[1] - short[1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tree", type=Path, default=ROOT, help="checkout whose src/ to count")
    ap.add_argument("--short", type=int, default=500, help="steps of the short run")
    ap.add_argument("--long", type=int, default=2500, help="steps of the long run")
    ap.add_argument("--domain-id", type=int, default=191)
    ap.add_argument("--core", choices=("python", "compiled"), default="python",
                    help="the plant's and the stabilizer's core (compiled: numba's machine "
                         "code from the disk cache, compiled there by a first run)")
    args = ap.parse_args(argv)
    if shutil.which("valgrind") is None:
        print("valgrind is not installed: nothing counted", file=sys.stderr)
        return 2
    if args.core == "compiled":  # compiled once, outside the counts (numba's disk cache)
        count_run(10, args.tree.resolve(), args.domain_id, args.core, counted=False)
    short = count_run(args.short, args.tree.resolve(), args.domain_id, args.core)
    long = count_run(args.long, args.tree.resolve(), args.domain_id, args.core)
    print(json.dumps({"tree": str(args.tree), "core": args.core, "short": short, "long": long,
                      "instructions_per_step": round(per_step(short, long))}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
