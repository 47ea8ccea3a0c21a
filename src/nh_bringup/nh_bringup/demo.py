"""The main job (``./nh demo``): one full stabilization run through the node graph.

Starts plant, stabilizer, tracker and recorder as separate processes over
DDS (lockstep, the shipped params of the chosen system), records every topic
to the rosbag2 bag directory ``bag/``, prints the run summary and the analysis metrics, and writes
figures next to the bag. Options are those of ``./nh graph`` (``--system``,
``--t-final``, ``-p name:=value`` ...); the default is the paper's first
system, the two-wheel robot, for 60 simulated seconds.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from nh_bringup.graph import graph_run_from_args, parse_args
from nh_bringup.graph_summary import format_summary
from nh_bringup.graph_supervisor import run_graph


def main(argv: list[str] | None = None) -> None:
    ns = parse_args(argv)
    if ns.run_dir is None:
        ns.run_dir = Path("runs") / time.strftime(f"demo-%Y%m%d-%H%M%S-{ns.system}")
    run = graph_run_from_args(ns)
    code, summary = run_graph(run)
    print("\n== run summary ==")
    print(format_summary(summary), flush=True)
    bag = run.bag_dir
    if code == 0 and bag.is_dir():
        from nh_analysis.__main__ import main as analyze

        print("\n== analysis ==", flush=True)
        analyze([str(bag), "--out", str(run.run_dir / "figures"),
                 "--json", str(run.run_dir / "metrics.json")])
        print(f"\nbag, summary.json, metrics.json and figures/ are in {run.run_dir}")
    sys.exit(code)


if __name__ == "__main__":
    main()
