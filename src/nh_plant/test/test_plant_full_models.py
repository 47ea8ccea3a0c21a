"""Reduced plant trajectories vs the independent full models.

Mobile robots: the full constrained model (1) with multipliers (saddle-point
solve every evaluation, RK4 in all n coordinates, started on the constraint).
Symmetric robots: the full unreduced Lagrangian dynamics (the body angle an
unactuated coordinate), started from rest; its angular momentum must stay at
zero and the plant must follow it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

# plant_reference builds the full models with sympy (python3-sympy, a test_depend);
# a Python without it (e.g. a minimal ROS install) skips this module.
pytest.importorskip("sympy")

from nh_plant.disturbance import PeriodicGaussianDisturbance
from nh_plant.dynamics import Plant, make_plant
from plant_reference import full_model

DT = 0.002


def _run_plant(
    plant: Plant,
    x0: np.ndarray,
    v0: np.ndarray,
    efforts: Callable[[int], np.ndarray],
    steps: int,
    disturbances: Callable[[int], np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    xs, vs = [x0], [v0]
    x, v = x0, v0
    for k in range(steps):
        d = None if disturbances is None else disturbances(k)
        x, v = plant.step(x, v, efforts(k), dt=DT, substeps=4, disturbance=d)
        xs.append(x)
        vs.append(v)
    return np.array(xs), np.array(vs)


def _reduced_velocity(plant: Plant, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """v with R(q) v = qd (least squares; exact on the constraint)."""
    return np.array([np.linalg.lstsq(plant.constraint_map(a), b, rcond=None)[0]
                     for a, b in zip(q, qd, strict=True)])


MOBILE_CASES = {
    "two_wheel": (np.array([1.0, -0.5, 0.7]), np.array([0.4, -0.3]),
                  lambda k: np.array([3.0 * np.sin(1.1 * k * DT), 2.0 * np.cos(0.7 * k * DT)])),
    "car": (np.array([1.0, -0.5, 0.3, 0.2]), np.array([0.4, -0.1]),
            lambda k: np.array([5.0 * np.sin(1.3 * k * DT), 2.0 * np.sin(0.9 * k * DT + 0.5)])),
}


@pytest.mark.parametrize("name", list(MOBILE_CASES))
def test_mobile_reduced_matches_constrained_full_model(name: str) -> None:
    """5 s under sinusoidal efforts: plant and model (1) agree in x and v.

    Required: 1e-6.  Asserted: 1e-9 (observed about 6e-14: both are RK4 with
    h <= 0.5 ms on smooth motion, so only rounding separates them).
    """
    plant, ref = make_plant(name), full_model(name)
    x0, v0, efforts = MOBILE_CASES[name]
    steps = 2500
    xs, vs = _run_plant(plant, x0, v0, efforts, steps)
    qs, qds = ref.simulate(x0, plant.constraint_map(x0) @ v0, efforts, steps, DT, substeps=8)
    # the motion is not trivial ...
    assert np.ptp(xs[:, 2]) > 0.3 and np.abs(vs).max() > 0.5
    # ... the reference stays on its constraint ...
    assert max(np.abs(ref.constraint(q) @ qd).max() for q, qd in zip(qs, qds, strict=True)) < 1e-9
    # ... and the two agree
    np.testing.assert_allclose(xs, qs, atol=1e-9, rtol=0)
    np.testing.assert_allclose(vs, _reduced_velocity(plant, qs, qds), atol=1e-9, rtol=0)


def test_two_wheel_disturbed_matches_constrained_full_model() -> None:
    """The world-frame disturbance, held per period, enters the plant as R^T (d1, d2, 0)."""
    plant, ref = make_plant("two_wheel"), full_model("two_wheel")
    x0, v0, efforts = MOBILE_CASES["two_wheel"]
    dist = PeriodicGaussianDisturbance(bias=1.5, noise_std=0.3, seed=7)
    steps = 1000
    xs, vs = _run_plant(plant, x0, v0, efforts, steps, dist.value)
    qs, qds = ref.simulate(x0, plant.constraint_map(x0) @ v0, efforts, steps, DT, substeps=8,
                           disturbances=dist.value)
    undisturbed, _ = _run_plant(plant, x0, v0, efforts, steps)
    assert np.abs(undisturbed - xs).max() > 0.1  # the disturbance matters
    np.testing.assert_allclose(xs, qs, atol=1e-9, rtol=0)
    np.testing.assert_allclose(vs, _reduced_velocity(plant, qs, qds), atol=1e-9, rtol=0)


#: The shape (invariant) velocities of the full model's coordinates (paper Section 2):
#: hopping: hip angle th2 - th1 and r; space: the relative joint angles.
SHAPE_VELOCITY: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "hopping": lambda qd: np.stack([qd[:, 1] - qd[:, 0], qd[:, 2]], axis=-1),
    "space": lambda qd: qd[:, 1:],
}

SYMMETRIC_CASES = {
    "hopping": (np.array([0.3, -0.4, 1.6]),
                lambda k: np.array([4.0 * np.sin(0.8 * k * DT), 3.0 * np.sin(1.7 * k * DT) - 0.6])),
    "space": (np.array([0.2, -0.5, 1.2]),
              lambda k: np.array([2.0 * np.sin(0.9 * k * DT), 1.5 * np.cos(1.3 * k * DT)])),
}


@pytest.mark.parametrize("name", list(SYMMETRIC_CASES))
def test_symmetric_reduced_matches_full_lagrangian(name: str) -> None:
    """20 s from rest: the full model keeps zero momentum (< 1e-9), the plant agrees
    with it to 1e-10 in x and v (observed < 1e-12), and the plant's own trajectory
    has momentum (reference angular momentum of xdot = R v) < 1e-9."""
    plant, ref = make_plant(name), full_model(name)
    x0, efforts = SYMMETRIC_CASES[name]
    steps = 10000
    xs, vs = _run_plant(plant, x0, np.zeros(2), efforts, steps)
    qs, qds = ref.simulate(x0, np.zeros(3), efforts, steps, DT, substeps=4)
    assert np.ptp(xs[:, 0]) > 0.3 and np.abs(vs).max() > 0.5  # body really counter-rotates
    full_momentum = np.array([ref.momentum(q, qd) for q, qd in zip(qs, qds, strict=True)])
    assert np.abs(full_momentum).max() < 1e-9
    plant_momentum = np.array([ref.momentum(x, plant.constraint_map(x) @ v)
                               for x, v in zip(xs, vs, strict=True)])
    assert np.abs(plant_momentum).max() < 1e-9
    if name == "hopping":
        assert xs[:, 2].min() > 0.5  # the leg stays well away from r = 0
    np.testing.assert_allclose(xs, qs, atol=1e-10, rtol=0)
    # the plant's v is the rate of the shape coordinates of the full model
    np.testing.assert_allclose(vs, SHAPE_VELOCITY[name](qds), atol=1e-10, rtol=0)
