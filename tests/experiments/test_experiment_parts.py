"""Pieces of the experiment harness: start boxes, metrics, baseline helpers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from nh_experiments.starts import BOXES, INNER_FRACTION, sample_starts
from nh_plant.dynamics import make_plant

from nh_experiments import baselines, metrics, protocol
from nh_kinematics import make_system


@pytest.mark.parametrize("system", list(BOXES))
def test_starts_are_seeded_in_the_box_outside_its_inner_half(system: str) -> None:
    box = BOXES[system]
    s = sample_starts(system, 50)
    assert np.array_equal(s[:10], sample_starts(system, 10))
    assert not np.array_equal(s, sample_starts(system, 50, seed=1))
    assert np.all(s >= np.array(box.low)) and np.all(s <= np.array(box.high))
    g = make_system(system).goal
    rel = np.where(s >= g, (s - g) / (np.array(box.high) - g), (g - s) / (g - np.array(box.low)))
    assert np.all(rel.max(axis=1) >= INNER_FRACTION)
    assert np.all(make_system(system).chart_margin(s) > 0.3)


def test_settle_time_and_reduction() -> None:
    t = np.arange(6.0)
    y = np.array([[1.0, 1.0], [0.5, 0.05], [0.2, 0.5], [0.05, 0.04], [0.02, 0.03], [0.01, 0.2]])
    np.testing.assert_array_equal(metrics.settle_time(t, y, 0.1), [3.0, math.inf])
    np.testing.assert_array_equal(metrics.settle_time(t, y, 2.0), [0.0, 0.0])
    np.testing.assert_array_equal(metrics.reduction_holds(t, y, 20.0, 4.0), [True, False])
    np.testing.assert_array_equal(metrics.window_max(t, y, 1.0), [0.02, 0.2])


def test_distance_wraps_the_heading_and_rho_uses_the_chained_norm() -> None:
    x = np.array([[0.1, -0.2, 2 * math.pi - 0.3]])
    np.testing.assert_allclose(metrics.goal_offset("two_wheel", x), [[0.1, -0.2, -0.3]])
    assert metrics.distance("two_wheel", x)[0] == pytest.approx(0.3)
    z = make_system("car").chained_coordinates(np.array([0.2, 0.1, 0.1, 0.05]))
    assert metrics.chained_rho("car", np.array([0.2, 0.1, 0.1, 0.05])) == pytest.approx(
        np.sum(z ** np.array([12, 12, 6, 4])) ** (1 / 12))


def test_model_error_and_stacked_model() -> None:
    p = baselines.erroneous_params("car")
    assert (p.m, p.I_f, p.I_r, p.l) == pytest.approx((26.0, 14.0, 26.0, 0.5))
    exact, wrong = make_plant("car"), make_plant("car", params=p)
    stacked = baselines.StackedModel([exact, wrong], [2, 1])
    x = np.array([[0.1, 0.2, 0.3, 0.1], [0.0, 0.1, -0.2, 0.3], [0.5, 0.5, 0.1, -0.2]])
    v = np.array([[0.3, -0.1], [0.2, 0.4], [-0.3, 0.1]])
    H, c, G = stacked.reduced_model(x, v)
    np.testing.assert_allclose(H[:2], exact.reduced_model(x[:2], v[:2])[0])
    np.testing.assert_allclose(H[2:], wrong.reduced_model(x[2:], v[2:])[0])
    assert c.shape == (3, 2) and G.shape == (3, 2)


def test_eps_scaling_of_theorem1() -> None:
    assert protocol.eps_for_beta(10.0) == pytest.approx(1e-3)
    assert protocol.eps_for_beta(1000.0) == pytest.approx(1e-4)
    assert protocol.REFERENCE_GAINS.k == 10 * protocol.PAPER_GAINS.k
    assert protocol.REFERENCE_GAINS.sigma == protocol.PAPER_GAINS.sigma
    assert protocol.REFERENCE_GAINS.beta == protocol.PAPER_GAINS.beta


def test_car_law_search_batch_law_equals_the_scalar_laws() -> None:
    """PerStartRhoExponential4 (one law per start) evaluates the shipped law's formulas."""
    from nh_kinematic_stabilizer.laws import make_law

    from nh_experiments import car_law

    cands = car_law.family()
    assert len(cands) == 72 and len({c.name for c in cands}) == 72
    pick = [cands[0], cands[17], cands[-1]]
    batch = car_law.PerStartRhoExponential4([c.law_params for c in pick])
    rng = np.random.default_rng(3)
    z = rng.normal(size=(3, 4)) * np.array([1.0, 0.5, 0.3, 0.2])
    t = 2.7
    full = batch.evaluate_full(t, z)
    for i, c in enumerate(pick):
        one = make_law("rho_exponential_4", **c.law_params).evaluate_full(t, z[i])
        np.testing.assert_allclose(full.w[i], one.w, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(full.dw_dz[i], one.dw_dz, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(full.dw_dt[i], one.dw_dt, rtol=1e-13, atol=1e-15)
    shipped = [c for c in cands if c.law_params == {"k1": 1.0, "alpha": 4.0, "omega": 1.0,
                                                   "k2": 6.0, "k3": 11.0, "k4": 6.0}]
    assert len(shipped) == 1  # the shipped law is in the family
    assert shipped[0].inner_rate == pytest.approx(6.0 * (1.0 + 4.0))  # 30 /s


def test_results_name_the_commit_they_were_made_with() -> None:
    """machine_info() finds the checkout from the package's own directory (results
    written from a clone say which commit made them)."""
    import shutil
    import subprocess
    from pathlib import Path

    from nh_experiments.report import machine_info

    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    here = Path(__file__).resolve().parent
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                          text=True)
    if head.returncode != 0:
        pytest.skip("tests are not run from a git checkout")
    info = machine_info()
    assert info["git_commit"] == head.stdout.strip()
    assert info["git_dirty"] in (True, False)
