"""Baselines on the same starts, disturbances and plant as the method.

Every baseline replaces one block of the method (rho-exponential stabilizer
(10)/(22) + adaptive tracker (12), reference gains):

=============================  =================================================
name                           what changes
=============================  =================================================
proportional F = k e           tracker: no adaptation, no feed-forward (k = 100)
smooth law (9) + adaptive      stabilizer: Teel-Murray-Walsh law (3-state systems)
computed torque, exact model   tracker: F = H vdot_d + c + G + k e, true model
computed torque, 30% error     same with every inertial parameter off by 30 %
                               (alternating signs: +30 %, -30 %, +30 % in the
                               order of ``params.INERTIAL``)
kinematic ideal                v = v_d realised instantly (no dynamics at all)
polar move-to-pose + adaptive  stabilizer: Aicardi/Astolfi polar law
                               (``nh_kinematic_stabilizer.polar``; two-wheel)
=============================  =================================================

The proportional law runs in the method's batch (:mod:`.reproduction`).
Disturbed runs (two-wheel): every baseline gets the disturbance of the
reference controller (bias F_max/2, std F_max/10 with F_max from the
undisturbed reference run of the same start), drawn from the same per-start
streams, so all controllers face the same disturbance sequence.  The
kinematic ideal has no dynamics for a disturbance to act on.

Nav2's default goal tolerance (``xy_goal_tolerance`` 0.25 m,
``yaw_goal_tolerance`` 0.25 rad, SimpleGoalChecker) is reported as a
reference line for the mobile robots: the time after which position and
heading errors stay inside it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from nh_plant.dynamics import make_plant
from nh_plant.params import PARAM_TYPES

from ..closed_loop import SimResult
from . import protocol
from .metrics import goal_offset, run_metrics, settle_time, summarize
from .reproduction import PAPER, PROPORTIONAL, REFERENCE, MethodRuns
from .runs import Variant, base_config, run_variants, select

SMOOTH = "smooth law (9) + adaptive"
CT_EXACT = "computed torque, exact model"
CT_ERROR = "computed torque, 30% model error"
KINEMATIC = "kinematic ideal (v = v_d)"
POLAR = "polar move-to-pose + adaptive"
#: Nav2 SimpleGoalChecker defaults (m, rad).
NAV2_XY_TOLERANCE = 0.25
NAV2_YAW_TOLERANCE = 0.25
#: Relative error of each inertial parameter in the "30 % error" model, by position.
MODEL_ERROR = 0.3


def erroneous_params(system: str):
    """The paper's parameters with every inertial one off by +-30 % (module docstring)."""
    p = PARAM_TYPES[system]()
    errs = {name: MODEL_ERROR * (1 if i % 2 == 0 else -1) for i, name in enumerate(p.INERTIAL)}
    return p.with_errors(**errs)


class StackedModel:
    """Hands the computed-torque tracker a different model for each block of starts.

    ``reduced_model(x, v)`` on a batch of ``sum(sizes)`` starts evaluates
    ``models[i]`` on the i-th block (so one batch holds the exact-model and
    the wrong-model baselines).
    """

    def __init__(self, models: list, sizes: list[int]) -> None:
        self.models = models
        edges = np.cumsum([0, *sizes])
        self.slices = [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:], strict=True)]

    def reduced_model(self, x: np.ndarray, v: np.ndarray):
        parts = [m.reduced_model(x[s], v[s]) for m, s in zip(self.models, self.slices, strict=True)]
        return tuple(np.concatenate(p, axis=0) for p in zip(*parts, strict=True))


@dataclass
class BaselineRuns:
    """All baseline results of one system (one disturbance condition)."""

    system: str
    disturbed: bool
    results: dict[str, SimResult]


def run_baselines(method: MethodRuns, starts: np.ndarray, horizon: float) -> BaselineRuns:
    """Run the baselines of ``method.system`` (module docstring) next to ``method``."""
    system = method.system
    cfg = base_config(system, horizon, gains=protocol.REFERENCE_GAINS)
    results: dict[str, SimResult] = dict(method.results)
    dist: dict[str, np.ndarray | float] = {}
    if method.disturbed:
        fm = method.f_max[REFERENCE]
        dist = {"disturbance_bias": 0.5 * fm, "disturbance_std": 0.1 * fm}
    ref = [Variant(REFERENCE, protocol.REFERENCE_GAINS, **dist)]
    n = len(starts)
    if cfg.system != "car":  # law (9) is a 3-state law
        smooth = run_variants(replace(cfg, law="smooth_time_varying"), starts, ref)
        results[SMOOTH] = smooth[REFERENCE]
    model = StackedModel([make_plant(system), make_plant(system, params=erroneous_params(system))],
                         [n, n])
    ct = run_variants(replace(cfg, tracker="computed_torque", model_params=model),
                      np.concatenate([starts, starts]),
                      [Variant("both", protocol.REFERENCE_GAINS,
                               **{k: np.concatenate([v, v]) for k, v in dist.items()})])["both"]
    results[CT_EXACT] = select(ct, slice(0, n))
    results[CT_ERROR] = select(ct, slice(n, 2 * n))
    if not method.disturbed:
        results[KINEMATIC] = run_variants(replace(cfg, tracker="kinematic_ideal"), starts,
                                          [Variant(KINEMATIC, protocol.REFERENCE_GAINS)])[KINEMATIC]
    if system == "two_wheel":
        polar = run_variants(replace(cfg, stabilizer="polar"), starts, ref)
        results[POLAR] = polar[REFERENCE]
    return BaselineRuns(system, method.disturbed, results)


def nav2_metrics(result: SimResult) -> dict[str, object]:
    """Mobile robots: final position/heading error and time to stay in Nav2's tolerance."""
    off = goal_offset(result.config.system, result.x)
    pos = np.hypot(off[..., 0], off[..., 1])
    yaw = np.abs(off[..., 2])
    inside = np.where((pos < NAV2_XY_TOLERANCE) & (yaw < NAV2_YAW_TOLERANCE), 0.0, 1.0)
    t_in = settle_time(result.t, inside, 0.5)
    failed = np.isfinite(result.failed_at)
    t_in = np.where(failed, np.inf, t_in)

    def mw(a: np.ndarray) -> dict[str, float]:
        return {"median": float(np.median(a)), "worst": float(np.max(a))}

    return {"position_final": mw(np.where(failed, np.inf, pos[-1])),
            "heading_final": mw(np.where(failed, np.inf, yaw[-1])),
            "nav2_settle": mw(t_in)}


def baseline_rows(runs: BaselineRuns) -> list[dict]:
    """One summary row per controller, the method's first."""
    order = [PAPER, REFERENCE, PROPORTIONAL, SMOOTH, CT_EXACT, CT_ERROR, KINEMATIC, POLAR]
    rows = []
    for name in order:
        if name not in runs.results:
            continue
        res = runs.results[name]
        row = {"system": runs.system, "controller": name,
               "disturbance": "paper" if runs.disturbed else "none"}
        row.update(summarize(run_metrics(res)))
        if runs.system in ("two_wheel", "car"):
            row.update(nav2_metrics(res))
        rows.append(row)
    return rows


__all__ = [
    "CT_ERROR", "CT_EXACT", "KINEMATIC", "NAV2_XY_TOLERANCE", "NAV2_YAW_TOLERANCE", "POLAR",
    "SMOOTH", "BaselineRuns", "StackedModel", "baseline_rows", "erroneous_params",
    "nav2_metrics", "run_baselines",
]
