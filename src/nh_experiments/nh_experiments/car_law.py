"""Car law search: which four-state rho-exponential law works with the paper's gains?

Issue #15: with the four-state law of ``design/method.md`` (k1 = 1, alpha = 4,
(k2, k3, k4) = (6, 11, 6)) the paper's k = 10 leaves the car in a limit cycle
at rho ~ 0.4, and some starts of the start box reach the steering
singularity phi = pi/2 within seconds.  The law's inner loop runs at
``k2 |w1| / rho`` up to ``k2 (k1 + alpha) = 30`` rad/s, far above the
bandwidth of the velocity loop at k = 10 (k/H ~ 0.5 rad/s with H ~ 20).

The family searched (all degree one for the dilation (1, 1, 2, 3), smooth off
z = 0, generalising (10) the way M'Closkey and Murray do: a time-periodic
term of amplitude proportional to a homogeneous norm in the first channel,
rho-normalised feedback of (z2, z3, z4) in the second; see
:class:`~nh_kinematic_stabilizer.laws.RhoExponential4`)::

    w1 = -k1 z1 + alpha rbar sin(omega t)
    w2 = -k2 |w1|_d z2/rho - k3 w1 z3/rho^2 - k4 |w1|_d z4/rho^3

written as a time scale ``omega`` (the sinusoid's frequency, with k1 and
alpha proportional to it: for delta = 0 exactly the same paths traversed
``omega`` times as fast, ``w_omega(t, z) = omega w_1(omega t, z)``; the
shipped regulariser delta = 0.1 of |w1| is not scaled), a shape
``(k1, alpha) / omega`` and an inner polynomial ``s^3 + k2 s^2 + k3 s + k4``
(gentler = slower poles).  :func:`family` is the grid; every candidate runs
from the same starts in one batch (per-start law parameters,
:class:`PerStartRhoExponential4`, the shipped law's formulas with array
coefficients), with the paper's gains, the true car plant, and the
reproduction's failure rule: a start that comes within
``freeze_guard.FREEZE_MARGIN`` (0.05 rad) of |theta| = pi/2 or |phi| = pi/2,
or diverges, has failed.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace

import numpy as np
from nh_adaptive_tracker.tracker import TrackerGains
from nh_kinematic_stabilizer.laws import RhoExponential4
from nh_kinematics.errors import NhInputError, check_numbers

from . import protocol
from .batch import simulate_batch
from .closed_loop import SimResult
from .metrics import chained_rho, settle_time
from .runs import base_config, select

#: Horizon (s) of the search runs (slow laws need more than the reproduction's 60 s).
SEARCH_HORIZON = 120.0
#: Time scales omega (rad/s of the sinusoid) of the grid.
OMEGAS: tuple[float, ...] = (1.0, 0.5, 0.25)
#: alpha / omega (amplitude of the sinusoid relative to rbar) of the grid.
ALPHA_RATIOS: tuple[float, ...] = (1.0, 2.0, 4.0)
#: k1 / omega of the grid.
K1_RATIOS: tuple[float, ...] = (0.5, 1.0)
#: Inner polynomials s^3 + k2 s^2 + k3 s + k4 of the grid, by name.
INNER: dict[str, tuple[float, float, float]] = {
    "poles 1,2,3": (6.0, 11.0, 6.0),
    "triple pole 1": (3.0, 3.0, 1.0),
    "triple pole 0.5": (1.5, 0.75, 0.125),
    "triple pole 0.25": (0.75, 0.1875, 0.015625),
}


@dataclass(frozen=True)
class Candidate:
    """One member of the family (module docstring)."""

    omega: float
    alpha_ratio: float
    k1_ratio: float
    inner: str

    @property
    def law_params(self) -> dict[str, float]:
        """Parameters of :class:`RhoExponential4` (``make_law("rho_exponential_4", ...)``)."""
        k2, k3, k4 = INNER[self.inner]
        return {"k1": self.k1_ratio * self.omega, "alpha": self.alpha_ratio * self.omega,
                "omega": self.omega, "k2": k2, "k3": k3, "k4": k4}

    @property
    def inner_rate(self) -> float:
        """Bound of the inner loop's rate k2 |w1| / rho: k2 (k1 + alpha) (rad/s)."""
        p = self.law_params
        return p["k2"] * (p["k1"] + p["alpha"])

    @property
    def name(self) -> str:
        p = self.law_params
        return (f"omega={self.omega:g}, k1={p['k1']:g}, alpha={p['alpha']:g}, "
                f"(k2,k3,k4)=({p['k2']:g},{p['k3']:g},{p['k4']:g})")


def family() -> list[Candidate]:
    """The searched grid (module docstring): 3 x 3 x 2 x 4 = 72 laws."""
    return [Candidate(o, a, k, i)
            for o, a, k, i in itertools.product(OMEGAS, ALPHA_RATIOS, K1_RATIOS, INNER)]


class PerStartRhoExponential4(RhoExponential4):
    """:class:`RhoExponential4` whose coefficients are arrays [B], one law per start.

    Only the constructor differs: the formulas are the parent's, evaluated
    with array coefficients that broadcast against ``z[..., i]`` of shape [B].
    """

    def __init__(self, params: list[dict[str, float]], delta: float = 0.1) -> None:
        super().__init__(delta=delta)
        for key in ("k1", "alpha", "omega", "k2", "k3", "k4"):
            values = [p[key] for p in params]
            setattr(self, key, check_numbers(f"{self.name}: per-start {key}", values, len(values)))
        if not np.all(self.k2 * self.k3 > self.k4):
            raise NhInputError(f"{self.name}: some per-start (k2, k3, k4) is not Hurwitz")


@dataclass
class CandidateResult:
    """Per-start outcome of one candidate (arrays [S])."""

    candidate: Candidate
    failed_at: np.ndarray
    settle_1e1: np.ndarray
    settle_1e2: np.ndarray
    settle_1e3: np.ndarray
    rho_final: np.ndarray
    phi_max: np.ndarray
    effort_peak: np.ndarray  # [S, p]
    force_peak: np.ndarray  # [S, r]
    late_rate: np.ndarray  # [S] -d ln(rho)/dt fitted over the last 40 % of the run

    @property
    def failed(self) -> int:
        return int(np.sum(np.isfinite(self.failed_at)))

    @property
    def converged(self) -> int:
        """Starts that did not fail and stay below rho = 1e-2 before the horizon."""
        return int(np.sum(~np.isfinite(self.failed_at) & np.isfinite(self.settle_1e2)))

    @property
    def rate(self) -> float:
        """Median rho-exponential rate from 1e-1 to 1e-2: ln 10 / (t(1e-2) - t(1e-1))."""
        with np.errstate(invalid="ignore"):  # inf - inf: never reached either
            dt = self.settle_1e2 - self.settle_1e1
        ok = np.isfinite(dt) & (dt > 0)
        return float(np.median(math.log(10.0) / dt[ok])) if ok.any() else 0.0

    @property
    def slowest_late_rate(self) -> float:
        """The smallest (over live starts) fitted late decay rate of rho; <= 0: not converging."""
        live = ~np.isfinite(self.failed_at)
        return float(np.min(self.late_rate[live])) if live.any() else -math.inf

    def row(self) -> dict[str, object]:
        ok = ~np.isfinite(self.failed_at)

        def mw(a: np.ndarray) -> dict[str, float]:
            a = np.where(ok, a, math.inf)
            return {"median": float(np.median(a)), "worst": float(np.max(a))}

        return {"law": self.candidate.name, "law_params": self.candidate.law_params,
                "inner_rate_bound": self.candidate.inner_rate, "failed": self.failed,
                "converged": self.converged, "n": int(self.failed_at.shape[0]),
                "settle_0.01": mw(self.settle_1e2), "settle_0.001": mw(self.settle_1e3),
                "rho_final": mw(self.rho_final), "rate": self.rate,
                "late_rate": {"median": float(np.median(self.late_rate)),
                              "slowest_live": self.slowest_late_rate},
                "phi_max": float(np.max(self.phi_max)),
                "effort_peak": {"median": float(np.median(self.effort_peak.max(-1))),
                                "worst": float(np.max(self.effort_peak.max(-1)))},
                "effort_peak_per_actuator": self.effort_peak.max(0).tolist()}


def _score(res: CandidateResult) -> tuple[float, ...]:
    """Order of merit: fewest failures, most converged, fastest worst 1e-2 settling."""
    worst = float(np.max(np.where(np.isfinite(res.failed_at), math.inf, res.settle_1e2)))
    return (res.failed, -res.converged, worst, -res.slowest_late_rate)


def evaluate(result: SimResult, candidates: list[Candidate], n_starts: int
             ) -> list[CandidateResult]:
    """Split a batch of ``len(candidates) * n_starts`` starts into candidate results."""
    out = []
    late = result.t >= 0.6 * result.t[-1]
    tl = result.t[late] - np.mean(result.t[late])
    for i, cand in enumerate(candidates):
        r = select(result, slice(i * n_starts, (i + 1) * n_starts))
        rho = chained_rho("car", r.x)
        with np.errstate(divide="ignore", invalid="ignore"):
            lr = np.log(np.maximum(rho[late], 1e-300))
            slope = np.sum(tl[:, None] * (lr - lr.mean(axis=0)), axis=0) / np.sum(tl * tl)
        out.append(CandidateResult(
            cand, np.asarray(r.failed_at), settle_time(r.t, rho, 1e-1),
            settle_time(r.t, rho, 1e-2), settle_time(r.t, rho, 1e-3), rho[-1],
            np.max(np.abs(r.x[..., 3]), axis=0), r.effort_peak, r.force_peak,
            np.where(np.isfinite(slope), -slope, -math.inf)))
    return out


def run_candidates(candidates: list[Candidate], starts: np.ndarray, horizon: float,
                   gains: TrackerGains = protocol.PAPER_GAINS) -> list[CandidateResult]:
    """Every candidate from every start, in one batch (paper gains by default)."""
    n = len(starts)
    params = [c.law_params for c in candidates for _ in range(n)]
    law = PerStartRhoExponential4(params)
    cfg = replace(base_config("car", horizon, gains=gains), law=law)
    res = simulate_batch(cfg, np.tile(starts, (len(candidates), 1)), on_singular="freeze")
    return evaluate(res, candidates, n)


def search(starts: np.ndarray, horizon: float,
           candidates: list[Candidate] | None = None) -> list[CandidateResult]:
    """The family at the paper's gains, best first (see :func:`_score`)."""
    res = run_candidates(candidates or family(), starts, horizon)
    return sorted(res, key=_score)


__all__ = ["ALPHA_RATIOS", "INNER", "K1_RATIOS", "OMEGAS", "SEARCH_HORIZON", "Candidate",
           "CandidateResult", "PerStartRhoExponential4", "evaluate", "family", "run_candidates",
           "search"]
