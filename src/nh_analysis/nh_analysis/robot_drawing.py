"""Stick drawings of the four robots, and the configuration-snapshot figure (paper Fig. 6c).

Geometry and conventions (matching ``nh_kinematics``):

- two-wheel robot: axle centre (x, y); it travels along ``(-sin th, cos th)``
  (the wheels' axle is ``(cos th, sin th)``), drawn as a body pointing in the
  direction of travel with its two wheels on the axle; size from the path;
- car: rear-axle centre (x, y), heading th, wheel base l (the kinematic
  parameter), front wheels steered by phi;
- hopping robot: body pinned at its centre, rotated by th1, and a leg of
  length r at the absolute angle th2 measured from the downward vertical,
  with the leg's point mass at its end;
- space robot: vehicle pinned at its centre, rotated by phi; two links of
  length l = 1 at the absolute angles phi + th1 and phi + th1 + th2, point
  masses at their distal ends.

The mobile robots are drawn at their positions along the path; the pinned
robots side by side, one frame per sampled time, the goal configuration last.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon

from .units import PRETTY_NAMES

LINK_LENGTH = 1.0  # space robot links (paper: l = 1)
CMAP = "viridis"


def _place(p: np.ndarray, ex: np.ndarray, ey: np.ndarray, pts: list[tuple[float, float]]
           ) -> np.ndarray:
    """Local (u, w) points -> world, with u along ex and w along ey."""
    return np.array([p + u * ex + w * ey for u, w in pts])


def _segment(ax: Axes, a: np.ndarray, b: np.ndarray, color: object, lw: float,
             style: str = "-", z: float = 3) -> None:
    ax.plot([a[0], b[0]], [a[1], b[1]], style, color=color, lw=lw, solid_capstyle="butt",
            zorder=z)


def draw_two_wheel(ax: Axes, x: np.ndarray, size: float, color: object,
                   style: str = "-") -> None:
    """Body pointing along the direction of travel, wheels on the axle through (x, y)."""
    p = np.asarray(x[:2], dtype=float)
    th = float(x[2])
    fwd = np.array([-math.sin(th), math.cos(th)])
    axle = np.array([math.cos(th), math.sin(th)])
    body = [(-0.25, -0.4), (0.45, -0.4), (0.75, 0.0), (0.45, 0.4), (-0.25, 0.4)]
    pts = _place(p, fwd, axle, [(u * size, w * size) for u, w in body])
    ax.add_patch(Polygon(pts, closed=True, fill=style == "-", facecolor=color, alpha=0.35,
                         edgecolor=color, lw=1.2, ls=style, zorder=3))
    for side in (-0.5, 0.5):
        c = p + side * size * axle
        _segment(ax, c - 0.22 * size * fwd, c + 0.22 * size * fwd, color, 3.0, style)
    _segment(ax, p - 0.5 * size * axle, p + 0.5 * size * axle, color, 0.8, style)


def draw_car(ax: Axes, x: np.ndarray, wheel_base: float, color: object,
             style: str = "-") -> None:
    """Body from the rear axle (x, y) forward by the wheel base, front wheels steered."""
    p = np.asarray(x[:2], dtype=float)
    th, ph = float(x[2]), float(x[3])
    h = np.array([math.cos(th), math.sin(th)])
    n = np.array([-math.sin(th), math.cos(th)])
    L = wheel_base
    body = [(-0.2, -0.28), (1.2, -0.28), (1.2, 0.28), (-0.2, 0.28)]
    pts = _place(p, h, n, [(u * L, w * L) for u, w in body])
    ax.add_patch(Polygon(pts, closed=True, fill=style == "-", facecolor=color, alpha=0.3,
                         edgecolor=color, lw=1.2, ls=style, zorder=3))
    half = 0.16 * L
    front = p + L * h
    steer = np.array([math.cos(th + ph), math.sin(th + ph)])
    for side in (-0.38, 0.38):
        c = p + side * L * n
        _segment(ax, c - half * h, c + half * h, color, 3.0, style)
        c = front + side * L * n
        _segment(ax, c - half * steer, c + half * steer, color, 3.0, style)
    _segment(ax, p - 0.38 * L * n, p + 0.38 * L * n, color, 0.8, style)
    _segment(ax, front - 0.38 * L * n, front + 0.38 * L * n, color, 0.8, style)


def draw_hopping(ax: Axes, x: np.ndarray, centre: np.ndarray, body: float, color: object,
                 style: str = "-") -> None:
    """Body rotated by th1 about the pivot, leg of length r at th2 from the downward vertical."""
    th1, th2, r = (float(a) for a in x[:3])
    ex = np.array([math.cos(th1), math.sin(th1)])
    ey = np.array([-math.sin(th1), math.cos(th1)])
    box = [(-0.5, -0.25), (0.5, -0.25), (0.5, 0.25), (-0.5, 0.25)]
    pts = _place(centre, ex, ey, [(u * body, w * body) for u, w in box])
    ax.add_patch(Polygon(pts, closed=True, fill=style == "-", facecolor=color, alpha=0.3,
                         edgecolor=color, lw=1.2, ls=style, zorder=3))
    foot = centre + r * np.array([math.sin(th2), -math.cos(th2)])
    _segment(ax, centre, foot, color, 2.0, style)
    ax.add_patch(Circle(centre, 0.06 * body, color=color, zorder=4))
    ax.add_patch(Circle(foot, 0.1 * body, color=color, fill=style == "-", zorder=4))


def draw_space(ax: Axes, x: np.ndarray, centre: np.ndarray, color: object,
               style: str = "-", link: float = LINK_LENGTH) -> None:
    """Vehicle rotated by phi, two links of length ``link`` with end masses."""
    phi, th1, th2 = (float(a) for a in x[:3])
    ex = np.array([math.cos(phi), math.sin(phi)])
    ey = np.array([-math.sin(phi), math.cos(phi)])
    half = 0.4 * link
    box = [(-half, -half), (half, -half), (half, half), (-half, half)]
    ax.add_patch(Polygon(_place(centre, ex, ey, box), closed=True, fill=style == "-",
                         facecolor=color, alpha=0.3, edgecolor=color, lw=1.2, ls=style,
                         zorder=3))
    a1, a2 = phi + th1, phi + th1 + th2
    elbow = centre + link * np.array([math.cos(a1), math.sin(a1)])
    tip = elbow + link * np.array([math.cos(a2), math.sin(a2)])
    _segment(ax, centre, elbow, color, 2.0, style)
    _segment(ax, elbow, tip, color, 2.0, style)
    for pt in (centre, elbow):
        ax.add_patch(Circle(pt, 0.05 * link, color=color, zorder=4))
    for pt in (elbow, tip):
        ax.add_patch(Circle(pt, 0.09 * link, color=color, fill=style == "-", zorder=4))


def snapshot_indices(x: np.ndarray, count: int) -> np.ndarray:
    """Sample indices evenly spaced along the configuration path (cumulative |dx|), first
    and last included, so the drawings follow the motion instead of piling up at the goal."""
    if not x.shape[0]:
        return np.zeros(0, dtype=int)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(x, axis=0), axis=1))])
    if arc[-1] <= 0.0:
        return np.array([0, x.shape[0] - 1]) if x.shape[0] > 1 else np.array([0])
    idx = np.searchsorted(arc, np.linspace(0.0, arc[-1], max(count, 2))).clip(0, x.shape[0] - 1)
    return np.unique(np.append(idx, x.shape[0] - 1))


def _mobile(ax: Axes, system: object, t: np.ndarray, x: np.ndarray, idx: np.ndarray,
            colors: list) -> None:
    name = system.name  # type: ignore[attr-defined]
    ax.plot(x[:, 0], x[:, 1], color="0.55", lw=1.0, zorder=1, label="path of (x, y)")
    extent = float(max(np.ptp(x[:, 0]), np.ptp(x[:, 1]), 0.2))
    goal = np.asarray(system.goal)  # type: ignore[attr-defined]
    if name == "two_wheel":
        size = 0.12 * extent
        for k, c in zip(idx, colors, strict=True):
            draw_two_wheel(ax, x[k], size, c)
        draw_two_wheel(ax, goal, size, "black", "--")
        label_offset = 0.9 * size
    else:
        base = float(getattr(system, "l", 0.5))
        for k, c in zip(idx, colors, strict=True):
            draw_car(ax, x[k], base, c)
        draw_car(ax, goal, base, "black", "--")
        label_offset = 0.6 * base
    for k in idx[:-1]:
        ax.annotate(f"{t[k]:.1f} s", xy=(x[k, 0], x[k, 1]), xytext=(x[k, 0] + label_offset,
                    x[k, 1] + label_offset), fontsize=7, color="0.1", zorder=5,
                    bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none",
                          "alpha": 0.75})
    ax.plot([], [], "--", color="black", label="goal configuration")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)


FRAMES_PER_ROW = 5


def _pinned(ax: Axes, system: object, t: np.ndarray, x: np.ndarray, idx: np.ndarray,
            colors: list) -> tuple[float, float]:
    """Frames in rows of FRAMES_PER_ROW; returns the drawing's (width, height) in metres."""
    name = system.name  # type: ignore[attr-defined]
    goal = np.asarray(system.goal)  # type: ignore[attr-defined]
    if name == "hopping":
        reach = float(max(np.max(x[idx, 2]), goal[2]))
        body = 0.5 * float(goal[2])
    else:
        reach = 2.0 * LINK_LENGTH
        body = 0.0
    spacing = 2.0 * reach + 0.5
    row_height = 2.0 * reach + 1.0
    frames = [*[(x[k], c, "-", f"t = {t[k]:.2f} s") for k, c in zip(idx, colors, strict=True)],
              (goal, "black", "--", "goal")]
    cols = min(FRAMES_PER_ROW, len(frames))
    rows = -(-len(frames) // cols)
    for j, (state, color, style, text) in enumerate(frames):
        centre = np.array([(j % cols) * spacing, -(j // cols) * row_height])
        if name == "hopping":
            draw_hopping(ax, state, centre, body, color, style)
        else:
            draw_space(ax, state, centre, color, style)
        ax.text(centre[0], centre[1] - reach - 0.1, text, ha="center", va="top", fontsize=8)
    ax.set_xlim(-0.5 * spacing, (cols - 0.5) * spacing)
    ax.set_ylim(-(rows - 1) * row_height - reach - 0.6, reach + 0.2)
    ax.set_aspect("equal")
    ax.set_xlabel(f"[m]   (one frame per sampled time, pivots {spacing:.1f} m apart)")
    ax.set_ylabel("[m]")
    ax.grid(alpha=0.2)
    return cols * spacing, rows * row_height


def snapshot_figure(system: object, t: np.ndarray, x: np.ndarray, label: str,
                    count: int = 8) -> Figure:
    """Configurations of one run at sampled times, drawn as the robot."""
    name = system.name  # type: ignore[attr-defined]
    mobile = name in ("two_wheel", "car")
    idx = snapshot_indices(x[:, :2] if mobile else x, count)
    fig = Figure(figsize=(7.5, 6.0), layout="constrained")
    ax = fig.add_subplot()
    norm = Normalize(vmin=float(t[0]), vmax=float(t[-1]) if t[-1] > t[0] else float(t[0]) + 1)
    sm = ScalarMappable(norm=norm, cmap=CMAP)
    colors = [sm.to_rgba(float(t[k])) for k in idx]
    if mobile:
        _mobile(ax, system, t, x, idx, colors)
    else:
        width, height = _pinned(ax, system, t, x, idx, colors)
        fig.set_size_inches(11.0, min(9.0, max(3.5, 11.0 * height / width + 1.0)))
    fig.colorbar(sm, ax=ax, label="time [s]", shrink=0.8)
    ax.set_title(f"{label}: {PRETTY_NAMES.get(name, name)}, configurations at sampled times "
                 "(cf. paper Fig. 6c)", fontsize=10)
    return fig
