"""PNG figures of the paper's kinds from loaded runs.

Per run: configuration time response (paper Figs. 2b, 6a-b, 8a-b), configuration
snapshots drawn as the robot (Fig. 6c, see ``robot_drawing``), efforts and
tracking error vs time.  Per system present: the chained-coordinate phase
portrait (z1, z3) - (z1, z4) for the car - overlaying every run of that system
(Figs. 2a, 4).  Once: rho vs time on a log scale for all runs.  So
``write_figures`` writes ``3 * runs_with_states + systems + 1`` files (a run
without states contributes none, a system without v_d no portrait, and the rho
figure needs at least one v_d).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from nh_kinematics.ros_interface import LAYOUTS

from .metrics import tracking_error_series
from .robot_drawing import snapshot_figure
from .run_data import STATUS_OK, RunData
from .units import (
    CHAINED_UNITS,
    CONFIG_LABELS,
    CONFIG_UNITS,
    EFFORT_UNITS,
    PRETTY_NAMES,
    VELOCITY_LABELS,
    VELOCITY_UNITS,
    with_unit,
)

STYLES = ("-", "--", ":", "-.")  # the paper's solid / dashed / dotted
DPI = 120


def _title(run: RunData, what: str) -> str:
    return f"{run.label}: {PRETTY_NAMES.get(run.name, run.name)}, {what}"


def configuration_figure(run: RunData) -> Figure:
    """x_i(t), the paper's solid / dashed / dotted coordinates."""
    system = run.system
    assert system is not None
    t = run.t(run.states.stamp_ns)
    fig = Figure(figsize=(8.0, 4.5), layout="constrained")
    ax = fig.add_subplot()
    labels, units = CONFIG_LABELS[system.name], CONFIG_UNITS[system.name]
    for i in range(system.n):
        ax.plot(t, run.states.x[:, i], STYLES[i % len(STYLES)], color="black" if i < 3 else
                "0.4", lw=1.4, label=with_unit(labels[i], units[i]))
    for i, g in enumerate(system.goal):
        ax.axhline(g, color=f"C{i}", lw=0.6, alpha=0.5)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("configuration [" + ", ".join(dict.fromkeys(units)) + "]")
    ax.grid(alpha=0.3)
    ax.legend(title="coordinate (thin lines: goal)", fontsize=9)
    ax.set_title(_title(run, "configuration response (cf. paper Figs. 2b, 6a-b, 8a-b)"),
                 fontsize=10)
    return fig


def phase_figure(runs: Sequence[RunData]) -> Figure:
    """Chained coordinates (z1, z_last) of every run of one system."""
    system = runs[0].system
    assert system is not None
    last = system.chained_dim
    units = CHAINED_UNITS[system.name]
    fig = Figure(figsize=(7.0, 5.5), layout="constrained")
    ax = fig.add_subplot()
    for k, run in enumerate(runs):
        ok = run.desired.status == STATUS_OK
        z = run.desired.z[ok]
        if not z.size:
            continue
        color = f"C{k % 10}"
        start = run.states.x[0] if run.states.x.size else None
        where = "" if start is None else " from [" + ", ".join(f"{a:.2f}" for a in start) + "]"
        ax.plot(z[:, 0], z[:, last - 1], color=color, lw=1.3, label=f"{run.label}{where}")
        ax.plot(z[0, 0], z[0, last - 1], "o", color=color, ms=6)
        ax.plot(z[-1, 0], z[-1, last - 1], "x", color=color, ms=7)
    ax.plot(0.0, 0.0, "*", color="black", ms=12, label="goal (z = 0)")
    ax.plot([], [], "o", color="0.4", label="start")
    ax.plot([], [], "x", color="0.4", label="end")
    ax.set_xlabel(with_unit("$z_1$", units[0]))
    ax.set_ylabel(with_unit(f"$z_{last}$", units[last - 1]))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig_no = "4" if system.name == "car" else "2a"
    ax.set_title(f"{PRETTY_NAMES[system.name]}: chained coordinates ($z_1$, $z_{last}$) "
                 f"(cf. paper Fig. {fig_no})", fontsize=10)
    return fig


def effort_tracking_figure(run: RunData) -> Figure:
    """Efforts per actuator (top) and tracking error e = v_d - v (bottom) vs time."""
    system = run.system
    assert system is not None
    fig = Figure(figsize=(8.0, 6.5), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    joints = LAYOUTS[system.name].effort_joints
    eu = EFFORT_UNITS[system.name]
    if run.diagnostics.stamp_ns.size:
        t, T, src = run.t(run.diagnostics.stamp_ns), run.diagnostics.effort, "state stamp"
    else:
        t, T, src = run.t_log(run.commands.log_ns), run.commands.effort, "receive time"
    for i, name in enumerate(joints):
        if T.size:
            ax1.plot(t, T[:, i], STYLES[i], color="black", lw=1.2,
                     label=with_unit(f"$T_{i + 1}$ {name}", eu[i]))
    if run.tracker is not None and T.size and np.nanmax(np.abs(T)) > 0.8 * run.tracker.effort_limit:
        for s in (-1, 1):
            ax1.axhline(s * run.tracker.effort_limit, color="red", lw=0.8, ls="--")
    ax1.set_ylabel("effort [" + ", ".join(dict.fromkeys(eu)) + "]")
    ax1.grid(alpha=0.3)
    ax1.legend(fontsize=8)
    ax1.set_title(_title(run, f"efforts (by {src}) and tracking error"), fontsize=10)
    te, e, source = tracking_error_series(run)
    vl, vu = VELOCITY_LABELS[system.name], VELOCITY_UNITS[system.name]
    for i in range(system.r):
        if e.size:
            ax2.plot(te, e[:, i], STYLES[i], color="black", lw=1.2,
                     label=with_unit(f"$e$ of {vl[i]}", vu[i]))
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("tracking error $v_d - v$ [" + ", ".join(dict.fromkeys(vu)) + "]")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8, title=f"from {source}", title_fontsize=8)
    return fig


def rho_figure(runs: Sequence[RunData]) -> Figure:
    """rho(t) on a log scale for every run, with each run's eps."""
    fig = Figure(figsize=(8.0, 4.5), layout="constrained")
    ax = fig.add_subplot()
    eps_seen: set[float] = set()
    for k, run in enumerate(runs):
        ok = (run.desired.status == STATUS_OK) & (run.desired.rho > 0)
        if not ok.any():
            continue
        ax.semilogy(run.t(run.desired.stamp_ns[ok]), run.desired.rho[ok], color=f"C{k % 10}",
                    lw=1.2, label=f"{run.label} ({run.name})")
        if run.stabilizer is not None and run.stabilizer.eps not in eps_seen:
            eps_seen.add(run.stabilizer.eps)
            ax.axhline(run.stabilizer.eps, color="0.3", ls="--", lw=0.8)
            ax.text(ax.get_xlim()[0], run.stabilizer.eps, f" eps = {run.stabilizer.eps:g}",
                    va="bottom", fontsize=8, color="0.3")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"$\rho$ (homogeneous norm of z)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(r"distance to the goal $\rho$ (log scale); dashed: $\varepsilon$ ball",
                 fontsize=10)
    return fig


def _save(fig: Figure, path: Path, written: list[Path]) -> None:
    fig.savefig(path, dpi=DPI)
    written.append(path)


def write_figures(runs: Sequence[RunData], out_dir: Path, snapshots: int = 8) -> list[Path]:
    """Write every figure for ``runs`` into ``out_dir``; returns the paths written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    usable = [r for r in runs if r.system is not None and r.states.stamp_ns.size]
    for run in usable:
        _save(configuration_figure(run), out_dir / f"{run.label}_configuration.png", written)
        fig = snapshot_figure(run.system, run.t(run.states.stamp_ns), run.states.x, run.label,
                              snapshots)
        _save(fig, out_dir / f"{run.label}_snapshots.png", written)
        _save(effort_tracking_figure(run), out_dir / f"{run.label}_effort_tracking.png",
              written)
    by_system: dict[str, list[RunData]] = {}
    for run in runs:
        if run.system is not None and (run.desired.status == STATUS_OK).any():
            by_system.setdefault(run.name, []).append(run)
    for name, group in by_system.items():
        _save(phase_figure(group), out_dir / f"phase_{name}.png", written)
    if by_system:
        _save(rho_figure(runs), out_dir / "rho.png", written)
    return written
