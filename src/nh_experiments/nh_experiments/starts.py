"""Initial-condition boxes of the experiments (the one place they are defined) and
a seeded sampler.

The paper tests "a wide range of initial conditions".  Each system gets a box
in its own coordinates, around the paper's goal and well inside the chart of
its chained form:

=========  ======================================================  ==========================
system     box (absolute coordinates)                               chart kept clear of
=========  ======================================================  ==========================
two_wheel  x, y in [-2, 2] m; theta in [-3pi/4, 3pi/4] rad           (no singular set)
car        x, y in [-1.5, 1.5] m; theta, phi in [-0.6, 0.6] rad     |theta|, |phi| = pi/2
hopping    th1, th2 in [-1, 1] rad; r in [1, 3] m (goal r = 2)      r = 0
space      phi in [-0.6, 0.6], th1 in [-1, 1] rad;                  th2 = 0, pi
           th2 in [30, 120] deg (goal 75 deg)
=========  ======================================================  ==========================

A start is drawn uniformly from the box and kept only if it is not in the
inner half of the box: some coordinate's offset from the goal must be at
least :data:`INNER_FRACTION` of the box's extent on that side.  So every
start is a "large" displacement (distance from the goal at least half the
box), and a 100x reduction is never a reduction into the Theorem 1 ball
(rho ~ eps = 1e-3) from a start that was already close.

Starts are drawn one at a time from ``numpy.random.default_rng([seed,
system index])``, so the first n starts of a larger draw equal a draw of n
(the tests' 10 starts are the benchmark's first 10).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from nh_kinematics.errors import NhInputError

from nh_kinematics import SYSTEM_NAMES, make_system

#: Starts in the inner part of the box (offset below this fraction of the box's
#: extent on every coordinate) are rejected.
INNER_FRACTION = 0.5
#: Default seed of the experiments.
DEFAULT_SEED = 2024


@dataclass(frozen=True)
class StartBox:
    """Axis-aligned box of initial configurations of one system."""

    system: str
    low: tuple[float, ...]
    high: tuple[float, ...]
    units: tuple[str, ...]

    @property
    def goal(self) -> np.ndarray:
        return make_system(self.system).goal

    def describe(self) -> str:
        """One line per coordinate, e.g. ``x in [-2, 2] m``."""
        names = make_system(self.system).config_names
        return "; ".join(
            f"{n} in [{lo:.4g}, {hi:.4g}] {u}"
            for n, lo, hi, u in zip(names, self.low, self.high, self.units, strict=True)
        )


BOXES: dict[str, StartBox] = {
    "two_wheel": StartBox(
        "two_wheel", (-2.0, -2.0, -0.75 * math.pi), (2.0, 2.0, 0.75 * math.pi),
        ("m", "m", "rad"),
    ),
    "car": StartBox(
        "car", (-1.5, -1.5, -0.6, -0.6), (1.5, 1.5, 0.6, 0.6), ("m", "m", "rad", "rad")
    ),
    "hopping": StartBox("hopping", (-1.0, -1.0, 1.0), (1.0, 1.0, 3.0), ("rad", "rad", "m")),
    "space": StartBox(
        "space", (-0.6, -1.0, math.radians(30.0)), (0.6, 1.0, math.radians(120.0)),
        ("rad", "rad", "rad"),
    ),
}


def _relative_offset(box: StartBox, x: np.ndarray) -> np.ndarray:
    """Offset from the goal as a fraction of the box's extent on that side, in [-1, 1]."""
    g = box.goal
    lo, hi = np.asarray(box.low), np.asarray(box.high)
    d = x - g
    return np.where(d >= 0.0, d / (hi - g), d / (g - lo))


def sample_starts(system: str, n: int, seed: int = DEFAULT_SEED) -> np.ndarray:
    """``n`` seeded starts ``[n, dim]`` from the system's box (module docstring)."""
    if system not in BOXES:
        raise NhInputError(f"no start box for system {system!r}; expected one of {SYSTEM_NAMES}")
    if not (isinstance(n, int) and n >= 1):
        raise NhInputError(f"number of starts n={n!r} must be a positive int")
    box = BOXES[system]
    rng = np.random.default_rng([int(seed), SYSTEM_NAMES.index(system)])
    lo, hi = np.asarray(box.low), np.asarray(box.high)
    out: list[np.ndarray] = []
    while len(out) < n:
        x = rng.uniform(lo, hi)
        if np.max(np.abs(_relative_offset(box, x))) >= INNER_FRACTION:
            out.append(x)
    starts = np.array(out)
    make_system(system).check_state(starts, margin=0.1)
    return starts


__all__ = ["BOXES", "DEFAULT_SEED", "INNER_FRACTION", "StartBox", "sample_starts"]
