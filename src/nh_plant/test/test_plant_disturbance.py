"""The paper's two-wheel disturbance: bias + Gaussian noise, one draw per period."""

from __future__ import annotations

import numpy as np
import pytest
from nh_plant.disturbance import PeriodicGaussianDisturbance, paper_disturbance
from nh_plant.dynamics import make_plant
from nh_plant.errors import PlantInputError


def test_seeded_reproducibility() -> None:
    a = PeriodicGaussianDisturbance(1.0, 0.2, seed=3)
    b = PeriodicGaussianDisturbance(1.0, 0.2, seed=3)
    c = PeriodicGaussianDisturbance(1.0, 0.2, seed=4)
    seq_a = np.array([a.value(k) for k in range(100)])
    # query order does not matter: b is read backwards
    seq_b = np.array([b.value(k) for k in reversed(range(100))])[::-1]
    np.testing.assert_array_equal(seq_a, seq_b)
    assert np.abs(seq_a - np.array([c.value(k) for k in range(100)])).max() > 0.1
    a.reset()
    np.testing.assert_array_equal(a.value(57), seq_a[57])


def test_sample_mean_and_std_match_bias_and_noise() -> None:
    bias, std, n = np.array([2.0, -1.0]), np.array([0.4, 0.1]), 40000
    dist = PeriodicGaussianDisturbance(bias, std, seed=11)
    d = np.array([dist.value(k) for k in range(n)])
    assert d.shape == (n, 2)
    # 5-sigma bounds for the sample mean and the sample standard deviation
    np.testing.assert_array_less(np.abs(d.mean(0) - bias), 5 * std / np.sqrt(n))
    np.testing.assert_array_less(np.abs(d.std(0) - std), 5 * std / np.sqrt(2 * n))
    # components are independent
    assert abs(np.corrcoef(d.T)[0, 1]) < 5 / np.sqrt(n)


def test_zero_order_hold_within_a_period() -> None:
    dist = PeriodicGaussianDisturbance(0.0, 1.0, period=0.002, seed=5)
    for k in (0, 1, 17, 499):
        t0 = k * 0.002
        held = dist.value(k)
        for t in (t0, t0 + 0.0005, t0 + 0.0019999):
            np.testing.assert_array_equal(dist.at_time(t), held)
        assert np.abs(dist.at_time(t0 + 0.002) - held).max() > 0  # next period differs


def test_plant_holds_world_force_over_the_period() -> None:
    """Within a step the world force is constant while its reduced image turns with
    theta: the step equals one with the same d however finely it is sub-stepped,
    and differs from holding the *reduced* force at its initial value."""
    plant = make_plant("two_wheel")
    x, v, T, d = np.array([0.0, 0.0, 0.3]), np.array([0.5, 2.0]), np.zeros(2), np.array([3.0, -2.0])
    fine = plant.step(x, v, T, dt=0.05, substeps=400, disturbance=d)
    coarse = plant.step(x, v, T, dt=0.05, substeps=50, disturbance=d)
    np.testing.assert_allclose(fine[0], coarse[0], atol=1e-12)
    np.testing.assert_allclose(fine[1], coarse[1], atol=1e-12)
    # holding the reduced force F_d(x0) instead (as an effort) gives a different motion
    Fd = plant.generalized_force_from_disturbance(x, d)
    as_effort = np.array([Fd[0] / 2, Fd[0] / 2])  # p1 = 1: F1 = T1 + T2, F2 = T1 - T2 = 0
    frozen = plant.step(x, v, as_effort, dt=0.05, substeps=400)
    assert np.abs(frozen[1] - fine[1]).max() > 1e-4


def test_generalized_force_is_world_force_projected() -> None:
    plant = make_plant("two_wheel")
    th = np.linspace(-3, 3, 7)
    x = np.stack([np.zeros(7), np.zeros(7), th], -1)
    d = np.array([1.5, -0.5])
    Fd = plant.generalized_force_from_disturbance(x, d)
    np.testing.assert_allclose(Fd[:, 0], -1.5 * np.sin(th) - 0.5 * np.cos(th), atol=1e-15)
    np.testing.assert_allclose(Fd[:, 1], 0.0, atol=1e-15)


def test_paper_fractions_and_batch_draws() -> None:
    dist = paper_disturbance(8.0, seed=1, batch_shape=(3,))
    np.testing.assert_array_equal(dist.bias, 4.0)
    np.testing.assert_array_equal(dist.noise_std, 0.8)
    d0 = dist.value(0)
    assert d0.shape == (3, 2) and np.unique(d0).size == 6  # independent per sample


def test_bad_arguments_raise() -> None:
    with pytest.raises(PlantInputError, match="period"):
        PeriodicGaussianDisturbance(1.0, 0.1, period=0.0)
    with pytest.raises(PlantInputError, match="noise_std"):
        PeriodicGaussianDisturbance(1.0, -0.1)
    with pytest.raises(PlantInputError, match="finite"):
        PeriodicGaussianDisturbance(np.nan, 0.1)
    with pytest.raises(PlantInputError, match="k=-1"):
        PeriodicGaussianDisturbance(1.0, 0.1).value(-1)
