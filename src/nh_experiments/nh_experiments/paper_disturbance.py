"""The paper's disturbance, scaled from an undisturbed run (issue #15).

The paper disturbs the two-wheel robot with "a bias of half the maximum
undisturbed control force plus Gaussian noise of a tenth of it" per
component, resampled every period; this module holds that scale's one
definition (:func:`disturbance_scale`) and the configs built from it.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from nh_kinematics.errors import NhInputError

from .batch import simulate_batch
from .closed_loop import ClosedLoopConfig, PerStart, SimResult, simulate


def disturbance_scale(result: SimResult) -> np.ndarray:
    """The "maximum undisturbed control force" F_max of each start of an undisturbed run.

    The one definition used everywhere (issue #15): the peak of |F_i| over all
    samples and over all components i of the reduced force F = B(x) T of the
    run (two-wheel: F = (p1 (T1 + T2), p2 (T1 - T2)); car: B = diag(1 + sin^2
    phi, 1); hopping and space robot: F = T).  The paper's disturbance is then
    a bias of F_max/2 plus Gaussian noise of std F_max/10 on every disturbance
    component, resampled every period.
    """
    return np.max(np.asarray(result.force_peak), axis=-1)


def max_undisturbed_control_force(config: ClosedLoopConfig) -> float:
    """:func:`disturbance_scale` of the undisturbed run of ``config`` (one start)."""
    clean = replace(config, disturbance_bias=0.0, disturbance_std=0.0,
                    record_every=config.steps)
    return float(disturbance_scale(simulate(clean)))


def with_paper_disturbance(config: ClosedLoopConfig) -> ClosedLoopConfig:
    """config with the paper's two-wheel disturbance scaled from an undisturbed run."""
    if config.system != "two_wheel":
        raise NhInputError("the paper's disturbance model is defined for the two-wheel robot")
    f_max = max_undisturbed_control_force(config)
    return replace(config, disturbance_bias=0.5 * f_max, disturbance_std=0.1 * f_max)


def paper_disturbance_per_start(
    config: ClosedLoopConfig,
    x0s: np.ndarray,
    per_start_params: PerStart | None = None,
) -> tuple[PerStart, np.ndarray]:
    """The paper's disturbance for each start of a batch, and the F_max it came from.

    F_max of start i is :func:`disturbance_scale` of an undisturbed batch run
    of ``config`` with ``per_start_params`` (for the two-wheel robot: the
    :func:`max_undisturbed_control_force` of that start; a start that fails
    keeps the peak it reached).  Returns ``(per_start_params with
    disturbance_bias = F_max/2 and disturbance_std = F_max/10, F_max)``.
    """
    base = per_start_params or PerStart()
    clean_ps = replace(base, disturbance_bias=None, disturbance_std=None)
    clean = replace(config, disturbance_bias=0.0, disturbance_std=0.0,
                    record_every=config.steps)
    f_max = disturbance_scale(simulate_batch(clean, x0s, clean_ps, on_singular="freeze"))
    return replace(base, disturbance_bias=0.5 * f_max, disturbance_std=0.1 * f_max), f_max
