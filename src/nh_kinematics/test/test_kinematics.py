"""Kinematic descriptions: chained forms, constraints, actuator maps, goals, bad input.

The exact (sympy) derivations are in test_kinematics_symbolic.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _core_helpers import CASE_IDS, SYSTEM_CASES, build, d5, rk4, sample_states, xdot_of
from nh_kinematics.errors import NhInputError, SingularStateError
from nh_kinematics.space_robot import SpaceRobot

from nh_kinematics import SYSTEM_NAMES, KinematicSystem, chained_vector_field, make_system

RNG_SEED = 20240601


@pytest.fixture(params=SYSTEM_CASES, ids=CASE_IDS)
def system(request: pytest.FixtureRequest) -> KinematicSystem:
    return build(request.param)


def assert_close(a: np.ndarray, b: np.ndarray, tol: float) -> None:
    """|a - b| <= tol (1 + |b|), elementwise."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    err = np.abs(a - b) / (1.0 + np.abs(b))
    assert np.all(err <= tol), f"max scaled error {err.max():.3e} > {tol:g}"


# ---------------------------------------------------------------- chained form
def test_chained_form_directional_derivative(system: KinematicSystem) -> None:
    """dz/dx . R(x) v (4th-order central differences of z) == chained field(z, Tm^-1 v)."""
    rng = np.random.default_rng(RNG_SEED)
    x = sample_states(system, rng, 200)
    v = rng.normal(size=(200, 2))
    xd = xdot_of(system, x, v)
    fd = d5(lambda h: system.chained_coordinates(x + h * xd), 2.5e-4)
    z = system.chained_coordinates(x)
    w = system.chained_from_velocity(x, v)
    assert_close(fd, chained_vector_field(z, w), 1e-9)


def test_chained_form_along_rk4_arcs(system: KinematicSystem) -> None:
    """Along RK4 arcs of xdot = R(x) v (v fixed), d/dt z(x(t)) == chained field."""
    rng = np.random.default_rng(RNG_SEED + 1)
    x0 = sample_states(system, rng, 20, scale=0.5)
    v = 0.5 * rng.normal(size=(20, 2))
    dt = 1e-3
    traj = [x0]
    rk4(lambda t, x: xdot_of(system, x, v), 0.0, x0, dt, 8, lambda t, x: traj.append(x))
    zs = np.array([system.chained_coordinates(x) for x in traj])
    k = 4  # centre of the arc; 4th-order stencil over samples k-2..k+2
    fd = (-zs[k + 2] + 8 * zs[k + 1] - 8 * zs[k - 1] + zs[k - 2]) / (12 * dt)
    xk = traj[k]
    field = chained_vector_field(zs[k], system.chained_from_velocity(xk, v))
    assert_close(fd, field, 1e-9)


def test_velocity_chained_transforms_invert(system: KinematicSystem) -> None:
    rng = np.random.default_rng(RNG_SEED + 2)
    x = sample_states(system, rng, 100)
    v = rng.normal(size=(100, 2))
    w = system.chained_from_velocity(x, v)
    assert_close(system.velocity_from_chained(x, w), v, 1e-12)
    Tm = system.chained_input_matrix(x)
    assert_close(Tm @ w[..., None], v[..., None], 1e-12)
    assert_close(system.chained_from_velocity(x, system.velocity_from_chained(x, w)), w, 1e-12)


def test_chained_input_matrix_rate(system: KinematicSystem) -> None:
    """Analytic dTm/dx . xdot == central differences of Tm, for arbitrary xdot."""
    rng = np.random.default_rng(RNG_SEED + 3)
    x = sample_states(system, rng, 100)
    xd = rng.normal(size=x.shape)
    fd = d5(lambda h: system.chained_input_matrix(x + h * xd), 2.5e-4)
    assert_close(system.chained_input_matrix_rate(x, xd), fd, 1e-8)


def test_chained_terms_match_individual_methods(system: KinematicSystem) -> None:
    rng = np.random.default_rng(RNG_SEED + 4)
    x = sample_states(system, rng, 30)
    v = rng.normal(size=(30, 2))
    terms = system.chained_terms(x, v)
    assert_close(terms.z, system.chained_coordinates(x), 1e-14)
    assert_close(terms.Tm, system.chained_input_matrix(x), 1e-14)
    assert_close(terms.w, system.chained_from_velocity(x, v), 1e-13)
    assert_close(terms.Tm_rate, system.chained_input_matrix_rate(x, xdot_of(system, x, v)), 1e-12)
    one = system.chained_terms(x[3], v[3])
    for a, b in zip(one, terms, strict=True):
        assert_close(a, b[3], 1e-15)
    # one state is computed by component in Python floats (math), a batch in numpy
    parts = system.chained_parts(x[3], v[3])
    assert all(type(c) is float for c in (*parts.z, *parts.w))
    assert isinstance(system.chained_parts(x, v).z[0], np.ndarray)


def test_goal_maps_to_zero_and_is_in_chart(system: KinematicSystem) -> None:
    np.testing.assert_allclose(system.chained_coordinates(system.goal), 0.0, atol=1e-15)
    system.check_state(system.goal)
    assert system.chart_margin(system.goal) > 0.1


def test_batch_shapes_match_single_states(system: KinematicSystem) -> None:
    rng = np.random.default_rng(RNG_SEED + 5)
    x = sample_states(system, rng, 6).reshape(2, 3, system.n)
    v = rng.normal(size=(2, 3, 2))
    F = rng.normal(size=(2, 3, 2))
    n, r = system.n, system.r
    calls = {
        "constraint_map": ((n, r), lambda s, i: s.constraint_map(x[i])),
        "chained_coordinates": ((system.chained_dim,), lambda s, i: s.chained_coordinates(x[i])),
        "chained_input_matrix": ((r, r), lambda s, i: s.chained_input_matrix(x[i])),
        "actuator_map": ((r, system.p), lambda s, i: s.actuator_map(x[i])),
        "chart_margin": ((), lambda s, i: s.chart_margin(x[i])),
        "chained_from_velocity": ((2,), lambda s, i: s.chained_from_velocity(x[i], v[i])),
        "efforts_from_force": ((system.p,), lambda s, i: s.efforts_from_force(x[i], F[i])),
    }
    for name, (tail, fn) in calls.items():
        batch = fn(system, (slice(None), slice(None)))
        assert batch.shape == (2, 3) + tail, name
        for i in np.ndindex(2, 3):
            np.testing.assert_allclose(batch[i], fn(system, i), rtol=1e-14, err_msg=name)


# ----------------------------------------------------------- constraints/forces
def test_constraint_rows_annihilate_R(system: KinematicSystem) -> None:
    rng = np.random.default_rng(RNG_SEED + 6)
    x = sample_states(system, rng, 100)
    R = system.constraint_map(x)
    A = system.constraint_matrix(x)
    Mom = system.momentum_constraint(x)
    if system.symmetric:
        assert A is None and Mom is not None
        rows = Mom
    else:
        assert Mom is None and A is not None
        rows = A
    assert rows.shape == (100, system.n - system.r, system.n)
    np.testing.assert_allclose(rows @ R, 0.0, atol=1e-14)
    # R has full column rank and the rows full row rank: together they span R^n
    assert np.all(np.abs(np.linalg.det(np.concatenate([rows, np.swapaxes(R, -1, -2)], -2))) > 1e-6)


def test_actuator_map_is_RT_M_and_inverted(system: KinematicSystem) -> None:
    rng = np.random.default_rng(RNG_SEED + 7)
    x = sample_states(system, rng, 100)
    B = system.actuator_map(x)
    R = system.constraint_map(x)
    M = system.generalized_force_map(x)
    assert_close(B, np.swapaxes(R, -1, -2) @ M, 1e-13)
    T = rng.normal(size=(100, system.p))
    F = (B @ T[..., None])[..., 0]
    assert_close(system.efforts_from_force(x, F), T, 1e-12)
    for i in range(0, 100, 9):  # one state: the by-component path
        assert_close(system.efforts_from_force(x[i], F[i]), T[i], 1e-12)


def test_configuration_and_joint_rates_are_the_maps_applied(system: KinematicSystem) -> None:
    """``configuration_rate = R(x) v`` and ``joint_rates = B(x)^T v``, one state (the
    by-component path) and a batch alike."""
    rng = np.random.default_rng(RNG_SEED + 8)
    x = sample_states(system, rng, 50)
    v = rng.normal(size=(50, 2))
    xdot = (system.constraint_map(x) @ v[..., None])[..., 0]
    qdot = (np.swapaxes(system.actuator_map(x), -1, -2) @ v[..., None])[..., 0]
    np.testing.assert_allclose(system.configuration_rate(x, v), xdot, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(system.joint_rates(x, v), qdot, rtol=1e-14, atol=1e-15)
    for i in range(0, 50, 7):
        one = system.configuration_rate(x[i], v[i])
        assert one.shape == (system.n,)
        np.testing.assert_allclose(one, xdot[i], rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(system.joint_rates(x[i], v[i]), qdot[i], rtol=1e-14,
                                   atol=1e-15)
    with pytest.raises(NhInputError, match="finite"):
        system.configuration_rate(x[0], [0.1, math.nan])


def test_actuator_maps_match_paper() -> None:
    x = np.array([0.3, -0.2, 0.4, 0.6])
    car = make_system("car")
    np.testing.assert_allclose(car.actuator_map(x), np.diag([1 + math.sin(0.6) ** 2, 1.0]))
    tw = make_system("two_wheel", p1=2.0, p2=3.0)
    np.testing.assert_allclose(tw.actuator_map(x[:3]) @ [1.0, 0.5], [2.0 * 1.5, 3.0 * 0.5])
    hop = make_system("hopping", mass_ratio=0.5)
    # efforts (tau, f) are conjugate to the shape rates (psidot, rdot): F = T
    np.testing.assert_allclose(hop.actuator_map([0.0, 0.0, 2.0]), np.eye(2))
    np.testing.assert_allclose(make_system("space").actuator_map([0.0, 0.0, 1.0]), np.eye(2))


# -------------------------------------------------------------- space robot P
def test_space_antiderivative_P_by_finite_differences() -> None:
    for kw in ({}, {"p": (30.0, 12.0, 4.0, 5.0)}, {"J": 3.0, "m": 2.0, "l": 0.7}):
        s = make_system("space", **kw)
        assert isinstance(s, SpaceRobot)
        th = np.linspace(-7.0, 7.0, 301)  # several periods, through 0 and +-pi
        fd = d5(lambda h, s=s, th=th: s.P(th + h), 1e-3)
        np.testing.assert_allclose(fd, s.A2(th), atol=1e-11)
        fd1 = d5(lambda h, s=s, th=th: s.A1(th + h), 1e-3)
        np.testing.assert_allclose(fd1, s.A1_prime(th), atol=1e-11)


def test_space_params_normalised() -> None:
    a = make_system("space")
    b = make_system("space", p=(35.0, 15.0, 5.0, 5.0))
    c = make_system("space", p=(1.0, 15 / 35, 5 / 35, 5 / 35))
    x = np.array([0.3, -0.4, 0.9])
    for s in (b, c):
        np.testing.assert_allclose(s.constraint_map(x), a.constraint_map(x), rtol=1e-14)
        np.testing.assert_allclose(s.chained_coordinates(x), a.chained_coordinates(x), atol=1e-14)
    assert a.params["p1"] == 1.0
    with pytest.raises(NhInputError, match="either p"):
        make_system("space", p=(35, 15, 5, 5), J=20.0)
    with pytest.raises(NhInputError, match="p1 > 2"):
        make_system("space", p=(1.0, 0.5, 0.2, 0.6))
    with pytest.raises(NhInputError, match="not nonholonomic"):
        make_system("space", p=(1.0, 1.0, 0.2, 0.2))


def test_space_z2_interval() -> None:
    s = make_system("space")
    lo, hi = s.chained_z2_interval(0.0)
    a1g = float(s.A1(math.radians(75)))
    np.testing.assert_allclose([lo, hi], sorted([s.A1(0.0) - a1g, s.A1(math.pi) - a1g]))
    lo1, hi1 = s.chained_z2_interval(0.1)
    assert lo < lo1 < 0.0 < hi1 < hi
    th2 = np.linspace(0.1, math.pi - 0.1, 101)
    z = s.chained_coordinates(np.stack([0 * th2, 0 * th2, th2], -1))
    assert np.all((z[:, 1] >= lo1 - 1e-15) & (z[:, 1] <= hi1 + 1e-15))
    # goal on the other side: interval (-pi, 0)
    s2 = make_system("space", goal=(0.0, 0.0, -1.0))
    s2.check_state([0.0, 0.0, -3.0])
    with pytest.raises(SingularStateError, match="th2"):
        s2.check_state([0.0, 0.0, 0.5])
    hop = make_system("hopping")
    assert hop.chained_z2_interval(0.1) == (-math.inf, 0.5 * (4.0 - 0.01))


# ---------------------------------------------------------------- goal frames
def test_mobile_goal_frame_is_a_rigid_motion() -> None:
    """z about goal g at x equals z about 0 at x expressed in the goal frame."""
    rng = np.random.default_rng(RNG_SEED + 9)
    for name, goal in (("two_wheel", (1.0, -2.0, 2.5)), ("car", (0.5, 1.0, -0.4, 0.0))):
        sg, s0 = make_system(name, goal), make_system(name)
        xl = sample_states(s0, rng, 50, scale=0.8)
        c, s = math.cos(goal[2]), math.sin(goal[2])
        xw = xl.copy()
        xw[:, 0] = goal[0] + c * xl[:, 0] - s * xl[:, 1]
        xw[:, 1] = goal[1] + s * xl[:, 0] + c * xl[:, 1]
        xw[:, 2] = xl[:, 2] + goal[2] + 2 * math.pi  # an extra turn: wrapped away
        assert_close(sg.chained_coordinates(xw), s0.chained_coordinates(xl), 1e-12)


def test_theta_difference_wrapped() -> None:
    s = make_system("two_wheel", goal=(0.0, 0.0, 0.5))
    z1 = s.chained_coordinates(
        [
            [0.0, 0.0, 0.5 + 1.5 * math.pi],
            [0.0, 0.0, 0.5 + math.pi],
            [0.0, 0.0, 0.5 - 3 * math.pi + 0.1],
        ]
    )[:, 0]
    np.testing.assert_allclose(z1, [-0.5 * math.pi, math.pi, -math.pi + 0.1], atol=1e-12)
    car = make_system("car")
    car.check_state([0.0, 0.0, 2 * math.pi + 0.3, 0.0])  # same heading as 0.3


def test_other_goals_accepted_and_rejected() -> None:
    make_system("hopping", goal=(1.0, -1.0, 0.3))
    make_system("space", goal=(1.0, 2.0, 2.9))
    with pytest.raises(NhInputError, match="steering angle phi=0.1 must be 0"):
        make_system("car", goal=(0.0, 0.0, 0.0, 0.1))
    with pytest.raises(NhInputError, match="goal r=-1 is outside the chart r > 0"):
        make_system("hopping", goal=(0.0, 0.0, -1.0))
    with pytest.raises(NhInputError, match="goal th2=0 is outside"):
        make_system("space", goal=(0.0, 0.0, 0.0))
    with pytest.raises(NhInputError, match="goal has length 2, expected 3"):
        make_system("two_wheel", goal=(0.0, 0.0))


# ----------------------------------------------------------------- bad input
@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_wrong_length_and_non_finite(name: str) -> None:
    s = make_system(name)
    bad_len = np.zeros(s.n + 1)
    for fn in (
        s.constraint_map,
        s.chained_coordinates,
        s.chained_input_matrix,
        s.actuator_map,
        s.chart_margin,
        s.check_state,
    ):
        with pytest.raises(NhInputError, match=rf"{name}: x has length {s.n + 1}, expected {s.n}"):
            fn(bad_len)
    x = s.goal.copy()
    x[1] = np.nan
    with pytest.raises(
        NhInputError, match=rf"{name}: x must be finite, got {s.config_names[1]}=nan"
    ):
        s.chained_coordinates(x)
    xb = np.tile(s.goal, (3, 1))
    xb[2, 0] = np.inf
    with pytest.raises(NhInputError, match=r"batch index \(2,\)"):
        s.constraint_map(xb)
    with pytest.raises(NhInputError, match=r"v has length 3, expected 2"):
        s.chained_from_velocity(s.goal, [1.0, 2.0, 3.0])
    with pytest.raises(NhInputError, match=r"F must be finite"):
        s.efforts_from_force(s.goal, [1.0, np.nan])
    with pytest.raises(NhInputError, match="margin"):
        s.check_state(s.goal, margin=-1.0)


@pytest.mark.parametrize(
    ("name", "x", "quantity"),
    [
        ("car", (0.0, 0.0, math.pi / 2, 0.0), "theta=1.5707963"),
        ("car", (0.0, 0.0, -math.pi / 2, 0.0), "theta=-1.5707963"),
        ("car", (0.0, 0.0, 0.0, math.pi / 2), "phi=1.5707963"),
        ("car", (0.0, 0.0, 0.0, -math.pi / 2 + 1e-4), "phi=-1.5706963"),  # inside margin 1e-3
        ("hopping", (0.0, 0.0, 0.0), "r=0"),
        ("hopping", (0.0, 0.0, -0.5), "r=-0.5"),
        ("space", (0.0, 0.0, 0.0), "th2=0"),
        ("space", (0.0, 0.0, math.pi), "th2=3.1415927"),
        ("space", (0.0, 0.0, -0.3), "th2=-0.3"),  # the other side of the singular set
    ],
)
def test_singular_states_raise(name: str, x: tuple[float, ...], quantity: str) -> None:
    s = make_system(name)
    with pytest.raises(SingularStateError, match=rf"{name}: {quantity}.*outside the chart"):
        s.check_state(x)
    assert s.chart_margin(x) <= 1e-3
    if s.chart_margin(x) <= 0.0:
        for fn in (s.chained_coordinates, s.chained_input_matrix):
            with pytest.raises(SingularStateError):
                fn(x)


def test_car_constraint_map_needs_only_steering_chart() -> None:
    car = make_system("car")
    R = car.constraint_map([0.0, 0.0, math.pi, 0.2])  # heading away from the goal: fine
    assert np.all(np.isfinite(R))
    with pytest.raises(SingularStateError, match="phi"):
        car.constraint_map([0.0, 0.0, 0.0, math.pi / 2])
    with pytest.raises(SingularStateError, match="phi"):
        car.configuration_rate([0.0, 0.0, 0.0, math.pi / 2], [1.0, 0.0])


def test_chart_margins() -> None:
    assert make_system("two_wheel").chart_margin([5.0, 3.0, 3.0]) == math.inf
    np.testing.assert_allclose(make_system("car").chart_margin([0, 0, 0.5, -1.0]), math.pi / 2 - 1)
    np.testing.assert_allclose(make_system("hopping").chart_margin([0, 0, 0.7]), 0.7)
    np.testing.assert_allclose(make_system("space").chart_margin([0, 0, 3.0]), math.pi - 3.0)


def test_bad_parameters_and_names() -> None:
    with pytest.raises(NhInputError, match="unknown system 'tank'"):
        make_system("tank")
    with pytest.raises(NhInputError, match="l=-0.5"):
        make_system("car", l=-0.5)
    with pytest.raises(NhInputError, match="mass_ratio"):
        make_system("hopping", mass_ratio=float("nan"))
    with pytest.raises(NhInputError, match="bad kinematic parameters"):
        make_system("two_wheel", mass=3.0)


def test_returned_goal_is_read_only() -> None:
    s = make_system("hopping")
    with pytest.raises(ValueError):
        s.goal[2] = 1.0
    assert s.n == 3 and s.r == 2 and s.p == 2 and s.chained_dim == 3
    assert make_system("car").chained_dim == 4
