"""Baselines on the same starts, disturbances and plant as the method.

Every baseline replaces one block of the method (rho-exponential stabilizer
(10)/(22) + adaptive tracker (12)):

=============================  =================================================
name                           what changes
=============================  =================================================
proportional F = k e           tracker: no adaptation, no feed-forward (k = 10, 100)
smooth law (9) + adaptive      stabilizer: Teel-Murray-Walsh law (3-state systems)
computed torque, exact model   tracker: F = H vdot_d + c + G + k e, true model
computed torque, 30% error     same with every inertial parameter off by 30 %
                               (alternating signs: +30 %, -30 %, +30 % in the
                               order of ``params.INERTIAL``)
kinematic ideal                v = v_d realised instantly (no dynamics at all)
polar move-to-pose + adaptive  stabilizer: Aicardi/Astolfi polar law
                               (``nh_kinematic_stabilizer.polar``; two-wheel)
=============================  =================================================

Trackers with a gain run at both k = 10 (the paper's) and k = 100, side by
side on the same starts; the stabilizer-side baselines (smooth law, polar)
use the system's shipped gains (``protocol.SHIPPED``).

Conditions:

* **nominal** -- the paper's parameters, no disturbance;
* **paper's disturbance** (two-wheel) -- every baseline gets the disturbance
  of the adaptive controller with the same k (bias F_max/2, std F_max/10,
  F_max from that controller's undisturbed run of the same start), drawn
  from the same per-start streams; the kinematic ideal has no dynamics for a
  disturbance to act on;
* **heavy + bias** (issue #15: what adaptation buys) -- the true masses and
  inertias are :data:`HEAVY_FACTOR` times the nominal ones (the ones the
  computed-torque baseline is told, so its model is off by that factor) and
  a constant bias of :data:`HEAVY_BIAS` F_max acts on every disturbance
  component (world-frame force on the axle for the mobile robots, on the
  efforts for the hopping and space robots), no noise; F_max per start from
  the undisturbed nominal run of the shipped controller.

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

from . import protocol
from .closed_loop import ClosedLoopConfig, SimResult
from .metrics import goal_offset, run_metrics, settle_time, summarize
from .paper_disturbance import disturbance_scale
from .reproduction import (
    ADAPTIVE_OF,
    PAPER,
    PROPORTIONAL,
    PROPORTIONAL_PAPER,
    REFERENCE,
    MethodRuns,
    method_variants,
)
from .runs import Variant, base_config, run_variants, select

SMOOTH = "smooth law (9) + adaptive"
CT_EXACT = "computed torque, exact model"
CT_ERROR = "computed torque, 30% model error"
CT_NOMINAL = "computed torque, nominal model"
KINEMATIC = "kinematic ideal (v = v_d)"
POLAR = "polar move-to-pose + adaptive"
#: Nav2 SimpleGoalChecker defaults (m, rad).
NAV2_XY_TOLERANCE = 0.25
NAV2_YAW_TOLERANCE = 0.25
#: Relative error of each inertial parameter in the "30 % error" model, by position.
MODEL_ERROR = 0.3
#: Heavy + bias condition: true inertial parameters times this factor ...
HEAVY_FACTOR = 5.0
#: ... and a constant bias of this fraction of F_max on every disturbance component.
HEAVY_BIAS = 0.25
#: Conditions, in report order.
NOMINAL, DISTURBED, HEAVY = "nominal", "paper's disturbance", "heavy + bias"


def erroneous_params(system: str):
    """The paper's parameters with every inertial one off by +-30 % (module docstring)."""
    p = PARAM_TYPES[system]()
    errs = {name: MODEL_ERROR * (1 if i % 2 == 0 else -1) for i, name in enumerate(p.INERTIAL)}
    return p.with_errors(**errs)


def heavy_params(system: str):
    """The true parameters of the heavy + bias condition: inertial ones times HEAVY_FACTOR."""
    return PARAM_TYPES[system]().scaled(HEAVY_FACTOR)


def ct_name(base: str, k: float) -> str:
    """Row name of a computed-torque baseline at gain k."""
    return f"{base}, k = {k:g}"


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
    """All baseline results of one system (one condition)."""

    system: str
    condition: str
    results: dict[str, SimResult]

    @property
    def disturbed(self) -> bool:
        return self.condition != NOMINAL


def _computed_torque(cfg, starts: np.ndarray, models: dict[str, object],
                     dist: dict[str, dict[str, np.ndarray]]) -> dict[str, SimResult]:
    """Computed torque with each named model, at k = 10 and k = 100 (one batch per k)."""
    out: dict[str, SimResult] = {}
    n = len(starts)
    for gname, adaptive in ADAPTIVE_OF.items():
        gains = protocol.GAIN_SETS[gname]
        d = dist.get(adaptive, {})
        stacked = StackedModel(list(models.values()), [n] * len(models))
        both = run_variants(
            _on_numpy(replace(cfg, tracker="computed_torque", model_params=stacked,
                              gains=gains)),
            np.tile(starts, (len(models), 1)),
            [Variant("all", gains, **{k: np.tile(v, len(models)) for k, v in d.items()})])["all"]
        for i, name in enumerate(models):
            out[ct_name(name, gains.k)] = select(both, slice(i * n, (i + 1) * n))
    return out


def _on_numpy(cfg: ClosedLoopConfig) -> ClosedLoopConfig:
    """The engine of the other trackers and stabilizers: the compiled one runs the
    adaptive tracker with the chained-form stabilizer only."""
    return replace(cfg, engine="numpy")


def run_baselines(method: MethodRuns, starts: np.ndarray, horizon: float,
                  engine: str = "numpy") -> BaselineRuns:
    """Nominal or paper's-disturbance baselines of ``method.system`` next to ``method``
    (``engine``: ``ClosedLoopConfig.engine`` of the adaptive rows; the others run on
    numpy)."""
    system = method.system
    shipped = protocol.shipped_gains(system)
    cfg = base_config(system, horizon, gains=shipped, engine=engine)
    results: dict[str, SimResult] = dict(method.results)
    dist: dict[str, dict[str, np.ndarray]] = {}
    if method.disturbed:
        dist = {name: {"disturbance_bias": 0.5 * method.f_max[name],
                       "disturbance_std": 0.1 * method.f_max[name]}
                for name in ADAPTIVE_OF.values()}
    own = ADAPTIVE_OF[protocol.SHIPPED[system]]
    ref = [Variant(own, shipped, **dist.get(own, {}))]
    if cfg.system != "car":  # law (9) is a 3-state law
        results[SMOOTH] = run_variants(replace(cfg, law="smooth_time_varying"), starts, ref)[own]
    models = {CT_EXACT: make_plant(system), CT_ERROR: make_plant(system,
                                                                 params=erroneous_params(system))}
    results.update(_computed_torque(cfg, starts, models, dist))
    if not method.disturbed:
        kinematic = _on_numpy(replace(cfg, tracker="kinematic_ideal"))
        results[KINEMATIC] = run_variants(kinematic, starts,
                                          [Variant(KINEMATIC, shipped)])[KINEMATIC]
    if system == "two_wheel":
        results[POLAR] = run_variants(_on_numpy(replace(cfg, stabilizer="polar")), starts,
                                      ref)[own]
    return BaselineRuns(system, DISTURBED if method.disturbed else NOMINAL, results)


def run_heavy(nominal: MethodRuns, starts: np.ndarray, horizon: float,
              engine: str = "numpy") -> BaselineRuns:
    """The heavy + bias condition (module docstring) on the starts of ``nominal``
    (``engine`` as for :func:`run_baselines`)."""
    system = nominal.system
    f_max = disturbance_scale(nominal.results[ADAPTIVE_OF[protocol.SHIPPED[system]]])
    bias = HEAVY_BIAS * f_max
    cfg = base_config(system, horizon, plant_params=heavy_params(system), engine=engine)
    variants = [replace(v, disturbance_bias=bias) for v in method_variants()]
    results = run_variants(cfg, starts, variants)
    dist = {name: {"disturbance_bias": bias} for name in ADAPTIVE_OF.values()}
    results.update(_computed_torque(cfg, starts, {CT_NOMINAL: make_plant(system)}, dist))
    return BaselineRuns(system, HEAVY, results)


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


def _order() -> list[str]:
    out = [PAPER, PROPORTIONAL_PAPER]
    out += [ct_name(b, 10.0) for b in (CT_EXACT, CT_ERROR, CT_NOMINAL)]
    out += [REFERENCE, PROPORTIONAL]
    out += [ct_name(b, 100.0) for b in (CT_EXACT, CT_ERROR, CT_NOMINAL)]
    return out + [SMOOTH, KINEMATIC, POLAR]


def baseline_rows(runs: BaselineRuns) -> list[dict]:
    """One summary row per controller, grouped by k (k = 10 first)."""
    rows = []
    for name in _order():
        if name not in runs.results:
            continue
        res = runs.results[name]
        row = {"system": runs.system, "controller": name, "disturbance": runs.condition}
        row.update(summarize(run_metrics(res)))
        if runs.system in ("two_wheel", "car"):
            row.update(nav2_metrics(res))
        rows.append(row)
    return rows


__all__ = [
    "CT_ERROR", "CT_EXACT", "CT_NOMINAL", "DISTURBED", "HEAVY", "HEAVY_BIAS", "HEAVY_FACTOR",
    "KINEMATIC", "NAV2_XY_TOLERANCE", "NAV2_YAW_TOLERANCE", "NOMINAL", "POLAR", "SMOOTH",
    "BaselineRuns", "StackedModel", "baseline_rows", "ct_name", "erroneous_params",
    "heavy_params", "nav2_metrics", "run_baselines", "run_heavy",
]
