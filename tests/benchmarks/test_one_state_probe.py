"""The one-state probe's compiled stabilizer and plant step compute what the Python
ones do, and refuse what they refuse (so its per-call figures compare like with like;
the timings themselves are for the reader)."""

from __future__ import annotations

import numpy as np
import one_state_probe
import pytest
from nh_experiments.closed_loop import ClosedLoop, simulate
from nh_experiments.runs import base_config
from nh_experiments.starts import sample_starts

from nh_experiments import protocol

pytest.importorskip("numba")


@pytest.mark.parametrize("system", one_state_probe.SYSTEMS)
def test_compiled_one_state_agrees_with_the_python_path(system: str) -> None:
    cfg = base_config(system, 0.4, x0=sample_starts(system, 1, seed=3)[0],
                      gains=protocol.REFERENCE_GAINS, record_every=1)
    traj, loop = simulate(cfg), ClosedLoop(cfg)
    stab, plant = loop.stabilizer, loop.plant
    c_stab = one_state_probe.compiled_stabilizer(loop)
    c_plant = one_state_probe.compiled_plant_step(loop)
    for i in range(0, len(traj.x) - 1, 20):
        t, x, v, T = i * protocol.DT, traj.x[i], traj.v[i], traj.effort[i]
        for a, b in zip(stab.compute(t, x, v), c_stab(t, x, v), strict=True):
            np.testing.assert_allclose(np.asarray(b, float), np.asarray(a, float),
                                       rtol=1e-12, atol=1e-12)
        for a, b in zip(plant.step(x, v, T, dt=protocol.DT, substeps=protocol.SUBSTEPS),
                        c_plant(x, v, T), strict=True):
            np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12)
    bad = traj.x[0].copy()
    bad[0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        c_stab(0.0, bad, traj.v[0])
    with pytest.raises(ValueError, match="non-finite"):
        c_plant(bad, traj.v[0], traj.effort[0])


def test_a_state_outside_the_chart_is_refused() -> None:
    cfg = base_config("car", 0.1, x0=sample_starts("car", 1)[0])
    loop = ClosedLoop(cfg)
    edge = np.array([0.5, 0.2, 0.1, 0.5 * np.pi])  # phi = pi/2: outside the chart
    with pytest.raises(ValueError, match="outside the chart"):
        one_state_probe.compiled_stabilizer(loop)(0.0, edge, np.zeros(2))
    with pytest.raises(ValueError, match="outside the domain"):
        one_state_probe.compiled_plant_step(loop)(edge, np.zeros(2), np.zeros(2))


def test_the_report_prints_every_system() -> None:
    row = {"median_us": {"stabilizer.compute": 16.0, "compiled stabilizer": 4.0,
                         "plant.step": 22.0, "compiled plant": 3.0},
           "max_abs_difference": {"stabilizer": 0.0, "plant": 0.0}, "compile_s": 1.0}
    text = one_state_probe.report([{**row, "system": s} for s in one_state_probe.SYSTEMS],
                                  1.6)
    assert all(f"| {s} | 16 | 4 | 4 |" in text for s in one_state_probe.SYSTEMS), text
