"""The compiled-kernel comparison runs and its two columns compute the same thing (so
the bench does not rot; its timings are for the reader, the machine is shared).

numba is an optional extra (requirements-bench.lock, installed by ``./nh bench`` and
``./nh test``): with it the comparison itself runs, without it the report says so."""

from __future__ import annotations

import builtins

import kernel_bench
import numpy as np
import pytest
from nh_plant.dynamics import SYSTEM_NAMES

from nh_experiments import protocol


def test_without_numba_the_report_says_so(monkeypatch) -> None:
    real_import = builtins.__import__

    def no_numba(name, *args, **kwargs):
        if name == "numba":
            raise ImportError("no numba here")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_numba)
    r = kernel_bench.kernel_comparison(quick=True)
    assert r == {"numba": None}
    assert "numba is not installed" in kernel_bench.report(r)


def test_compiled_laws_agree_with_the_generated_python() -> None:
    pytest.importorskip("numba", reason="numba (optional extra) not installed")
    r = kernel_bench.kernel_comparison(quick=True, batch=50)
    assert set(r["laws"]) == set(kernel_bench.LAWS)
    for name, f in r["laws"].items():
        # the same operations in another engine: equal to rounding of pow/sin
        assert f["max_abs_difference"] < 1e-9, (name, f)
        assert f["python_us"] > 0 and f["numba_us"] > 0 and f["numba_batch_us"] > 0
        assert f["first_call_warm_s"] > 0 and f["import_s"] > 0
    assert set(r["elementary"]) == {"tan", "sin", "cos", "sqrt"}
    assert all(f["numpy_us"] > 0 and f["compiled_loop_us"] > 0 for f in r["elementary"].values())
    assert "| rho_exponential_4 (car) |" in kernel_bench.report(r)
    assert set(r["plants"]) == set(SYSTEM_NAMES)
    for name, f in r["plants"].items():
        assert f["max_abs_difference"] < 1e-12, (name, f)
        assert f["numpy_us"] > 0 and f["compiled_us"] > 0 and f["parallel_us"] > 0
        assert f["threads"] >= 1
    assert "| space |" in kernel_bench.report(r)


@pytest.mark.parametrize("parallel", [False, True], ids=["serial", "prange"])
@pytest.mark.parametrize("system", SYSTEM_NAMES)
def test_compiled_plant_step_is_the_plants_one_state_step(system: str, parallel: bool) -> None:
    """The compiled loop, built from the plant's own source, advances each start exactly
    as the plant's one-state step does (the same operations on floats), also when the
    starts are shared out over threads."""
    numba = pytest.importorskip("numba", reason="numba (optional extra) not installed")
    step, plant = kernel_bench.compiled_plant_step(numba, system, parallel=parallel)
    x, v, T, d = kernel_bench.plant_batch_states(system, 8)
    xc, vc = step(x, v, T, d, protocol.DT / protocol.SUBSTEPS, protocol.SUBSTEPS)
    assert np.abs(vc - v).max() > 1e-6  # it moved
    for i in range(len(x)):
        xi, vi = plant.step(x[i], v[i], T[i], dt=protocol.DT, substeps=protocol.SUBSTEPS,
                            disturbance=d[i])
        np.testing.assert_array_equal(xc[i], xi)
        np.testing.assert_array_equal(vc[i], vi)
