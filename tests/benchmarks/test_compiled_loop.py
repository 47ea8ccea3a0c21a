"""The compiled closed loop (benchmarks/compiled_loop.py) is ``simulate_batch``: the same
one-state code specialized and compiled, so the final states agree to rounding, with and
without the effort clip and its anti-windup hold, serial and shared out over threads.

numba is a benchmark extra (requirements-bench.lock, installed by ``./nh bench``); these
checks skip without it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from compiled_loop import Specializer, compiled_closed_loop
from nh_experiments.closed_loop import simulate_batch
from nh_experiments.runs import base_config
from nh_experiments.starts import sample_starts
from nh_plant.dynamics import SYSTEM_NAMES

from nh_experiments import protocol

numba = pytest.importorskip("numba", reason="numba is installed by ./nh bench only")

STEPS = 150


def _config(system: str, **overrides):
    return base_config(system, STEPS * protocol.DT, gains=protocol.REFERENCE_GAINS,
                       record_every=1, **overrides)


@pytest.mark.parametrize("system", SYSTEM_NAMES)
def test_compiled_loop_is_simulate_batch(system: str) -> None:
    starts = sample_starts(system, 12)
    cfg = _config(system)
    ref = simulate_batch(cfg, starts)
    x, v = compiled_closed_loop(numba, cfg)(starts)
    assert np.abs(ref.x_final - ref.x[0]).max() > 1e-3  # the starts moved
    np.testing.assert_allclose(x, ref.x_final, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v, ref.v_final, rtol=0, atol=1e-12)
    xp, vp = compiled_closed_loop(numba, cfg, parallel=True)(starts)
    np.testing.assert_array_equal(xp, x)  # each start's arithmetic is its own
    np.testing.assert_array_equal(vp, v)


@pytest.mark.parametrize("system", ["two_wheel", "car"])
def test_compiled_loop_clips_and_holds_like_the_tracker(system: str) -> None:
    starts = sample_starts(system, 12)
    free = simulate_batch(_config(system), starts)
    limit = 0.3 * float(free.effort_peak.max())
    cfg = _config(system, effort_limit=limit)
    ref = simulate_batch(cfg, starts)
    assert ref.saturated.sum() >= 10 and not ref.saturated.all()  # clipped, not always
    x, v = compiled_closed_loop(numba, cfg)(starts)
    np.testing.assert_allclose(x, ref.x_final, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v, ref.v_final, rtol=0, atol=1e-12)


def test_loops_beyond_the_nominal_one_are_refused() -> None:
    with pytest.raises(ValueError, match="nominal"):
        compiled_closed_loop(numba, _config("two_wheel", disturbance_std=0.1))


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


def test_specializer_keeps_the_one_state_path_and_inlines_constants() -> None:
    spec = Specializer(numba)
    fn = spec.namespace[spec.function(_Gain().apply)]
    assert fn(0.25) == (math.sin(0.5) + 0.5, 0.5 - 1.0)
    # a non-constant attribute cannot become a compiled constant: said, not miscompiled
    class Bad(_Gain):
        scale = [2.0]

    with pytest.raises(TypeError, match="not a constant"):
        spec.function(Bad().apply)
