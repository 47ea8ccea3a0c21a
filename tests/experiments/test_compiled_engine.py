"""The compiled engine (``ClosedLoopConfig(engine="compiled")``) is the numpy engine:
every recorded series, the statistics, the final states and the failure times agree to
rounding, with the experiments' whole scope in the batch (per-start gains and ball radii,
keyed disturbance streams, the effort clip with its anti-windup hold, frozen starts),
whatever the number of threads.

numba is an optional extra (requirements-bench.lock; ``./nh test`` installs it); the
checks that compile skip without it."""

from __future__ import annotations

import math
import sys
from dataclasses import replace

import numpy as np
import pytest
from nh_adaptive_tracker.tracker import TrackerGains
from nh_experiments.batch import simulate_batch
from nh_experiments.closed_loop import ClosedLoopConfig, PerStart, SimResult
from nh_experiments.runs import Variant, base_config, run_variants
from nh_experiments.starts import sample_starts
from nh_kinematics.errors import NhInputError, SingularStateError
from nh_plant.dynamics import SYSTEM_NAMES

from nh_compiled import specializer
from nh_experiments import baselines, compiled, freeze_guard, protocol

try:
    import numba
except ImportError:  # the refusal checks below still run
    numba = None
needs_numba = pytest.mark.skipif(numba is None, reason="numba (optional extra) not installed")

SERIES = ("x", "v", "v_d", "vdot_d", "rho", "z", "force", "effort", "adaptive_norms")
SUMMARY = ("x_final", "v_final", "force_peak", "effort_peak", "effort_rms")


def assert_same_result(res: SimResult, ref: SimResult, atol: float = 1e-9) -> None:
    """Equal to rounding: the engines do the same arithmetic, apart from numpy's batch
    reductions (rho, norms) and libm against numpy's ufuncs in the last bit."""
    np.testing.assert_array_equal(res.t, ref.t)
    for name in SERIES + SUMMARY:
        a, b = getattr(res, name), getattr(ref, name)
        assert a.shape == b.shape, name
        finite = np.abs(b[np.isfinite(b)])
        scale = max(1.0, float(finite.max(initial=0.0)))
        np.testing.assert_allclose(a, b, rtol=0, atol=atol * scale, err_msg=name)
    np.testing.assert_array_equal(res.saturated, ref.saturated)
    np.testing.assert_array_equal(res.failed_at, ref.failed_at)


def _both(cfg: ClosedLoopConfig, starts: np.ndarray, ps: PerStart | None = None,
          on_singular: str = "freeze") -> tuple[SimResult, SimResult]:
    return (simulate_batch(replace(cfg, engine="compiled"), starts, ps, on_singular),
            simulate_batch(cfg, starts, ps, on_singular))


@needs_numba
@pytest.mark.parametrize("system", SYSTEM_NAMES)
def test_engines_agree_over_the_experiments_scope(system: str) -> None:
    """Two gain sets (one with beta = 0, the proportional end of a sweep), two ball
    radii, a per-start disturbance (bias and noise from keyed streams) and recording
    every 5th sample, as ``run_variants`` puts them in one batch."""
    starts = sample_starts(system, 5)
    cfg = base_config(system, 0.6, record_every=5, disturbance_bias=0.0)
    variants = [
        Variant("reference", protocol.REFERENCE_GAINS, eps=1e-3,
                disturbance_bias=np.linspace(0.0, 0.4, 5), disturbance_std=0.3),
        Variant("proportional", protocol.PAPER_GAINS, eps=0.2, adaptive=False,
                disturbance_bias=0.1, disturbance_std=np.linspace(0.5, 0.0, 5)),
    ]
    fast = run_variants(replace(cfg, engine="compiled"), starts, variants)
    ref = run_variants(cfg, starts, variants)
    for name in ref:
        assert np.abs(ref[name].x_final - starts).max() > 1e-3  # the starts moved
        assert np.abs(ref[name].adaptive_norms).max() > 0 or name == "proportional"
        assert_same_result(fast[name], ref[name])


@needs_numba
@pytest.mark.parametrize("system, change", [
    ("two_wheel", {"law": "smooth_time_varying"}),  # law (9): the baselines' smooth row
    ("space", {"plant_params": "heavy", "disturbance_bias": 0.5}),  # heavy + bias
])
def test_engines_agree_on_the_baselines_adaptive_rows(system: str, change: dict) -> None:
    """The baselines' rows on the compiled engine: another generated law, and true
    parameters the plant is given (baked into the compiled loop) with a bias."""
    if change.get("plant_params") == "heavy":
        change = {**change, "plant_params": baselines.heavy_params(system)}
    starts = sample_starts(system, 4)
    cfg = base_config(system, 0.6, record_every=5, **change)
    fast, ref = _both(cfg, starts)
    assert np.abs(ref.x_final - starts).max() > 1e-3
    assert_same_result(fast, ref)


@needs_numba
def test_the_result_does_not_depend_on_the_thread_count() -> None:
    starts = sample_starts("car", 6)
    cfg = base_config("car", 0.3, record_every=3, disturbance_std=0.2, engine="compiled")
    many = simulate_batch(cfg, starts, on_singular="freeze")
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        one = simulate_batch(cfg, starts, on_singular="freeze")
    finally:
        numba.set_num_threads(threads)
    for name in SERIES + SUMMARY:
        np.testing.assert_array_equal(getattr(one, name), getattr(many, name), err_msg=name)


@needs_numba
@pytest.mark.parametrize("system", ["two_wheel", "car"])
def test_engines_agree_when_the_efforts_saturate(system: str) -> None:
    starts = sample_starts(system, 8)
    free = simulate_batch(base_config(system, 0.3, record_every=1), starts)
    cfg = base_config(system, 0.3, record_every=1,
                      effort_limit=0.3 * float(free.effort_peak.max()))
    fast, ref = _both(cfg, starts)
    assert ref.saturated.sum() >= 10 and not ref.saturated.all()  # clipped, not always
    assert_same_result(fast, ref)


@needs_numba
def test_engines_stop_the_same_start_at_the_same_time(monkeypatch) -> None:
    """A start frozen near the (test's) singular set: held state, zero v_d and force,
    the last rho and z, the adaptation decaying on the goal at rest, from the same
    sample on; the other start goes on."""
    monkeypatch.setattr(freeze_guard, "FREEZE_MARGIN", 1.85)  # hopping: r < 1.85 "singular"
    starts = np.array([[-0.3, 0.6, 2.6], [0.05, -0.05, 2.1]])
    cfg = ClosedLoopConfig(system="hopping", x0=starts[0], t_final=3.0,
                           gains=TrackerGains(k=100.0), record_every=10)
    fast, ref = _both(cfg, starts)
    assert math.isfinite(ref.failed_at[0]) and math.isinf(ref.failed_at[1])
    assert_same_result(fast, ref)


@needs_numba
def test_engines_stop_diverging_starts_and_non_finite_forces(monkeypatch) -> None:
    """Diverged (beyond the test's distance) and a force that overflows (k = 1e308): the
    freeze guard's other rules, in both engines at the same sample (the starts are
    two-wheel's, whose chart is everywhere)."""
    monkeypatch.setattr(freeze_guard, "DIVERGED_DISTANCE", 0.9)  # start 0 is 1.0 away
    starts = np.array([[1.0, 0.5, 0.3], [0.1, 0.1, 0.1], [-0.2, 0.3, 0.1]])
    cfg = base_config("two_wheel", 0.5, record_every=1)
    ps = PerStart(k=np.array([protocol.REFERENCE_GAINS.k, protocol.REFERENCE_GAINS.k, 1e308]))
    fast, ref = _both(cfg, starts, ps)
    assert ref.failed_at[0] == 0.0 and math.isinf(ref.failed_at[1])
    assert 0.0 < ref.failed_at[2] < 0.5  # its force overflows once Theta moves
    assert_same_result(fast, ref)


@needs_numba
def test_raise_mode_raises_what_the_numpy_engine_raises() -> None:
    """The stabilizer's singular margin (0.5 here) is the edge in raise mode: start 1's
    leg (r = 0.4) is inside it."""
    starts = np.array([[0.5, -0.5, 1.5], [0.5, -0.5, 0.4]])
    cfg = base_config("hopping", 0.2, stabilizer_params={"singular_margin": 0.5})
    with pytest.raises(SingularStateError):
        simulate_batch(cfg, starts)
    with pytest.raises(SingularStateError, match="start 1 left the chart .*engine='compiled'"):
        simulate_batch(replace(cfg, engine="compiled"), starts)


def test_the_compiled_engine_refuses_what_it_does_not_run(monkeypatch) -> None:
    starts = sample_starts("two_wheel", 2)
    with pytest.raises(NhInputError, match="engine="):
        base_config("two_wheel", 0.1, engine="fortran")
    with pytest.raises(NhInputError, match="tracker='proportional'"):
        simulate_batch(base_config("two_wheel", 0.1, tracker="proportional",
                                   engine="compiled"), starts)
    monkeypatch.setattr(compiled, "_COMPILED", {})
    monkeypatch.setitem(sys.modules, "numba", None)  # as if not installed
    with pytest.raises(NhInputError, match="needs numba"):
        simulate_batch(base_config("two_wheel", 0.1, engine="compiled"), starts)


class _Gain:
    """A method reading constants and calling another method with the module argument."""

    scale = 2.0
    offsets = (0.5, -1.0)

    def apply(self, a, xp):
        if type(a) is float:  # the one-state path is the one kept
            return self._shifted(a * self.scale, xp)
        return xp.ndarray_only_path(a)

    def _shifted(self, a, xp):
        return [xp.sin(a) + self.offsets[0], a + self.offsets[1]]

    def check(self, a):
        if a > SCALE_LIMIT:
            return f"a={a} is beyond {SCALE_LIMIT}"
        return None


SCALE_LIMIT = 3.0


@needs_numba
def test_specializer_keeps_the_one_state_path_and_inlines_constants() -> None:
    spec = specializer.Specializer()
    apply, check = spec.function(_Gain().apply), spec.function(_Gain().check, predicate=True)
    module = spec.build("test").module
    fn, check = getattr(module, apply), getattr(module, check)
    assert fn(0.25) == (math.sin(0.5) + 0.5, 0.5 - 1.0)
    assert check(3.5) is True and check(2.5) is False  # module constant inlined

    # a non-constant attribute cannot become a compiled constant: said, not miscompiled
    class Bad(_Gain):
        scale = [2.0]

    with pytest.raises(TypeError, match="not a constant"):
        spec.function(Bad().apply)
