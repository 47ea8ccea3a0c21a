"""Structure of the reduced models: Lemma 1, consistency of the matrices with the
integration kernel, and with the independent full models (plant_reference.py)."""

from __future__ import annotations

import numpy as np
import pytest

# plant_reference builds the full models with sympy (python3-sympy, a test_depend);
# a Python without it (e.g. a minimal ROS install) skips this module.
pytest.importorskip("sympy")

from nh_plant.dynamics import make_plant
from plant_reference import full_model, space_full
from plant_samples import MOBILE, SYMMETRIC, SYSTEMS, random_states, random_velocities


def _sym(a: np.ndarray) -> np.ndarray:
    return a + np.swapaxes(a, -1, -2)


@pytest.mark.parametrize("name", SYSTEMS)
def test_inertia_symmetric_positive_definite(name: str, rng: np.random.Generator) -> None:
    plant = make_plant(name)
    x = random_states(name, rng, 500)
    H, c, G = plant.reduced_model(x, random_velocities(rng, 500))
    assert H.shape == (500, 2, 2) and c.shape == (500, 2) and G.shape == (500, 2)
    np.testing.assert_array_equal(H, np.swapaxes(H, -1, -2))
    assert np.all(np.linalg.eigvalsh(H)[:, 0] > 0.0)
    np.testing.assert_array_equal(G, 0.0)
    # H = R^T H* R with the plant's own R and H*
    R, Hs = plant.constraint_map(x), plant.full_inertia(x)
    np.testing.assert_allclose(H, np.swapaxes(R, -1, -2) @ Hs @ R, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", SYSTEMS)
def test_full_inertia_matches_reference(name: str, rng: np.random.Generator) -> None:
    plant, ref = make_plant(name), full_model(name)
    for x in random_states(name, rng, 20):
        np.testing.assert_allclose(plant.full_inertia(x), ref.inertia(x), rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("name", SYSTEMS)
def test_hdot_equals_vcc_plus_transpose_along_trajectory(
    name: str, rng: np.random.Generator
) -> None:
    """Lemma 1: dH/dt = Vcc + Vcc^T, dH/dt by central differences along xdot = R v."""
    plant = make_plant(name)
    x, v = random_states(name, rng, 1)[0], random_velocities(rng, 1)[0]
    eps = 1e-6
    checked = 0
    for k in range(500):  # 1 s of motion under a sinusoidal input
        T = np.array([np.sin(0.002 * k * 3.0), np.cos(0.002 * k * 2.0)])
        x, v = plant.step(x, v, T)
        if k % 50:
            continue
        xdot = plant.constraint_map(x) @ v
        Hdot = (plant.reduced_model(x + eps * xdot, v)[0]
                - plant.reduced_model(x - eps * xdot, v)[0]) / (2 * eps)
        V = plant.coriolis_matrix(x, v)
        scale = np.abs(Hdot).max() + 1e-3
        np.testing.assert_allclose(_sym(V), Hdot, atol=1e-7 * scale)
        checked += 1
    assert checked == 10


@pytest.mark.parametrize("name", SYSTEMS)
def test_coriolis_is_quadratic_form(name: str, rng: np.random.Generator) -> None:
    """c = Vcc(x, v) v = D(x)[v v]: Vcc linear in v, c a quadratic form."""
    plant = make_plant(name)
    x = random_states(name, rng, 200)
    v, w = random_velocities(rng, 200), random_velocities(rng, 200)
    c = lambda vv: plant.reduced_model(x, vv)[1]  # noqa: E731
    V = plant.coriolis_matrix(x, v)
    np.testing.assert_allclose(np.einsum("...ij,...j->...i", V, v), c(v), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(plant.coriolis_matrix(x, 2 * v + w),
                               2 * V + plant.coriolis_matrix(x, w), rtol=1e-12, atol=1e-12)
    # parallelogram law of a quadratic form
    np.testing.assert_allclose(c(v + w) + c(v - w), 2 * c(v) + 2 * c(w), rtol=1e-11, atol=1e-11)


@pytest.mark.parametrize("name", SYSTEMS)
def test_kernel_acceleration_matches_matrices(name: str, rng: np.random.Generator) -> None:
    """The integration kernel's closed form equals solve(H, B T + E d - c)."""
    plant = make_plant(name)
    x, v = random_states(name, rng, 300), random_velocities(rng, 300)
    T, d = rng.standard_normal((300, 2)), rng.standard_normal((300, 2))
    H, c, _ = plant.reduced_model(x, v)
    F = np.einsum("...ij,...j->...i", plant.actuator_map(x), T)
    F = F + plant.generalized_force_from_disturbance(x, d)
    ref = np.linalg.solve(H, (F - c)[..., None])[..., 0]
    np.testing.assert_allclose(plant.acceleration(x, v, T, d), ref, rtol=1e-10, atol=1e-11)


@pytest.mark.parametrize("name", SYSTEMS)
def test_reduced_acceleration_matches_full_model(name: str, rng: np.random.Generator) -> None:
    """xddot = R vdot + Rdot v from the plant equals the full model's xddot."""
    plant, ref = make_plant(name), full_model(name)
    eps = 1e-6
    for x, v, T in zip(random_states(name, rng, 10), random_velocities(rng, 10),
                       rng.standard_normal((10, 2)), strict=True):
        R = plant.constraint_map(x)
        xdot = R @ v
        Rdot_v = (plant.constraint_map(x + eps * xdot) - plant.constraint_map(x - eps * xdot)) @ v
        xdd = R @ plant.acceleration(x, v, T) + Rdot_v / (2 * eps)
        np.testing.assert_allclose(xdd, ref.accel(x, xdot, T), atol=1e-8)


@pytest.mark.parametrize("name", MOBILE)
def test_constraint_map_annihilated_by_constraints(name: str, rng: np.random.Generator) -> None:
    plant, ref = make_plant(name), full_model(name)
    for x in random_states(name, rng, 20):
        np.testing.assert_allclose(ref.constraint(x) @ plant.constraint_map(x), 0.0, atol=1e-14)


@pytest.mark.parametrize("name", SYMMETRIC)
def test_constraint_map_has_zero_momentum(name: str, rng: np.random.Generator) -> None:
    """xdot = R v has zero angular momentum about the pin (reference from positions)."""
    plant, ref = make_plant(name), full_model(name)
    for x, v in zip(random_states(name, rng, 20), random_velocities(rng, 20), strict=True):
        assert abs(ref.momentum(x, plant.constraint_map(x) @ v)) < 1e-13
        assert abs(float(plant.momentum(x, v))) < 1e-13


@pytest.mark.parametrize("name", SYSTEMS)
def test_actuator_and_disturbance_maps_are_projected_forces(
    name: str, rng: np.random.Generator
) -> None:
    """B T = R^T Q(x, T) and E d = R^T Q_d(x, d) with the reference's generalized forces."""
    plant, ref = make_plant(name), full_model(name)
    for x, T, d in zip(random_states(name, rng, 20), rng.standard_normal((20, 2)),
                       rng.standard_normal((20, 2)), strict=True):
        R = plant.constraint_map(x)
        np.testing.assert_allclose(plant.actuator_map(x) @ T,
                                   R.T @ ref.generalized_force(x, T), atol=1e-13)
        if name in MOBILE:  # world force on the axle; symmetric: effort disturbance B d
            Qd = ref.generalized_force(x, np.zeros(2), d)
            np.testing.assert_allclose(plant.generalized_force_from_disturbance(x, d),
                                       R.T @ Qd, atol=1e-13)
        else:
            np.testing.assert_allclose(plant.generalized_force_from_disturbance(x, d),
                                       plant.actuator_map(x) @ d, atol=1e-13)


def test_car_actuator_map_is_diag_one_plus_sin2(rng: np.random.Generator) -> None:
    """method.md 5.2: R^T M = diag(1 + sin^2 phi, 1)."""
    x = random_states("car", rng, 50)
    s2 = np.sin(x[:, 3]) ** 2
    expected = np.zeros((50, 2, 2))
    expected[:, 0, 0] = 1 + s2
    expected[:, 1, 1] = 1
    np.testing.assert_allclose(make_plant("car").actuator_map(x), expected, atol=1e-15)


def test_two_wheel_matches_paper_reduction(rng: np.random.Generator) -> None:
    """method.md 5.1: m udot = p1 (T1+T2) - d1 sin th + d2 cos th, J omegadot = p2 (T1-T2)."""
    plant = make_plant("two_wheel", params={"m": 7.0, "J": 3.0, "p1": 0.8, "p2": 1.3})
    x, v = random_states("two_wheel", rng, 50), random_velocities(rng, 50)
    T, d = rng.standard_normal((50, 2)), rng.standard_normal((50, 2))
    th = x[:, 2]
    ud = (0.8 * (T[:, 0] + T[:, 1]) - d[:, 0] * np.sin(th) + d[:, 1] * np.cos(th)) / 7.0
    wd = 1.3 * (T[:, 0] - T[:, 1]) / 3.0
    np.testing.assert_allclose(plant.acceleration(x, v, T, d), np.stack([ud, wd], -1),
                               rtol=1e-13, atol=1e-14)


def test_space_momentum_matches_paper_form(rng: np.random.Generator) -> None:
    """p1 phid + p2 th1d + p3 th2d + p4 cos th2 (2 phid + 2 th1d + th2d) is the angular
    momentum from the mass positions, p = (J + 3ml^2, 3ml^2, ml^2, ml^2)."""
    J, m, l = 13.0, 2.0, 0.7
    ref = space_full(J, m, l)
    plant = make_plant("space", params={"J": J, "m": m, "l": l})
    p1, p2, p3, p4 = plant.model.momentum_coefficients()
    assert (p1, p2, p3, p4) == pytest.approx((J + 3 * m * l**2, 3 * m * l**2, m * l**2, m * l**2))
    for q, qd in zip(random_states("space", rng, 20), rng.standard_normal((20, 3)), strict=True):
        paper = (p1 * qd[0] + p2 * qd[1] + p3 * qd[2]
                 + p4 * np.cos(q[2]) * (2 * qd[0] + 2 * qd[1] + qd[2]))
        assert ref.momentum(q, qd) == pytest.approx(paper, abs=1e-12)


def test_hopping_momentum_matches_paper_form(rng: np.random.Generator) -> None:
    """J th1dot + m r^2 th2dot is the angular momentum about the pin."""
    ref = full_model("hopping")
    for q, qd in zip(random_states("hopping", rng, 20), rng.standard_normal((20, 3)), strict=True):
        assert ref.momentum(q, qd) == pytest.approx(10.0 * qd[0] + 5.0 * q[2] ** 2 * qd[1],
                                                    abs=1e-12)


def test_hopping_reduced_velocity_is_the_shape_rate(rng: np.random.Generator) -> None:
    """Issue #15: v = (psidot, rdot), psi = th2 - th1 the hip angle (paper Section 2).

    Independent of the plant: in shape coordinates (th1, psi, r) the zero-momentum
    velocity is th1dot = -(m r^2/(J + m r^2)) psidot, the reduced inertia is the
    restricted kinetic energy's Hessian h = J m r^2/(J + m r^2), m, and -- because
    v are shape rates -- c is the Euler-Lagrange term of 1/2 v^T H(r) v:
    c = (h' rdot psidot, -h'/2 psidot^2).  Efforts are conjugate to v (B = I).
    """
    J, m = 10.0, 5.0
    plant = make_plant("hopping")
    x, v = random_states("hopping", rng, 50), random_velocities(rng, 50, scale=1.0)
    r, psid, rd = x[:, 2], v[:, 0], v[:, 1]
    Jl = J + m * r * r
    th1d = -(m * r * r / Jl) * psid
    xdot = np.stack([th1d, th1d + psid, rd], axis=-1)
    np.testing.assert_allclose(np.einsum("bij,bj->bi", plant.constraint_map(x), v), xdot,
                               rtol=1e-13, atol=1e-14)
    h = J * m * r * r / Jl
    dh = 2.0 * J * J * m * r / Jl**2  # d h / d r
    H, c, _ = plant.reduced_model(x, v)
    np.testing.assert_allclose(H[:, 0, 0], h, rtol=1e-13)
    np.testing.assert_allclose(H[:, 1, 1], m, rtol=1e-13)
    np.testing.assert_allclose(H[:, 0, 1], 0.0, atol=1e-14)
    np.testing.assert_allclose(c, np.stack([dh * rd * psid, -0.5 * dh * psid**2], -1),
                               rtol=1e-12, atol=1e-13)
    np.testing.assert_array_equal(plant.actuator_map(x), np.broadcast_to(np.eye(2), (50, 2, 2)))
    # at the goal leg length the hip channel's inertia is 20/3, not 60 (the old th2dot choice)
    assert float(plant.reduced_model(np.array([0.0, 0.0, 2.0]), np.zeros(2))[0][0, 0]) == \
        pytest.approx(20.0 / 3.0, rel=1e-14)
