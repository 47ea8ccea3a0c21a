"""Theorem 1 sweep: the final error bound versus the adaptation gain beta.

Theorem 1: with eps^2 proportional to 1/beta, V_3 is ultimately bounded by
eta_3/beta, so the final error ball shrinks as beta grows.  The sweep runs
the same starts for every beta in :data:`BETAS` with
``eps = EPS sqrt(BETA_REF / beta)`` (protocol.eps_for_beta) and the other
gains fixed, undisturbed or with the paper's disturbance, and reports the
**final error bound** per start: the max over the last ``window`` seconds
of rho and of the max-abs distance to the goal (inf for a start whose loop
diverged, which happens at 2 ms from beta ~ 3e3: a discrete-time effect,
the continuous-time Lemma 3 holds for every beta).

Disturbance: the scale F_max of each start is measured once, from an
undisturbed run of the *base* controller (beta = BETA_REF, eps = EPS, same
k and sigma), and then held for every beta -- the environment does not
change with the controller.  Bias F_max/2, noise std F_max/10 per axis,
resampled every 2 ms, stream keyed by the start (identical for every beta).
F_max is the "maximum undisturbed control force" as defined once in
:func:`nh_experiments.paper_disturbance.disturbance_scale`: the peak of |F_i| over all
samples and all components of the reduced force of the undisturbed run.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from nh_adaptive_tracker.tracker import TrackerGains

from . import protocol
from .closed_loop import ClosedLoopConfig, PerStart
from .metrics import chained_rho, distance, window_max
from .paper_disturbance import paper_disturbance_per_start
from .runs import Variant, run_variants

#: The betas of the sweep (eps^2 ~ 1/beta).
BETAS: tuple[float, ...] = (10.0, 30.0, 100.0, 300.0, 1000.0)


@dataclass
class SweepResult:
    """Final error bounds per beta and start (arrays [n_beta, S])."""

    system: str
    gains: TrackerGains  # the base gains (beta = BETA_REF)
    betas: tuple[float, ...]
    eps: tuple[float, ...]
    disturbed: bool
    window: float
    t_final: float
    rho_bound: np.ndarray
    distance_bound: np.ndarray
    f_max: np.ndarray | None  # [S] disturbance scale per start (None: undisturbed)
    failed: np.ndarray  # [n_beta, S] bool

    def trend(self) -> list[dict[str, float]]:
        """Per beta: median and worst (over starts) of the two bounds."""
        rows = []
        for i, beta in enumerate(self.betas):
            rows.append({
                "beta": beta,
                "eps": self.eps[i],
                "rho_median": float(np.median(self.rho_bound[i])),
                "rho_worst": float(np.max(self.rho_bound[i])),
                "distance_median": float(np.median(self.distance_bound[i])),
                "distance_worst": float(np.max(self.distance_bound[i])),
                "failed": int(np.sum(self.failed[i])),
            })
        return rows


def theorem1_sweep(
    config: ClosedLoopConfig,
    starts: np.ndarray,
    gains: TrackerGains,
    betas: tuple[float, ...] = BETAS,
    disturbed: bool = False,
    window: float = 10.0,
    f_max: np.ndarray | None = None,
) -> SweepResult:
    """Run the sweep (module docstring) for ``config.system`` from ``starts``.

    ``f_max``: the disturbance scale per start, if already measured (else it is
    measured from the base controller's undisturbed run of ``config``).
    """
    base = replace(config, gains=replace(gains, beta=protocol.BETA_REF), eps=protocol.EPS)
    bias: np.ndarray | float = 0.0
    std: np.ndarray | float = 0.0
    if not disturbed:
        f_max = None
    elif f_max is None:
        _, f_max = paper_disturbance_per_start(base, starts, PerStart())
    if f_max is not None:
        bias, std = 0.5 * f_max, 0.1 * f_max
    variants = [
        Variant(f"beta={b:g}", replace(gains, beta=float(b)), protocol.eps_for_beta(b), bias, std)
        for b in betas
    ]
    results = run_variants(base, starts, variants)
    rho_b, dist_b, failed = [], [], []
    for v in variants:
        r = results[v.name]
        bad = np.isfinite(r.failed_at)  # diverged: no bound
        rho_b.append(np.where(bad, np.inf, window_max(r.t, chained_rho(config.system, r.x),
                                                      window)))
        dist_b.append(np.where(bad, np.inf, window_max(r.t, distance(config.system, r.x),
                                                       window)))
        failed.append(bad)
    return SweepResult(
        system=config.system, gains=base.gains, betas=tuple(float(b) for b in betas),
        eps=tuple(protocol.eps_for_beta(b) for b in betas), disturbed=disturbed,
        window=window, t_final=config.t_final, rho_bound=np.array(rho_b),
        distance_bound=np.array(dist_b), f_max=f_max, failed=np.array(failed),
    )


__all__ = ["BETAS", "SweepResult", "theorem1_sweep"]
