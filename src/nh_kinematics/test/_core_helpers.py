"""Shared helpers for the core tests: chart sampling, finite differences, RK4."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from nh_kinematics import KinematicSystem, make_system

# (name, goal, params): paper goals and off-default goals for every system
SYSTEM_CASES: list[tuple[str, tuple[float, ...] | None, dict[str, object]]] = [
    ("two_wheel", None, {}),
    ("two_wheel", (1.0, -2.0, 2.5), {"p1": 0.7, "p2": 1.3}),
    ("car", None, {}),
    ("car", (0.5, 1.0, -0.4, 0.0), {"l": 0.8}),
    ("hopping", None, {}),
    ("hopping", (0.3, -0.2, 1.5), {"mass_ratio": 0.8}),
    ("space", None, {}),
    ("space", (0.2, -0.3, -1.2), {"p": (30.0, 12.0, 4.0, 5.0)}),
]
CASE_IDS = [f"{n}-{'paper' if g is None else 'goal'}" for n, g, _ in SYSTEM_CASES]


def build(case: tuple[str, tuple[float, ...] | None, dict[str, object]]) -> KinematicSystem:
    name, goal, params = case
    return make_system(name, goal, **params)


def sample_states(sys: KinematicSystem, rng: np.random.Generator, n: int, scale: float = 1.0):
    """Random states well inside the chart (``scale`` shrinks them toward the goal)."""
    g = sys.goal
    u = rng.uniform(-1.0, 1.0, size=(n, sys.n))
    x = np.empty((n, sys.n))
    if sys.name == "two_wheel":
        x[:, :2] = g[:2] + 3.0 * scale * u[:, :2]
        x[:, 2] = g[2] + 3.0 * scale * u[:, 2]  # |theta - goal| < 3 < pi (no wrap jump)
    elif sys.name == "car":
        x[:, :2] = g[:2] + 3.0 * scale * u[:, :2]
        x[:, 2] = g[2] + 1.0 * scale * u[:, 2]  # |theta|, |phi| < 1 rad: z2 up to ~30
        x[:, 3] = 1.0 * scale * u[:, 3]
    elif sys.name == "hopping":
        x[:, :2] = g[:2] + 2.0 * scale * u[:, :2]
        x[:, 2] = g[2] * (1.0 + 0.8 * scale * u[:, 2])
    elif sys.name == "space":
        x[:, :2] = g[:2] + 2.0 * scale * u[:, :2]
        lo = math.floor(g[2] / math.pi) * math.pi
        # th2 in the goal's interval, 0.2 rad from its ends, shrunk toward the goal
        lo_s, hi_s = lo + 0.2, lo + math.pi - 0.2
        t01 = (u[:, 2] + 1.0) / 2.0
        x[:, 2] = g[2] + scale * ((lo_s + (hi_s - lo_s) * t01) - g[2])
    else:  # pragma: no cover - every system is listed above
        raise AssertionError(sys.name)
    return x


def d5(f: Callable[[float], np.ndarray], h: float) -> np.ndarray:
    """Fourth-order central difference of ``f`` at 0: error O(h^4) + O(eps/h)."""
    return (-f(2 * h) + 8 * f(h) - 8 * f(-h) + f(-2 * h)) / (12.0 * h)


def rk4(
    f: Callable[[float, np.ndarray], np.ndarray],
    t0: float,
    y0: np.ndarray,
    dt: float,
    steps: int,
    record: Callable[[float, np.ndarray], None] | None = None,
) -> np.ndarray:
    """Fixed-step classical RK4 from (t0, y0); optional per-step recorder."""
    t, y = t0, np.array(y0, dtype=float)
    for _ in range(steps):
        k1 = f(t, y)
        k2 = f(t + dt / 2, y + dt / 2 * k1)
        k3 = f(t + dt / 2, y + dt / 2 * k2)
        k4 = f(t + dt, y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += dt
        if record is not None:
            record(t, y)
    return y


def xdot_of(sys: KinematicSystem, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    return (sys.constraint_map(x) @ v[..., None])[..., 0]
