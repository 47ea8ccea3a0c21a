"""Plant interface: validation, effort limits, batching, parameters."""

from __future__ import annotations

import numpy as np
import pytest
from nh_plant.dynamics import SYSTEM_NAMES, make_plant
from nh_plant.errors import PlantInputError, PlantSingularStateError
from nh_plant.params import CarParams, HoppingParams, SpaceParams, TwoWheelParams
from plant_samples import SYSTEMS, random_states, random_velocities

X0 = {
    "two_wheel": np.array([0.5, -0.3, 0.4]),
    "car": np.array([0.5, -0.3, 0.4, 0.2]),
    "hopping": np.array([0.1, 0.2, 1.5]),
    "space": np.array([0.1, 0.2, 1.3]),
}
V0 = np.array([0.3, -0.2])


# ---------------------------------------------------------------- batching
@pytest.mark.parametrize("name", SYSTEMS)
def test_batched_step_equals_loop_of_single_steps(name: str, rng: np.random.Generator) -> None:
    plant = make_plant(name)
    x, v = random_states(name, rng, 64), random_velocities(rng, 64)
    T, d = rng.standard_normal((64, 2)), rng.standard_normal((64, 2))
    xb, vb = plant.step(x, v, T, disturbance=d)
    assert xb.shape == (64, plant.n) and vb.shape == (64, plant.r)
    xs = np.array([plant.step(x[i], v[i], T[i], disturbance=d[i])[0] for i in range(64)])
    vs = np.array([plant.step(x[i], v[i], T[i], disturbance=d[i])[1] for i in range(64)])
    np.testing.assert_allclose(xb, xs, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(vb, vs, rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("name", SYSTEMS)
def test_batch_broadcasting_and_nd_batches(name: str, rng: np.random.Generator) -> None:
    plant = make_plant(name)
    x = random_states(name, rng, 12).reshape(3, 4, plant.n)
    v = random_velocities(rng, 12).reshape(3, 4, 2)
    T = np.array([0.4, -0.7])  # one effort for the whole batch
    xb, vb = plant.step(x, v, T)
    assert xb.shape == (3, 4, plant.n) and vb.shape == (3, 4, 2)
    x1, v1 = plant.step(x[2, 1], v[2, 1], T)
    np.testing.assert_allclose(xb[2, 1], x1, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(vb[2, 1], v1, rtol=1e-14, atol=1e-14)
    # one state, many velocities
    xs, vs = plant.step(x[0, 0], v.reshape(12, 2), T)
    assert xs.shape == (12, plant.n)
    np.testing.assert_allclose(xs[5], plant.step(x[0, 0], v.reshape(12, 2)[5], T)[0],
                               rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("name", SYSTEMS)
def test_step_does_not_modify_inputs(name: str, rng: np.random.Generator) -> None:
    plant = make_plant(name)
    x, v, T = random_states(name, rng, 8), random_velocities(rng, 8), rng.standard_normal((8, 2))
    copies = [a.copy() for a in (x, v, T)]
    plant.step(x, v, T)
    plant.step(x[0], v[0], T[0])
    for a, b in zip((x, v, T), copies, strict=True):
        np.testing.assert_array_equal(a, b)


# ---------------------------------------------------------------- effort limits
@pytest.mark.parametrize("name", SYSTEMS)
def test_effort_limits_clip(name: str) -> None:
    plant = make_plant(name, effort_limit=[2.0, 0.5])
    free = make_plant(name)
    x, v = X0[name], V0
    T = np.array([5.0, -0.3])
    out = plant.step(x, v, T)
    np.testing.assert_array_equal(plant.last_clipped, [True, False])
    np.testing.assert_array_equal(plant.last_effort, [2.0, -0.3])  # what was applied
    ref = free.step(x, v, np.array([2.0, -0.3]))
    np.testing.assert_array_equal(out[0], ref[0])
    np.testing.assert_array_equal(out[1], ref[1])
    assert np.abs(free.step(x, v, T)[1] - out[1]).max() > 1e-6
    # batch, negative side
    Tb = np.array([[1.0, -0.9], [-3.0, 0.1]])
    xb, vb = plant.step(np.stack([x, x]), np.stack([v, v]), Tb)
    np.testing.assert_array_equal(plant.last_clipped, [[False, True], [True, False]])
    np.testing.assert_array_equal(plant.last_effort, [[1.0, -0.5], [-2.0, 0.1]])
    np.testing.assert_allclose(vb[1], free.step(x, v, np.array([-2.0, 0.1]))[1], rtol=1e-14)
    clipped, mask = plant.clip_effort(Tb)
    np.testing.assert_array_equal(clipped, [[1.0, -0.5], [-2.0, 0.1]])
    np.testing.assert_array_equal(mask, [[False, True], [True, False]])
    Tb[0, 0] = 7.0  # the step's record is the plant's own copy
    assert plant.last_effort[0, 0] == 1.0
    plant.step(x, v, np.array([0.1, 0.1]))
    assert not plant.last_clipped.any()
    np.testing.assert_array_equal(plant.last_effort, [0.1, 0.1])


def test_scalar_effort_limit_and_bad_limits() -> None:
    plant = make_plant("space", effort_limit=1.0)
    np.testing.assert_array_equal(plant.effort_limit, [1.0, 1.0])
    for bad in (0.0, -1.0, np.inf, [1.0, np.nan]):
        with pytest.raises(PlantInputError, match="effort_limit"):
            make_plant("space", effort_limit=bad)


# ---------------------------------------------------------------- validation
@pytest.mark.parametrize("name", SYSTEMS)
@pytest.mark.parametrize("batched", [False, True])
def test_non_finite_inputs_raise(name: str, batched: bool) -> None:
    plant = make_plant(name)
    x, v, T = X0[name], V0, np.array([0.1, 0.2])
    wrap = (lambda a: np.stack([a, a])) if batched else (lambda a: a)  # noqa: E731
    for bad in (np.nan, np.inf, -np.inf):
        with pytest.raises(PlantInputError, match="T component"):
            plant.step(wrap(x), wrap(v), wrap(np.array([0.1, bad])))
        with pytest.raises(PlantInputError, match="v component"):
            plant.step(wrap(x), wrap(np.array([bad, 0.0])), wrap(T))
        xb = x.copy()
        xb[1] = bad
        with pytest.raises(PlantInputError, match="x component"):
            plant.step(wrap(xb), wrap(v), wrap(T))
        with pytest.raises(PlantInputError, match="disturbance component"):
            plant.step(wrap(x), wrap(v), wrap(T), disturbance=wrap(np.array([bad, 0.0])))


def test_error_messages_name_quantity_and_expected_length() -> None:
    plant = make_plant("two_wheel")
    with pytest.raises(PlantInputError,
                       match=r"two_wheel: x has length 4, expected 3 \(x, y, theta\)"):
        plant.step(np.zeros(4), V0, np.zeros(2))
    with pytest.raises(PlantInputError, match=r"v has length 3, expected 2 \(u, omega\)"):
        plant.step(np.zeros(3), np.zeros(3), np.zeros(2))
    with pytest.raises(PlantInputError, match=r"T has length 1, expected 2 \(T1, T2\)"):
        plant.step(np.zeros(3), V0, np.zeros(1))
    with pytest.raises(PlantInputError, match=r"x has length 2"):
        plant.step(np.zeros((5, 2)), np.zeros((5, 2)), np.zeros((5, 2)))
    with pytest.raises(PlantInputError, match="disturbance has length 3"):
        plant.step(np.zeros(3), V0, np.zeros(2), disturbance=np.zeros(3))
    with pytest.raises(PlantInputError, match="do not broadcast"):
        plant.step(np.zeros((5, 3)), np.zeros((4, 2)), np.zeros(2))
    with pytest.raises(PlantInputError, match="dt"):
        plant.step(np.zeros(3), V0, np.zeros(2), dt=0.0)
    with pytest.raises(PlantInputError, match="dt"):
        plant.step(np.zeros(3), V0, np.zeros(2), dt=np.nan)
    with pytest.raises(PlantInputError, match="substeps"):
        plant.step(np.zeros(3), V0, np.zeros(2), substeps=0)
    with pytest.raises(PlantInputError, match="substeps"):
        plant.step(np.zeros((2, 3)), np.zeros(2), np.zeros(2), substeps=1.5)
    with pytest.raises(PlantInputError, match="x has length"):
        plant.reduced_model(np.zeros(2), V0)
    assert issubclass(PlantInputError, ValueError)


def test_singular_states_raise() -> None:
    car = make_plant("car")
    with pytest.raises(PlantSingularStateError, match="phi"):
        car.step(np.array([0, 0, 0, np.pi / 2]), V0, np.zeros(2))
    with pytest.raises(PlantSingularStateError, match="phi"):
        car.constraint_map(np.array([[0, 0, 0, 0.1], [0, 0, 0, -np.pi / 2]]))
    hop = make_plant("hopping")
    with pytest.raises(PlantSingularStateError, match="r=0"):
        hop.step(np.array([0.0, 0.0, 0.0]), V0, np.zeros(2))
    with pytest.raises(PlantSingularStateError, match="leg length"):
        hop.reduced_model(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]), np.zeros((2, 2)))
    # a step that would cross r = 0 raises instead of returning garbage
    for x in (np.array([0.0, 0.0, 0.01]), np.array([[0.0, 0.0, 0.01]])):
        with pytest.raises(PlantSingularStateError, match="hopping"):
            hop.step(x, np.array([0.0, -10.0]) * np.ones_like(x[..., :2]), np.zeros(2))


@pytest.mark.parametrize("name", SYSTEMS)
def test_runaway_step_raises_never_nan(name: str) -> None:
    """Absurd velocities / efforts overflow the integrator: error, not NaN."""
    plant = make_plant(name)
    with pytest.raises(PlantSingularStateError):
        for _ in range(50):
            x, v = plant.step(X0[name], np.array([1e150, 1e150]), np.array([1e308, 1e308]))
            assert np.all(np.isfinite(x)) and np.all(np.isfinite(v))


# ---------------------------------------------------------------- construction
def test_make_plant_names_params_and_sizes() -> None:
    assert SYSTEM_NAMES == ("two_wheel", "car", "hopping", "space")
    sizes = {"two_wheel": (3, 2, 2), "car": (4, 2, 2), "hopping": (3, 2, 2), "space": (3, 2, 2)}
    for name, (n, r, p) in sizes.items():
        plant = make_plant(name)
        assert (plant.n, plant.r, plant.p) == (n, r, p)
        assert len(plant.config_names) == n
    assert make_plant("two_wheel").params == {"m": 10.0, "J": 10.0, "p1": 1.0, "p2": 1.0}
    assert make_plant("car").params == {"m": 20.0, "I_f": 20.0, "I_r": 20.0, "l": 0.5}
    assert make_plant("hopping").params == {"J": 10.0, "m": 5.0}
    assert make_plant("space").params == {"J": 20.0, "m": 5.0, "l": 1.0}
    assert make_plant("space_robot").name == "space"
    assert make_plant("car", params={"m": 30.0}).params["m"] == 30.0
    assert make_plant("car", params=CarParams(l=0.7)).params["l"] == 0.7
    with pytest.raises(PlantInputError, match="unknown system"):
        make_plant("unicycle")
    with pytest.raises(PlantInputError, match="bad parameters"):
        make_plant("car", params={"mass": 3.0})
    with pytest.raises(PlantInputError, match="must be None"):
        make_plant("car", params=HoppingParams())
    with pytest.raises(PlantInputError, match="parameter m"):
        TwoWheelParams(m=-1.0)
    with pytest.raises(NotImplementedError, match="momentum"):
        make_plant("car").momentum(X0["car"], V0)


def test_params_scaling_and_errors() -> None:
    p = CarParams()
    s = p.scaled(1.3)
    assert (s.m, s.I_f, s.I_r, s.l) == pytest.approx((26.0, 26.0, 26.0, 0.5))
    e = p.with_errors(m=0.3, I_f=-0.3)
    assert (e.m, e.I_f, e.I_r) == pytest.approx((26.0, 14.0, 20.0))
    assert SpaceParams().scaled(2.0, names=("l",)).l == 2.0
    with pytest.raises(PlantInputError, match="unknown parameter"):
        p.with_errors(mass=0.1)
    # scaling the inertias leaves the hopping kinematics (m/J) and hence R unchanged
    x = np.array([0.1, 0.2, 1.5])
    np.testing.assert_allclose(make_plant("hopping", HoppingParams().scaled(1.3)).constraint_map(x),
                               make_plant("hopping").constraint_map(x), rtol=1e-15)
    # ... but the dynamics change
    T = np.array([1.0, 1.0])
    a = make_plant("hopping", HoppingParams().scaled(1.3)).acceleration(x, V0, T)
    assert np.abs(a - make_plant("hopping").acceleration(x, V0, T)).max() > 1e-3
