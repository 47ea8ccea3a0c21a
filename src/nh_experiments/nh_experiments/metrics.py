"""Metrics of closed-loop runs: distance to the goal, rho, settling, effort.

Two measures of "distance to the goal", computed from the recorded
configurations (so they do not depend on which stabilizer ran):

* **distance** -- max-abs per coordinate of ``x - x_goal`` (the mobile robots'
  heading wrapped to (-pi, pi]); mixed units (m and rad), reported per
  coordinate as well;
* **rho** -- the homogeneous norm of the chained coordinates z(x) of the
  system's rho-exponential law: ``(z1^4 + z2^4 + z3^2)^(1/4)`` for the
  three-state systems, ``(z1^12 + z2^12 + z3^6 + z4^4)^(1/12)`` for the car.

**Settling time** to a threshold: the first recorded time after which the
series stays below the threshold up to the end of the run (inf if it is not
below at the end).  Resolution: the recording period (0.1 s in the
experiments).  **Effort**: peak |T| and RMS T over every 2 ms sample
(``SimResult.effort_peak``, ``effort_rms``), the max over actuators.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from nh_kinematic_stabilizer.laws import default_law_name, make_law

from nh_kinematics import make_system

from .closed_loop import SimResult

Array = np.ndarray
#: rho thresholds of the settling-time columns.
RHO_THRESHOLDS = (1e-1, 1e-2, 1e-3)
#: A start has converged when it did not fail and rho stays below this before the end.
CONVERGED = 1e-2


def goal_offset(system: str, x: Array, goal: Array | None = None) -> Array:
    """``x - goal`` per coordinate ``[..., n]``, headings wrapped to (-pi, pi]."""
    return make_system(system, goal=goal).goal_offset(x)


def distance(system: str, x: Array) -> Array:
    """Max-abs distance per coordinate from the goal ``[...]``."""
    return np.max(np.abs(goal_offset(system, x)), axis=-1)


def chained_rho(system: str, x: Array) -> Array:
    """rho of the system's rho-exponential law at z(x) ``[...]``; inf outside the chart
    (a failed start's last state may lie beyond the singular set)."""
    sys = make_system(system)
    law = make_law(default_law_name(sys.chained_dim))
    x = np.asarray(x, dtype=float)
    inside = np.asarray(sys.chart_margin(x) > 0.0)
    if inside.all():
        return np.asarray(law.rho(sys.chained_coordinates(x)))
    safe = np.where(inside[..., None], x, sys.goal)
    return np.where(inside, law.rho(sys.chained_coordinates(safe)), math.inf)


def settle_time(t: Array, series: Array, threshold: float) -> Array:
    """First time after which ``series[time, ...]`` stays below threshold (inf: never)."""
    below = np.asarray(series) < threshold
    n = below.shape[0]
    # index of the last sample that is not below (-1 if all are)
    rev = below[::-1]
    last_bad = np.where(rev.all(axis=0), -1, n - 1 - np.argmax(~rev, axis=0))
    out = np.full(last_bad.shape, math.inf)
    ok = last_bad < n - 1
    out[ok] = np.asarray(t)[last_bad[ok] + 1]
    return out


def window_max(t: Array, series: Array, window: float) -> Array:
    """Max of ``series`` over the last ``window`` seconds of the run."""
    t = np.asarray(t)
    return np.max(np.asarray(series)[t >= t[-1] - window - 1e-9], axis=0)


@dataclass
class RunMetrics:
    """Per-start metrics of one batch run (arrays of shape [B])."""

    system: str
    t_final: float
    rho0: Array
    distance0: Array
    rho_final: Array
    distance_final: Array
    offset_final: Array  # [B, n] |x - goal| per coordinate at the end
    settle: dict[float, Array]  # rho threshold -> settling time (s)
    rho_last10_max: Array  # max of rho over the last 10 s
    distance_last10_max: Array
    effort_peak: Array  # max over actuators of peak |T|
    effort_rms: Array  # max over actuators of RMS T
    failed_at: Array  # time the start left the chart (inf: never)

    @property
    def failed(self) -> Array:
        return np.isfinite(self.failed_at)


def run_metrics(result: SimResult, window: float = 10.0) -> RunMetrics:
    """Metrics of a batch result (``simulate_batch``) from its recorded configurations."""
    system = result.config.system
    x = result.x
    rho = chained_rho(system, x)
    dist = distance(system, x)
    return RunMetrics(
        system=system,
        t_final=float(result.t[-1]),
        rho0=rho[0],
        distance0=dist[0],
        rho_final=rho[-1],
        distance_final=dist[-1],
        offset_final=np.abs(goal_offset(system, x[-1])),
        settle={thr: settle_time(result.t, rho, thr) for thr in RHO_THRESHOLDS},
        rho_last10_max=window_max(result.t, rho, window),
        distance_last10_max=window_max(result.t, dist, window),
        effort_peak=np.max(result.effort_peak, axis=-1),
        effort_rms=np.max(result.effort_rms, axis=-1),
        failed_at=np.asarray(result.failed_at),
    )


def reduction_holds(t: Array, series: Array, factor: float, t_from: float) -> Array:
    """Per start: ``series <= series[0] / factor`` at every recorded time >= t_from."""
    t = np.asarray(t)
    s = np.asarray(series)
    return np.all(s[t >= t_from - 1e-9] <= s[0] / factor, axis=0)


def median_worst(values: Array) -> tuple[float, float]:
    """(median, max) over starts; inf entries (never settled / failed) count as worst."""
    v = np.asarray(values, dtype=float)
    return float(np.median(v)), float(np.max(v))




def summarize(m: RunMetrics) -> dict[str, object]:
    """Median and worst (max) over the starts of every metric of ``m`` (JSON-ready).

    ``converged`` counts the starts that did not fail and whose rho stays below
    :data:`CONVERGED` from some time before the end of the run.
    Keys ``<metric>`` map to ``{"median": .., "worst": ..}``; settling times
    are ``settle_<thr>``; the final per-coordinate offsets are lists (one entry
    per coordinate).  Failed starts count as inf in the settling times and in
    the final rho and distance.
    """
    def mw(a: Array) -> dict[str, float]:
        med, worst = median_worst(a)
        return {"median": med, "worst": worst}

    failed = m.failed
    out: dict[str, object] = {"n": int(m.rho0.shape[0]), "failed": int(np.sum(failed)),
                              "converged": int(np.sum(~failed & np.isfinite(m.settle[CONVERGED]))),
                              "t_final": m.t_final}
    for thr, times in m.settle.items():
        out[f"settle_{thr:g}"] = mw(np.where(failed, math.inf, times))
    out["rho0"] = mw(m.rho0)
    out["distance0"] = mw(m.distance0)
    out["rho_final"] = mw(np.where(failed, math.inf, m.rho_final))
    out["distance_final"] = mw(np.where(failed, math.inf, m.distance_final))
    out["offset_final"] = {
        "median": np.median(m.offset_final, axis=0).tolist(),
        "worst": np.max(m.offset_final, axis=0).tolist(),
    }
    out["rho_last10_max"] = mw(m.rho_last10_max)
    out["effort_peak"] = mw(m.effort_peak)
    out["effort_rms"] = mw(m.effort_rms)
    return out


__all__ = [
    "CONVERGED",
    "RHO_THRESHOLDS",
    "RunMetrics",
    "chained_rho",
    "distance",
    "goal_offset",
    "median_worst",
    "reduction_holds",
    "run_metrics",
    "settle_time",
    "summarize",
    "window_max",
]
