"""Paper reproduction: the method on every system, paper gains vs reference gains.

Per system, the seeded starts of :mod:`.starts` run undisturbed in one batch
holding four controllers on the same starts: the adaptive law (12) with the
paper's gains (k = 10) and with the reference gains (k = 100), and the
proportional law F = k e at both k (the adaptive tracker with beta = 0; it
shares the stabilizer, see :mod:`.baselines`).  The two-wheel robot also runs
with the paper's disturbance; following the paper, each adaptive controller's
disturbance scale comes from its own undisturbed run from the same start
(F_max, :func:`~nh_experiments.paper_disturbance.disturbance_scale`), and the
proportional law with the same k gets that adaptive controller's (so it
faces the same disturbance as the method it is compared with).  Horizons:
``protocol.HORIZON``.  A start that comes within ``FREEZE_MARGIN`` of its
chart's singular set or diverges is stopped and counted as failed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import protocol
from .closed_loop import SimResult
from .metrics import run_metrics, summarize
from .paper_disturbance import disturbance_scale
from .runs import Variant, base_config, run_variants

#: Names of the variants of the method batch.
PAPER = "adaptive (12), k = 10 (paper)"
REFERENCE = "adaptive (12), k = 100 (reference)"
PROPORTIONAL_PAPER = "proportional F = k e, k = 10"
PROPORTIONAL = "proportional F = k e, k = 100"
#: adaptive variant -> the proportional variant with the same k
PROPORTIONAL_OF = {PAPER: PROPORTIONAL_PAPER, REFERENCE: PROPORTIONAL}
#: gain-set name (protocol.GAIN_SETS) -> adaptive variant
ADAPTIVE_OF = {"paper": PAPER, "reference": REFERENCE}


@dataclass
class MethodRuns:
    """The method batch of one system (undisturbed or disturbed)."""

    system: str
    disturbed: bool
    results: dict[str, SimResult]
    f_max: dict[str, np.ndarray] | None = None  # per variant, per start (disturbed runs)


def method_variants(f_max: dict[str, np.ndarray] | None = None) -> list[Variant]:
    """Both gain sets, adaptive and proportional, with optional disturbance."""
    def dist(name: str) -> dict[str, np.ndarray | float]:
        if f_max is None:
            return {}
        return {"disturbance_bias": 0.5 * f_max[name], "disturbance_std": 0.1 * f_max[name]}

    return [
        Variant(PAPER, protocol.PAPER_GAINS, **dist(PAPER)),
        Variant(REFERENCE, protocol.REFERENCE_GAINS, **dist(REFERENCE)),
        Variant(PROPORTIONAL_PAPER, protocol.PAPER_GAINS, adaptive=False,
                **dist(PROPORTIONAL_PAPER)),
        Variant(PROPORTIONAL, protocol.REFERENCE_GAINS, adaptive=False, **dist(PROPORTIONAL)),
    ]


def run_method(system: str, starts: np.ndarray, horizon: float,
               undisturbed: MethodRuns | None = None, engine: str = "numpy") -> MethodRuns:
    """The method batch; with ``undisturbed`` given, the disturbed version of it
    (``engine``: ``ClosedLoopConfig.engine``)."""
    cfg = base_config(system, horizon, engine=engine)
    if undisturbed is None:
        return MethodRuns(system, False, run_variants(cfg, starts, method_variants()))
    f_max = {name: disturbance_scale(undisturbed.results[name]) for name in PROPORTIONAL_OF}
    for adaptive, prop in PROPORTIONAL_OF.items():
        f_max[prop] = f_max[adaptive]
    return MethodRuns(system, True, run_variants(cfg, starts, method_variants(f_max)), f_max)


def reproduction_rows(runs: MethodRuns, names: tuple[str, ...] = (PAPER, REFERENCE)) -> list[dict]:
    """One summary row per controller (JSON-ready, see :func:`.metrics.summarize`)."""
    rows = []
    for name in names:
        row = {"system": runs.system, "controller": name,
               "disturbance": "paper" if runs.disturbed else "none"}
        row.update(summarize(run_metrics(runs.results[name])))
        if runs.f_max is not None:
            f = runs.f_max[name]
            row["f_max"] = {"median": float(np.median(f)), "worst": float(np.max(f))}
        rows.append(row)
    return rows


__all__ = ["ADAPTIVE_OF", "PAPER", "PROPORTIONAL", "PROPORTIONAL_OF", "PROPORTIONAL_PAPER",
           "REFERENCE", "MethodRuns", "method_variants", "reproduction_rows", "run_method"]
