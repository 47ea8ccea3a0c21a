"""The plant's one-state step compiled (the plant node's ``core: compiled``).

:class:`CompiledPlant` is :meth:`Plant.step` for one state -- the domain check, the
effort clip, the model's ``prepare`` and RK4 with ``substeps`` steps over the model's
``rates``, the checks of the result -- compiled by numba from the very code the Python
step runs (the integrator's unrolled RK4 and the model's methods, through
:class:`~nh_compiled.specializer.Specializer`: nothing is restated), about a fifth of
the Python step's cost (``results/perf.md``, per call). Its states equal the Python
step's (``tests``: 1e-12 along closed-loop trajectories, with and without disturbance
and clipping).

Only the common case is compiled: finite float64 inputs of the right lengths, a valid
``dt`` and ``substeps``, a state inside the model's domain before and after the step.
Anything else is handed to the Python step, which computes or raises exactly as it does
without this class (one implementation of the errors and of batches).

The machine code is kept in numba's disk cache
(:func:`nh_compiled.module_cache.cache_dir`), named by the hash of the generated text
(the dynamics' parameters and effort limits are compiled in): a node started again with
the same parameters loads it instead of compiling, in the constructor.
"""

from __future__ import annotations

import math

import numpy as np
from nh_compiled.specializer import (
    DEFAULT_CACHE,
    CacheChoice,
    Specializer,
    core_function,
    numbered,
    unpacked,
)
from nh_kinematics.errors import is_float_vector

from nh_plant.dynamics import Plant
from nh_plant.integrator import unrolled_rk4_source

#: status of the compiled function: its result is the step, or the Python step decides
_DONE, _DEFER = 0, 1


def _tuple(names: list[str]) -> str:
    return f"({', '.join(names)}{',' if len(names) == 1 else ''})"


def _one_state_source(spec: Specializer, plant: Plant) -> tuple[str, str]:
    """``step(x0.., v0.., T0.., d0.., h, substeps) -> (status, x_next, v_next, T_applied)``:
    :meth:`Plant.step`'s one-state path (``_step_single``), its callees specialized by
    ``spec``; ``_DEFER`` where the Python step must decide. And ``step_arrays(x, v, T, d,
    h, substeps)``, the same on float64 vectors."""
    model = plant.model
    na, nc, r = len(model.active), len(model.cyclic), plant.r
    rk4 = spec.source(unrolled_rk4_source(na + r, nc), {0: model.rates})
    prepare = spec.function(model.prepare)
    outside = spec.function(model.domain_error_scalar, predicate=True)
    xs, vs = numbered("x", plant.n), numbered("v", r)
    ts, ds = numbered("T", plant.p), numbered("d", plant.q)
    zeros = f"(0.0,) * {plant.n}, (0.0,) * {r}, (0.0,) * {plant.p}"
    defer = f"return {_DEFER}, {zeros}"
    clip = "".join(f"    {t} = min(max({t}, {-lim!r}), {lim!r})\n"
                   for t, lim in zip(ts, plant.effort_limit_list or (), strict=False))
    active = [xs[i] for i in model.active]
    cyclic = [xs[i] for i in model.cyclic]
    # the configuration from the integrator's layout [active, v, cyclic] (as _pick_config)
    config = [f"y[{j if j < na else j + r}]" for j in model.config_perm]
    finite = " + ".join(xs + vs + ts + ds)
    sizes = (("x", plant.n), ("v", r), ("T", plant.p), ("d", plant.q))
    one_state = (f"def step({', '.join(xs + vs + ts + ds)}, h, substeps):\n"
                 f"    if not math.isfinite({finite}):\n"
                 f"        {defer}\n"
                 f"    if {outside}({_tuple(xs)}):\n"
                 f"        {defer}\n"
                 + clip +
                 f"    args = {prepare}({_tuple(ts)}, {_tuple(ds)})\n"
                 f"    y = {rk4}({_tuple(active + vs)}, {_tuple(cyclic)}, args, h, substeps)\n"
                 f"    total = 0.0\n"
                 f"    for value in y:\n"
                 f"        total += value\n"
                 f"    if not math.isfinite(total):\n"
                 f"        {defer}\n"
                 f"    xn = ({', '.join(config)},)\n"
                 f"    if {outside}(xn):\n"
                 f"        {defer}\n"
                 f"    return {_DONE}, xn, {_tuple([f'y[{na + k}]' for k in range(r)])}, "
                 f"{_tuple(ts)}\n")
    # the node's call: arrays, unpacked in the compiled code (numba dispatches four
    # arrays faster than their floats, and no tolist is needed)
    arrays = (f"def step_arrays(x, v, T, d, h, substeps):\n"
              f"    return step({', '.join(unpacked(name, size) for name, size in sizes)}, "
              f"h, substeps)\n")
    return one_state, arrays


class CompiledPlant:
    """:meth:`step` of ``plant`` with its one-state path compiled (module docstring),
    setting :attr:`last_effort` and :attr:`last_clipped` as :meth:`Plant.step` does.
    Built (compiled, or loaded from the disk cache) in the constructor: ``build_s`` says
    how long that took, ``loaded_from_cache`` which it was. ``cache``: a directory,
    None for this process only, or the default
    (:func:`~nh_compiled.module_cache.cache_dir`)."""

    def __init__(self, plant: Plant, cache: CacheChoice = DEFAULT_CACHE) -> None:
        self.python = plant
        self.n, self.r, self.p, self.q = plant.n, plant.r, plant.p, plant.q
        # closed to other array types: those raise TypeError, and the Python step serves
        self._step, self.loaded_from_cache, self.build_s = core_function(
            lambda spec: _one_state_source(spec, plant), f"one-state plant step of {plant.name}",
            "step_arrays", (*(np.zeros(k) for k in (self.n, self.r, self.p, self.q)), 0.0, 1),
            cache)
        self._zero_d = np.zeros(self.q)  # no disturbance: d = 0 (prepare adds it)
        self.last_clipped: np.ndarray = plant.no_clip
        self.last_effort: np.ndarray = np.zeros(self.p)

    def step(self, x: object, v: object, T: object, dt: float = 0.002, substeps: int = 4,
             disturbance: object | None = None) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`Plant.step`: compiled for one valid state, the Python step's else."""
        if (is_float_vector(x, self.n) and is_float_vector(v, self.r)
                and is_float_vector(T, self.p)
                and (disturbance is None or is_float_vector(disturbance, self.q))
                and type(substeps) is int and substeps >= 1 and 0.0 < dt < math.inf):
            d = self._zero_d if disturbance is None else disturbance
            try:
                status, xn, vn, applied = self._step(x, v, T, d, dt / substeps, substeps)
            except TypeError:  # an array type it was not built for (core_function)
                status = _DEFER
            if status == _DONE:
                self.last_effort = np.array(applied)
                Ts = T.tolist()  # Python's comparison: numpy's != and any() cost ~1 us more
                self.last_clipped = (self.python.no_clip if list(applied) == Ts else
                                     np.array([a != t for a, t in zip(applied, Ts, strict=True)]))
                return np.array(xn), np.array(vn)
        out = self.python.step(x, v, T, dt=dt, substeps=substeps, disturbance=disturbance)
        self.last_effort, self.last_clipped = self.python.last_effort, self.python.last_clipped
        return out


__all__ = ["CompiledPlant"]
