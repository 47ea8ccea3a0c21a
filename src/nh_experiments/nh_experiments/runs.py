"""Running groups of experiments as one batch, and splitting the result.

Per-start parameters (:class:`~nh_experiments.closed_loop.PerStart`) let one
``simulate_batch`` call hold several variants (gain sets, beta values) of
the same starts; each 2 ms step then costs about as much as for one variant,
because the batched blocks' cost is dominated by per-call overhead at these
batch sizes.  :func:`run_variants` does that and hands back one
:class:`~nh_experiments.closed_loop.SimResult` per variant.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np
from nh_adaptive_tracker.tracker import TrackerGains

from . import protocol
from .batch import simulate_batch
from .closed_loop import ClosedLoopConfig, PerStart, SimResult


@dataclass(frozen=True)
class Variant:
    """One variant of a batch: tracker gains, ball radius, disturbance scale.

    ``adaptive=False`` runs the adaptive tracker with beta = 0: f, A, B stay
    zero and F = k e, i.e. the proportional baseline, in the same batch.
    """

    name: str
    gains: TrackerGains
    eps: float = protocol.EPS
    disturbance_bias: np.ndarray | float = 0.0  # per start [S] or scalar
    disturbance_std: np.ndarray | float = 0.0
    adaptive: bool = True


def base_config(system: str, t_final: float, **overrides) -> ClosedLoopConfig:
    """The protocol's config (2 ms, RK4 x4, recording every 0.1 s) for ``system``."""
    kw = dict(
        system=system, x0=np.zeros(0), t_final=t_final, dt=protocol.DT,
        substeps=protocol.SUBSTEPS, eps=protocol.EPS, record_every=protocol.RECORD_EVERY,
    )
    kw.update(overrides)
    return ClosedLoopConfig(**kw)


def select(result: SimResult, idx: slice | np.ndarray) -> SimResult:
    """The starts ``idx`` of a batch result (arrays sliced on their batch axis)."""
    out = {}
    for f in fields(result):
        val = getattr(result, f.name)
        if f.name in ("t", "config"):
            out[f.name] = val
        elif f.name in ("x_final", "v_final", "force_peak", "effort_peak", "effort_rms",
                        "failed_at"):
            out[f.name] = val[idx]
        else:
            out[f.name] = val[:, idx]
    return SimResult(**out)


def run_variants(
    config: ClosedLoopConfig,
    starts: np.ndarray,
    variants: list[Variant],
    on_singular: str = "freeze",
) -> dict[str, SimResult]:
    """Run every variant from every start in one batch; results keyed by variant name.

    Start i of every variant uses disturbance stream key i (the same
    disturbance sequence for all variants).  The config's gains are replaced
    by each variant's (via per-start gains), so ``config.tracker`` must be
    ``"adaptive"`` unless there is a single variant.
    """
    s = len(starts)
    if len(variants) == 1 and config.tracker != "adaptive":
        v = variants[0]
        cfg = replace(config, gains=v.gains, eps=v.eps)
        ps = PerStart(
            disturbance_bias=np.broadcast_to(v.disturbance_bias, (s,)).astype(float),
            disturbance_std=np.broadcast_to(v.disturbance_std, (s,)).astype(float),
        )
        return {v.name: simulate_batch(cfg, starts, ps, on_singular=on_singular)}

    def cat(fn) -> np.ndarray:
        return np.concatenate([np.broadcast_to(np.asarray(fn(v), dtype=float), (s,))
                               for v in variants])

    ps = PerStart(
        k=cat(lambda v: v.gains.k),
        sigma=cat(lambda v: v.gains.sigma),
        beta=cat(lambda v: v.gains.beta if v.adaptive else 0.0),
        eps=cat(lambda v: v.eps),
        disturbance_bias=cat(lambda v: v.disturbance_bias),
        disturbance_std=cat(lambda v: v.disturbance_std),
        noise_key=np.tile(np.arange(s), len(variants)),
    )
    x0s = np.tile(starts, (len(variants), 1))
    res = simulate_batch(config, x0s, ps, on_singular=on_singular)
    return {v.name: select(res, slice(i * s, (i + 1) * s)) for i, v in enumerate(variants)}


__all__ = ["Variant", "base_config", "run_variants", "select"]
