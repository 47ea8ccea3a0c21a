"""Energy: conservation without input, and the power balance with input."""

from __future__ import annotations

import numpy as np
import pytest

# plant_reference builds the full models with sympy (python3-sympy, a test_depend);
# a Python without it (e.g. a minimal ROS install) skips this module.
pytest.importorskip("sympy")

from nh_plant.dynamics import make_plant
from plant_reference import full_model
from plant_samples import SYSTEMS, random_states

DT = 0.002
SUBSTEPS = 4  # the plant's default: h = 0.5 ms


def _initial_conditions(name: str, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Four states with random nonzero velocities, chosen so that the free motion
    stays inside the domain for 20 s.  Car: the free steering angle drifts to the
    singularity pi/2 when reversing (u < 0) or when the steering rate is large
    against u, so here u >= 0.4, |phidot| <= 0.2, |phi0| <= 0.5."""
    x = random_states(name, rng, 4)
    v = rng.uniform(0.2, 0.8, (4, 2)) * rng.choice([-1.0, 1.0], (4, 2))
    if name == "car":
        x[:, 3] = rng.uniform(-0.5, 0.5, 4)
        v[:, 0] = np.abs(v[:, 0]) + 0.2
        v[:, 1] *= 0.25
    return x, v


@pytest.mark.parametrize("name", SYSTEMS)
def test_kinetic_energy_conserved_without_input(name: str) -> None:
    """T = 0, no disturbance: KE = 1/2 xdot^T H*_ref xdot (xdot = R v, H*_ref from the
    reference model) is constant to 1e-8 relative over 20 s at dt = 2 ms with
    4 RK4 substeps, and the motion is not trivial (v changes)."""
    rng = np.random.default_rng(2024)
    plant, ref = make_plant(name), full_model(name)
    T = np.zeros(2)
    for x, v in zip(*_initial_conditions(name, rng), strict=True):
        e0 = ref.kinetic(x, plant.constraint_map(x) @ v)
        assert e0 > 0.01
        assert float(plant.kinetic_energy(x, v)) == pytest.approx(e0, rel=1e-13)
        v0, worst = v, 0.0
        for k in range(10000):
            x, v = plant.step(x, v, T, dt=DT, substeps=SUBSTEPS)
            if k % 20 == 19:
                e = ref.kinetic(x, plant.constraint_map(x) @ v)
                worst = max(worst, abs(e - e0) / e0)
        assert worst < 1e-8
        if name != "two_wheel":  # two-wheel: free motion has constant v
            assert np.abs(v - v0).max() > 1e-3


@pytest.mark.parametrize("name", SYSTEMS)
def test_power_balance(name: str) -> None:
    """d(KE)/dt = v^T B T: central difference of KE over two steps of 0.1 ms with T
    held, against the power at the middle state.  Error O(h^2) ~ 1e-8 relative."""
    rng = np.random.default_rng(99)
    plant = make_plant(name)
    x0 = random_states(name, rng, 50)
    v0 = rng.standard_normal((50, 2))
    T = 3.0 * rng.standard_normal((50, 2))
    h = 1e-4
    x1, v1 = plant.step(x0, v0, T, dt=h, substeps=2)
    x2, v2 = plant.step(x1, v1, T, dt=h, substeps=2)
    dKE = (plant.kinetic_energy(x2, v2) - plant.kinetic_energy(x0, v0)) / (2 * h)
    power = np.einsum("bi,bij,bj->b", v1, plant.actuator_map(x1), T)
    assert np.median(np.abs(power)) > 1.0  # the input does real work
    scale = np.abs(power) + 1.0
    np.testing.assert_allclose(dKE / scale, power / scale, atol=1e-6)
