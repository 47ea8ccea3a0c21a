"""The plant tests' systems and random configurations / velocities (numpy only)."""

from __future__ import annotations

import numpy as np

SYSTEMS = ("two_wheel", "car", "hopping", "space")
MOBILE = ("two_wheel", "car")
SYMMETRIC = ("hopping", "space")


def random_states(name: str, rng: np.random.Generator, size: int) -> np.ndarray:
    """Configurations x[size, n] inside each model's domain."""
    ang = lambda: rng.uniform(-np.pi, np.pi, size)  # noqa: E731
    if name == "two_wheel":
        return np.stack([rng.uniform(-2, 2, size), rng.uniform(-2, 2, size), ang()], -1)
    if name == "car":
        return np.stack([rng.uniform(-2, 2, size), rng.uniform(-2, 2, size), ang(),
                         rng.uniform(-1.2, 1.2, size)], -1)
    if name == "hopping":
        return np.stack([ang(), ang(), rng.uniform(0.5, 3.0, size)], -1)
    return np.stack([ang(), ang(), ang()], -1)


def random_velocities(rng: np.random.Generator, size: int, scale: float = 0.5) -> np.ndarray:
    """Reduced velocities v[size, 2]."""
    return scale * rng.standard_normal((size, 2))
