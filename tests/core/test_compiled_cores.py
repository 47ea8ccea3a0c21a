"""The compiled cores (``core: compiled``) compute what the Python cores do, and hand
everything else to them: the same outputs along closed-loop trajectories (also with a
disturbance and clipped efforts), the same errors for bad input, the Python path for
batches, and the machine code kept in the disk cache (loaded from there by a new process:
tests/experiments/test_compiled_cache.py)."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from nh_experiments.closed_loop import ClosedLoop, simulate
from nh_experiments.runs import base_config
from nh_experiments.starts import sample_starts
from nh_kinematic_stabilizer.compiled_core import CompiledStabilizer
from nh_kinematics.errors import NhInputError, SingularStateError
from nh_node_tools.core_choice import chosen_core
from nh_node_tools.node_tools import ParameterError
from nh_plant.compiled_core import CompiledPlant
from nh_plant.dynamics import make_plant
from nh_plant.errors import PlantInputError, PlantSingularStateError

from nh_experiments import protocol

pytest.importorskip("numba")

SYSTEMS = ("two_wheel", "car", "hopping", "space")
DT, SUB = protocol.DT, protocol.SUBSTEPS


def _trajectory(system: str) -> tuple[object, ClosedLoop]:
    cfg = base_config(system, 0.4, x0=sample_starts(system, 1, seed=3)[0],
                      gains=protocol.REFERENCE_GAINS, record_every=1)
    return simulate(cfg), ClosedLoop(cfg)


def _assert_same(a: tuple, b: tuple) -> None:
    assert len(a) == len(b)
    for pa, pb in zip(a, b, strict=True):
        np.testing.assert_allclose(np.asarray(pb, float), np.asarray(pa, float),
                                   rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("system", SYSTEMS)
def test_the_compiled_stabilizer_is_the_python_one(system: str) -> None:
    traj, loop = _trajectory(system)
    compiled = CompiledStabilizer(loop.stabilizer, cache=None)
    assert compiled.system is loop.stabilizer.system
    for i in range(0, len(traj.x) - 1, 10):
        t, x, v = i * DT, traj.x[i], traj.v[i]
        out = compiled.compute(t, x, v)
        _assert_same(loop.stabilizer.compute(t, x, v), out)
        assert type(out.v_d) is np.ndarray and out.v_d.shape == (2,)
    # inside the inner ball (the law at z = 0) and the blend's edge: the goal itself
    goal = loop.system.goal.copy()
    _assert_same(loop.stabilizer.compute(1.0, goal, np.zeros(2)),
                 compiled.compute(1.0, goal, np.zeros(2)))
    # a batch is the Python core's (the compiled path is one state only)
    _assert_same(loop.stabilizer.compute(0.5, traj.x[:5], traj.v[:5]),
                 compiled.compute(0.5, traj.x[:5], traj.v[:5]))


@pytest.mark.parametrize("system", SYSTEMS)
def test_the_compiled_plant_step_is_the_python_one(system: str) -> None:
    traj, loop = _trajectory(system)
    # effort limits that bind on some steps: the clip and last_clipped are compiled too
    limit = 0.5 * float(np.max(np.abs(traj.effort)))
    plant = make_plant(system, effort_limit=limit)
    compiled = CompiledPlant(plant, cache=None)
    rng = np.random.default_rng(7)
    clipped = 0
    for i in range(0, len(traj.x) - 1, 10):
        x, v, T = traj.x[i], traj.v[i], traj.effort[i]
        d = 0.05 * rng.standard_normal(plant.q) if i % 20 else None
        want = plant.step(x, v, T, dt=DT, substeps=SUB, disturbance=d)
        want_effort, want_clipped = plant.last_effort.copy(), plant.last_clipped.copy()
        _assert_same(want, compiled.step(x, v, T, dt=DT, substeps=SUB, disturbance=d))
        np.testing.assert_array_equal(compiled.last_effort, want_effort)
        np.testing.assert_array_equal(compiled.last_clipped, want_clipped)
        clipped += int(want_clipped.any())
    assert clipped, "no step clipped: the clip was not exercised"


def test_bad_input_gets_the_python_cores_errors() -> None:
    _, loop = _trajectory("car")
    stab = CompiledStabilizer(loop.stabilizer, cache=None)
    plant = CompiledPlant(loop.plant, cache=None)
    x, v = loop.system.goal + 0.1, np.zeros(2)
    bad = x.copy()
    bad[0] = np.nan
    with pytest.raises(NhInputError, match="finite"):
        stab.compute(0.0, bad, v)
    with pytest.raises(PlantInputError, match="finite"):
        plant.step(bad, v, np.zeros(2))
    edge = np.array([0.5, 0.2, 0.1, 0.5 * np.pi])  # phi = pi/2: the chart's singular set
    with pytest.raises(SingularStateError):
        stab.compute(0.0, edge, v)
    with pytest.raises(PlantSingularStateError):
        plant.step(edge, v, np.zeros(2))
    with pytest.raises(PlantInputError):
        plant.step(x, v, np.zeros(3))  # wrong length: the Python step says what is wrong
    with pytest.raises(PlantInputError):
        plant.step(x, v, np.zeros(2), dt=-1.0)


def _unusual_layouts(a: np.ndarray) -> list[np.ndarray]:
    """``a`` as a strided view and as a read-only copy: float64 vectors numba would type
    apart from the contiguous, writable arrays the cores were compiled for."""
    strided = np.repeat(a, 2)[::2]
    frozen = a.copy()
    frozen.setflags(write=False)
    return [strided, frozen]


def test_other_array_layouts_take_the_python_core_without_compiling() -> None:
    traj, loop = _trajectory("space")
    stab = CompiledStabilizer(loop.stabilizer, cache=None)
    plant = CompiledPlant(loop.plant, cache=None)
    x, v, T = traj.x[5], traj.v[5], traj.effort[5]
    for xa, va, Ta in zip(_unusual_layouts(x), _unusual_layouts(v), _unusual_layouts(T),
                          strict=True):
        _assert_same(loop.stabilizer.compute(0.1, x, v), stab.compute(0.1, xa, va))
        _assert_same(loop.plant.step(x, v, T), plant.step(xa, va, Ta))
    # nothing was compiled in the control loop: one signature each, the one built
    assert len(stab._compute.signatures) == 1 and len(plant._step.signatures) == 1


def test_the_machine_code_is_kept_in_the_disk_cache(tmp_path) -> None:
    _, loop = _trajectory("two_wheel")
    first = CompiledPlant(loop.plant, cache=tmp_path)
    assert first.loaded_from_cache is False
    assert list(tmp_path.glob("nh_specialized_*.py"))
    assert list((tmp_path / "__pycache__").glob("nh_specialized_*.nbi"))


class _Logger:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def info(self, line: str) -> None:
        self.lines.append(line)


class _Node:
    def __init__(self) -> None:
        self.logger = _Logger()

    def get_logger(self) -> _Logger:
        return self.logger


def test_the_core_parameter_picks_the_core_and_refuses_without_numba(monkeypatch) -> None:
    _, loop = _trajectory("hopping")
    node = _Node()
    assert chosen_core(node, {"core": "python"}, loop.stabilizer,
                       CompiledStabilizer) is loop.stabilizer
    core = chosen_core(node, {"core": "compiled"}, loop.stabilizer,
                       lambda s: CompiledStabilizer(s, cache=None))
    assert isinstance(core, CompiledStabilizer)
    assert node.logger.lines and "core: compiled (compiled in" in node.logger.lines[-1]
    monkeypatch.setitem(sys.modules, "numba", None)  # as if it were not installed
    with pytest.raises(ParameterError, match="core: compiled needs numba.*core: python"):
        chosen_core(node, {"core": "compiled"}, loop.plant, CompiledPlant)
