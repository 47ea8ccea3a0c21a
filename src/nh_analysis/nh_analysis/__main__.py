"""Analyse one or more recorded runs: metrics table(s), JSON and PNG figures.

    python -m nh_analysis BAG [BAG ...] [--out DIR] [--json FILE]
                                  [--distances 0.1,0.01,0.001] [--snapshots 8] [--no-figures]

Prints one metrics block per bag (see ``metrics`` for the definitions) and, for
several bags, a comparison table.  A damaged bag (truncated, corrupted) is
reported with its ``BagDamage`` list and everything recovered is analysed.
Figures go to ``--out`` (default: ``analysis/`` next to the first bag); the
metrics JSON to ``--json`` (default: ``metrics.json`` in the figure directory).
Exit code 0, or 2 if a file is not a bag at all or the arguments are wrong.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from nh_bag.reader import BagError

from .metrics import DEFAULT_DISTANCES, compute_metrics
from .report import format_comparison, format_run
from .run_data import RunData, load_run, unique_labels


def jsonable(value: Any) -> Any:
    """Metrics with every NaN / infinity replaced by None (strict JSON)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    return value


def parse_distances(text: str) -> tuple[float, ...]:
    """``"0.1,0.01"`` -> (0.1, 0.01); every value must be > 0."""
    try:
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"--distances {text!r}: not a comma list of "
                                         "numbers") from None
    if not values or any(v <= 0 for v in values):
        raise argparse.ArgumentTypeError(f"--distances {text!r}: need positive numbers")
    return values


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="analyze", description=__doc__.split("\n\n")[0])
    ap.add_argument("bags", nargs="+", type=Path, metavar="BAG")
    ap.add_argument("--out", type=Path, default=None, help="figure directory")
    ap.add_argument("--json", type=Path, default=None, help="metrics JSON file")
    ap.add_argument("--distances", type=parse_distances, default=DEFAULT_DISTANCES,
                    help="goal distances for the enter/stay times (default 0.1,0.01,0.001)")
    ap.add_argument("--snapshots", type=int, default=8, help="robot drawings per run")
    ap.add_argument("--no-figures", action="store_true")
    return ap.parse_args(argv)


def _beside(bag: Path) -> Path:
    """The directory next to a bag: a run directory for ``<run>/bag`` or a run directory
    itself, the file's directory otherwise (figures never go inside a bag directory)."""
    from nh_bag.layout import bag_directory, resolve_mcap

    try:
        bag_dir = bag_directory(bag)
        if bag_dir is not None:
            return bag_dir.resolve().parent
        return resolve_mcap(bag).resolve().parent
    except FileNotFoundError:
        return bag.resolve().parent


def main(argv: list[str] | None = None) -> None:
    ns = parse_args(argv)
    runs: list[RunData] = []
    failed = []
    for path, label in zip(ns.bags, unique_labels(ns.bags), strict=True):
        try:
            runs.append(load_run(path, label))
        except (BagError, OSError) as exc:
            print(f"analyze: {path}: {exc}", file=sys.stderr)
            failed.append(str(path))
    metrics = [compute_metrics(run, ns.distances) for run in runs]
    for m in metrics:
        print(format_run(m))
        print()
    if len(metrics) > 1:
        print(format_comparison(metrics))
        print()
    out = ns.out or (_beside(ns.bags[0]) / "analysis")
    written = [] if ns.no_figures else _figures(runs, out, ns.snapshots)
    json_path = ns.json or (None if ns.no_figures else out / "metrics.json")
    if json_path is not None:
        json_path.parent.mkdir(parents=True, exist_ok=True)
        json_path.write_text(json.dumps(jsonable({"runs": metrics, "unreadable": failed}),
                                        indent=2, allow_nan=False))
        print(f"metrics -> {json_path}")
    if written:
        print(f"{len(written)} figures -> {out}")
    if failed:
        raise SystemExit(2)


def _figures(runs: list[RunData], out: Path, snapshots: int) -> list[Path]:
    from .figures import write_figures  # matplotlib only when figures are wanted

    return write_figures(runs, out, snapshots)


if __name__ == "__main__":
    main()
