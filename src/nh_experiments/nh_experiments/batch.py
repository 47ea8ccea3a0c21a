"""Many starts at once on either engine: :func:`simulate_batch`.

The engines are the numpy loop over the batch axis (:mod:`~nh_experiments.closed_loop`,
the reference) and the same loop compiled per start (:mod:`~nh_experiments.compiled`,
numba, an optional extra: imported only when a compiled loop is built). This module sits
above both, so neither imports the other's runner.
"""

from __future__ import annotations

import numpy as np
from nh_compiled.module_cache import numba_installed
from nh_kinematics.errors import NhInputError

from .closed_loop import ClosedLoopConfig, PerStart, SimResult, simulate_batch_numpy
from .compiled import simulate_batch_compiled


def fastest_engine() -> str:
    """``"compiled"`` where numba (an optional extra) is installed, else ``"numpy"``: the
    engines agree to rounding, the compiled one is 4-7x faster at batch 1000."""
    return "compiled" if numba_installed() else "numpy"


def simulate_batch(
    config: ClosedLoopConfig,
    x0s: np.ndarray,
    per_start_params: PerStart | None = None,
    on_singular: str = "raise",
) -> SimResult:
    """Run many initial conditions at once; x0s is (B, n).

    ``per_start_params`` varies gains / eps / disturbance across the starts;
    ``on_singular="freeze"`` stops failing starts instead of raising
    (:mod:`~nh_experiments.closed_loop`'s docstring).  ``config.x0`` is not used.
    ``config.engine`` runs it: numpy over the batch axis (the reference) or the same
    loop compiled (:mod:`nh_experiments.compiled`); the results agree to rounding.
    """
    x0s = np.asarray(x0s, dtype=float)
    if x0s.ndim != 2:
        raise NhInputError(f"simulate_batch: x0s has shape {x0s.shape}, expected (B, n)")
    if on_singular not in ("raise", "freeze"):
        raise NhInputError(f"on_singular={on_singular!r}: expected 'raise' or 'freeze'")
    run = simulate_batch_compiled if config.engine == "compiled" else simulate_batch_numpy
    return run(config, x0s, per_start_params, freeze=on_singular == "freeze")


__all__ = ["fastest_engine", "simulate_batch"]
