"""Comparison figures of the experiments (matplotlib, Agg backend, PNG).

* :func:`plot_comparison` -- one system, every controller of a baseline
  run: rho(t) (median line, band between the best and worst start, log
  scale) and, for the mobile robots, the position error with Nav2's 0.25 m
  goal tolerance as a reference line.
* :func:`plot_reproduction` -- rho(t) of the paper's and the reference gains
  for each system (median and min-max band).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .baselines import NAV2_XY_TOLERANCE  # noqa: E402
from .closed_loop import SimResult  # noqa: E402
from .metrics import chained_rho, goal_offset  # noqa: E402


def _band(ax, t: np.ndarray, y: np.ndarray, label: str, color=None) -> None:
    y = np.clip(y, 1e-8, None)
    line = ax.semilogy(t, np.median(y, axis=1), label=label, color=color, lw=1.4)[0]
    ax.fill_between(t, y.min(axis=1), y.max(axis=1), color=line.get_color(), alpha=0.15, lw=0)


def plot_comparison(results: dict[str, SimResult], path: Path, title: str) -> Path:
    """rho(t) per controller (and position error for mobile robots); saves ``path``."""
    system = next(iter(results.values())).config.system
    mobile = system in ("two_wheel", "car")
    fig, axes = plt.subplots(1, 2 if mobile else 1, figsize=(12 if mobile else 7, 4.8),
                             squeeze=False)
    ax = axes[0, 0]
    for name, res in results.items():
        _band(ax, res.t, chained_rho(system, res.x), name)
    ax.axhline(1e-3, color="k", ls=":", lw=0.8, label="eps = 1e-3 (Theorem 1 ball)")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("rho (homogeneous norm of z) [-]")
    ax.set_title(f"{title}: rho(t), median and min-max band")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    if mobile:
        ax = axes[0, 1]
        for name, res in results.items():
            off = goal_offset(system, res.x)
            _band(ax, res.t, np.hypot(off[..., 0], off[..., 1]), name)
        ax.axhline(NAV2_XY_TOLERANCE, color="r", ls="--", lw=1.0,
                   label="Nav2 default xy_goal_tolerance 0.25 m")
        ax.set_xlabel("time t [s]")
        ax.set_ylabel("position error |(x, y) - goal| [m]")
        ax.set_title(f"{title}: position error")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_reproduction(runs: dict[str, dict[str, SimResult]], path: Path) -> Path:
    """One panel per system: rho(t) of each gain set (``runs[system][gains]``)."""
    systems = list(runs)
    fig, axes = plt.subplots(1, len(systems), figsize=(4.2 * len(systems), 4.2), squeeze=False)
    for ax, system in zip(axes[0], systems, strict=True):
        for name, res in runs[system].items():
            _band(ax, res.t, chained_rho(system, res.x), name)
        ax.axhline(1e-3, color="k", ls=":", lw=0.8)
        ax.set_title(system)
        ax.set_xlabel("time t [s]")
        ax.set_ylabel("rho [-]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
    fig.suptitle("Paper gains (k = 10) vs reference gains (k = 100): rho(t), median and band")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["plot_comparison", "plot_reproduction"]
