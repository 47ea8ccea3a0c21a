"""The stabilizer's one-state path compiled (the node's ``core: compiled``).

:class:`CompiledStabilizer` is :meth:`KinematicStabilizer.compute` for one state with
the arithmetic and its checks -- the chart check, the chained form and its rates, the
law's rates, the Theorem 1 blend -- compiled by numba from the very methods the Python
core runs (:class:`~nh_compiled.specializer.Specializer`: nothing is restated), so a
call costs about a third (``results/perf.md``, per call). Its outputs equal the Python
core's to rounding (``tests``: 1e-12 along closed-loop trajectories).

Only the common case is compiled: a finite float64 state inside the chart whose outputs
come out finite. Anything else -- a batch, another dtype or length, a non-finite input
or result, a state near the chart's singular set -- is handed to the Python core, which
computes or raises exactly as it does without this class; so the errors, the batches
and the edge cases have one implementation.

The machine code is kept in numba's disk cache (:func:`nh_compiled.module_cache.cache_dir`),
named by the hash of the generated text (law, gains, goal, eps and margin are compiled
in as constants): a node started again with the same parameters loads it (~0.5 s with
numba's import) instead of compiling it (4-6 s), and does either in its constructor,
never at the first state.
"""

from __future__ import annotations

import numpy as np
from nh_compiled.specializer import (
    DEFAULT_CACHE,
    CacheChoice,
    Specializer,
    core_function,
    numbered,
    unpacked,
)
from nh_kinematics.base import KinematicSystem
from nh_kinematics.errors import is_float_vector

from nh_kinematic_stabilizer.stabilizer import (
    KinematicStabilizer,
    StabilizerOutput,
    one_state_output,
)

#: status of the compiled function: its result is the output, or the Python core decides
_DONE, _DEFER = 0, 1


def _one_state_source(spec: Specializer, stabilizer: KinematicStabilizer
                      ) -> tuple[str, str]:
    """``compute(t, x0.., v0..) -> (status, (v_d1, v_d2, vdot_d1, vdot_d2, s w1, s w2, rho,
    z..))``: the Python core's one-state path (:meth:`KinematicStabilizer.compute`), its
    callees specialized by ``spec``; ``_DEFER`` where the Python core must decide. And
    ``compute_arrays(t, x, v)``, the same on float64 vectors."""
    system = stabilizer.system
    chained = spec.function(system._chained_parts)
    chart = spec.function(system._chart_values)
    rates = spec.function(stabilizer._one_state_rates)
    blend = spec.function(stabilizer._blend)
    xs, vs = numbered("x", system.n), numbered("v", system.r)
    eps = stabilizer.eps
    n_out = 7 + system.chained_dim
    defer = f"return {_DEFER}, (0.0,) * {n_out}"
    n_chart = len(system._chart_values(system.goal.tolist()))
    margins = " and ".join(f"cv[{j}][1] > {stabilizer.singular_margin!r}"
                           for j in range(n_chart))
    chart_check = (f"    cv = {chart}(({', '.join(xs)},))\n"
                   f"    if not ({margins}):\n"
                   f"        {defer}\n") if n_chart else ""
    one_state = (f"def compute(t, {', '.join(xs + vs)}):\n"
                 f"    if not math.isfinite(t + {' + '.join(xs + vs)}):\n"
                 f"        {defer}\n"
                 + chart_check +
                 f"    z, Tm, w, R = {chained}(({', '.join(xs)},), ({', '.join(vs)},))\n"
                 f"    out = {blend}({rates}(t, z, w, {eps!r}), Tm, R, {eps!r}) + z\n"
                 f"    total = 0.0\n"
                 f"    for value in out:\n"
                 f"        total += value\n"
                 f"    if not math.isfinite(total):\n"
                 f"        {defer}\n"
                 f"    return {_DONE}, out\n")
    # the node's call: the state as arrays, unpacked in the compiled code (numba
    # dispatches two arrays faster than n + r floats, and no tolist is needed)
    arrays = (f"def compute_arrays(t, x, v):\n"
              f"    return compute(t, {unpacked('x', system.n)}, {unpacked('v', system.r)})\n")
    return one_state, arrays


class CompiledStabilizer:
    """:meth:`compute` of ``stabilizer`` with its one-state path compiled (module
    docstring); ``system`` is the stabilizer's. Built (compiled or loaded from the disk
    cache) in the constructor: ``build_s`` says how long that took,
    ``loaded_from_cache`` which it was. ``cache``: a directory, None for this process
    only, or the default (:func:`~nh_compiled.module_cache.cache_dir`)."""

    def __init__(self, stabilizer: KinematicStabilizer,
                 cache: CacheChoice = DEFAULT_CACHE) -> None:
        self.python = stabilizer
        self.system: KinematicSystem = stabilizer.system
        n, r = self.system.n, self.system.r
        # closed to other array types: those raise TypeError, and the Python core serves
        self._compute, self.loaded_from_cache, self.build_s = core_function(
            lambda spec: _one_state_source(spec, stabilizer),
            f"one-state stabilizer of {self.system.name}", "compute_arrays",
            (0.0, np.zeros(n), np.zeros(r)), cache)
        self._n, self._r, self._eps = n, r, stabilizer.eps

    def compute(self, t: float | np.ndarray, x: object, v: object) -> StabilizerOutput:
        """:meth:`KinematicStabilizer.compute`: compiled for one finite float64 state
        inside the chart, the Python core's for anything else."""
        if type(t) is float and is_float_vector(x, self._n) and is_float_vector(v, self._r):
            try:
                status, out = self._compute(t, x, v)
            except TypeError:  # an array type it was not built for (core_function)
                status = _DEFER
            if status == _DONE:
                return one_state_output(np.array(out), self._eps)
        return self.python.compute(t, x, v)


__all__ = ["CompiledStabilizer"]
