"""The compiled engine of :func:`~nh_experiments.batch.simulate_batch`
(``ClosedLoopConfig(engine="compiled")``): the whole batched closed loop as one numba
loop over the starts, built from the nodes' own one-state code.

Why a second engine (measured, issue #12; ``results/perf.md``): the numpy engine's
cost at batch 1000 is per-operation overhead (a few hundred small array operations per
sample), 4.0-7.4e5 system-steps/s on a slow day; the same loop compiled runs 1.3-3.5e6
on one thread and 2.0-5.3e6 on two. The numpy engine stays
the reference (and the only one without numba, an optional extra:
``requirements-bench.lock``).

Nothing here restates a formula: :class:`~nh_compiled.specializer.Specializer` turns
the one-state methods the nodes run (the chart and chained form, the stabilizer's law
rates and Theorem 1 blend, the generated laws, B^-1, the plant model's ``prepare``,
``rates`` and domain check, the integrator's unrolled RK4, law (12)'s unrolled update)
into numba functions. Written by hand (:func:`_sample_loop_source`): the order of one
sample (``closed_loop``'s module docstring), the per-sample guards of the nodes' classes
(``SampledStabilizer``'s non-finite v_d, ``SampledTracker.step``'s non-finite force,
clip and anti-windup flag),
the freeze guard's rules (``freeze_guard``) and the recording and statistics of
``closed_loop._loop``; ``tests/experiments/test_compiled_engine.py`` holds every output
equal to the numpy engine's, with disturbance, per-start gains and ball radii, clipping
and frozen starts.

Scope: the adaptive tracker with the chained-form stabilizer (the experiments' loop);
anything else is refused with the reason. The starts run in parallel on numba's threads;
each start's arithmetic is its own, so the result does not depend on the thread count.
Compiled loops are kept per process, keyed by the config less the fields passed as
arguments (``ARGUMENT_FIELDS``: gains, ball radius, limits, dt, disturbance, ...), and
between processes in a disk cache (:func:`cache_dir`) named by the hash of the generated
code: a second run of the same system compiles nothing, a new process loads the machine
code in about a second.
"""

from __future__ import annotations

import math
import textwrap
from dataclasses import fields
from typing import Any

import numpy as np
from nh_adaptive_tracker.tracker import unrolled_update_source
from nh_compiled.module_cache import CompiledModule, cache_dir, require_numba
from nh_compiled.specializer import Specializer
from nh_kinematics.errors import NhInputError, SingularStateError
from nh_plant.errors import PlantSingularStateError
from nh_plant.integrator import unrolled_rk4_source

from . import freeze_guard
from .closed_loop import ClosedLoop, ClosedLoopConfig, PerStart, SimResult, effort_rms


def _tuple(items: list[str]) -> str:
    """A tuple display of ``items`` (``(a,)`` for one)."""
    return f"({', '.join(items)}{',' if len(items) == 1 else ''})"


# ------------------------------------------------------------------------------ engine
#: why a start stopped (per start; 0: it did not)
_CHART, _INVALID_V_D, _BAD_FORCE, _PLANT = 1, 2, 3, 4
_CAUSES = {
    _CHART: (SingularStateError, "left the chart (or diverged)"),
    _INVALID_V_D: (NhInputError, "got a non-finite v_d"),
    _BAD_FORCE: (NhInputError, "got a non-finite force"),
    _PLANT: (PlantSingularStateError, "left the plant model's domain in its step"),
}
#: samples per call of the compiled loop (the disturbance is drawn per call)
CHUNK = 256


def _sample_loop_source(loop: ClosedLoop, spec: Specializer) -> str:
    """The compiled loop's source: samples ``k0 .. k1 - 1`` of every start, in
    ``closed_loop``'s order, with the freeze guard's rules and the recording (module
    docstring). Every system here has r = p = 2."""
    system, stab, model = loop.system, loop.stabilizer, loop.plant.model
    n, r, q, cd = system.n, system.r, loop.plant.q, system.chained_dim
    if (r, system.p) != (2, 2):  # the loop below writes the two components out
        raise NhInputError(f"engine='compiled': r = p = 2 only, not {system.name}'s "
                           f"r = {r}, p = {system.p}")
    m = loop.tracker.m
    na, nc = len(model.active), len(model.cyclic)
    n_chart = len(system._chart_values(system.goal.tolist()))
    chained = spec.function(system._chained_parts)
    chart = spec.function(system._chart_values)
    law_rates = spec.function(stab._one_state_rates)
    blend = spec.function(stab._blend)
    update = spec.source(unrolled_update_source(r))
    b_inv = spec.function(system._B_inv_entries)
    prepare = spec.function(model.prepare)
    outside = spec.function(model.domain_error_scalar, predicate=True)
    rk4 = spec.source(unrolled_rk4_source(na + r, nc), {0: model.rates})
    goal = [spec.constant(float(g)) for g in system.goal]

    def each(fmt: str, count: int, sep: str = ", ") -> str:
        return sep.join(fmt.format(j=j) for j in range(count))

    xs, vs, th = each("x{j}", n), each("v{j}", r), each("th{j}", r * m)
    outs = [f"o{j}" for j in range(na + r + nc)]
    config_rows = [f"o{j}" if j < na else f"o{j + r}" for j in model.config_perm]
    margin = {0: "math.inf", 1: "cv[0][1]"}.get(n_chart, f"min({each('cv[{j}][1]', n_chart)})")
    near = " and ".join(f"abs(x{j} - {goal[j]}) < far_max" for j in range(n))

    def sum_sq(cols: range) -> str:  # of Theta's columns cols, over its r rows
        return " + ".join(f"th{i * m + j} * th{i * m + j}" for i in range(r) for j in cols)

    norm_f, norm_a, norm_b = sum_sq(range(1)), sum_sq(range(1, 1 + r)), sum_sq(range(1 + r, m))
    finite = "math.isfinite"
    zeros_rm = _tuple(["0.0"] * (r * m))
    body = f"""
        {xs}, = {each('X[i, {j}]', n)},
        {vs}, = {each('V[i, {j}]', r)},
        theta = {_tuple([f'TH[i, {j}]' for j in range(r * m)])}
        prev = {_tuple([f'PREV[i, {j}]' for j in range(r * m)])}
        hold, alive, failed, cause = HOLD[i], ALIVE[i], FAILED[i], CAUSE[i]
        last_rho = LAST_RHO[i]
        {each('lz{j}', cd)}, = {each('LAST_Z[i, {j}]', cd)},
        decay, gain, kgain, eps = DECAY[i], GAIN[i], KGAIN[i], EPS[i]
        fp0, fp1, tp0, tp1, ts0, ts1 = F_PEAK[i, 0], F_PEAK[i, 1], T_PEAK[i, 0], \
            T_PEAK[i, 1], T_SQ[i, 0], T_SQ[i, 1]
        count = COUNT[i]
        for k in range(k0, k1):
            t = k * dt
            # the freeze guard's rules: near the chart's edge, or diverged
            if alive:
                {f"cv = {chart}({_tuple(xs.split(', '))})" if n_chart else ""}
                if not ({margin} > margin_min and {near}):
                    alive, failed, cause = False, t, {_CHART}
            if alive:
                xs, vs = {_tuple(xs.split(', '))}, {_tuple(vs.split(', '))}
            else:  # a stopped start: the blocks see the goal at rest
                xs, vs = {_tuple(goal)}, {_tuple(['0.0'] * r)}
            # stabilizer (SampledStabilizer: time from the stamp, non-finite v_d -> 0)
            z, Tm, w, R = {chained}(xs, vs)
            vd0, vd1, ad0, ad1, _sw0, _sw1, rho = {blend}(
                {law_rates}((k * dt_ns) / 1e9, z, w, eps), Tm, R, eps)
            if not ({finite}(vd0) and {finite}(vd1) and {finite}(ad0) and {finite}(ad1)):
                vd0, vd1, ad0, ad1 = 0.0, 0.0, 0.0, 0.0
                if alive:
                    alive, failed, cause = False, t, {_INVALID_V_D}
            # tracker (SampledTracker.step: law (12), B^-1, non-finite -> reset, clip)
            F, theta, prev = {update}(vs, (vd0, vd1), (ad0, ad1), theta, prev, decay,
                                      gain, kgain, hold)
            F0, F1 = F
            bad = not ({finite}(F0) and {finite}(F1))
            if bad:
                F0, F1 = 0.0, 0.0
            (a, b), (c, d) = {b_inv}(xs)
            T0 = a * F0 + b * F1
            T1 = c * F0 + d * F1
            if not ({finite}(T0) and {finite}(T1)):
                F0, F1, T0, T1 = 0.0, 0.0, 0.0, 0.0
                bad = True
            if bad:
                theta, prev = {zeros_rm}, {zeros_rm}
                if freeze and alive:
                    alive, failed, cause = False, t, {_BAD_FORCE}
            saturated = abs(T0) > limit or abs(T1) > limit
            if saturated:
                T0 = min(max(T0, -limit), limit)
                T1 = min(max(T1, -limit), limit)
            hold = saturated and anti_windup
            if alive:  # statistics of the live starts; a stopped one commands nothing
                fp0, fp1 = max(fp0, abs(F0)), max(fp1, abs(F1))
                tp0, tp1 = max(tp0, abs(T0)), max(tp1, abs(T1))
                ts0, ts1 = ts0 + T0 * T0, ts1 + T1 * T1
                count += 1.0
            else:
                F0, F1, T0, T1 = 0.0, 0.0, 0.0, 0.0
            if k % every == 0:
                j = k // every
                {each('R_X[j, i, {j}] = x{j}', n, '; ')}
                {each('R_V[j, i, {j}] = v{j}', r, '; ')}
                if alive:
                    last_rho = rho
                    {each('lz{j}', cd)}, = {each('z[{j}]', cd)},
                    R_VD[j, i, 0], R_VD[j, i, 1] = vd0, vd1
                    R_AD[j, i, 0], R_AD[j, i, 1] = ad0, ad1
                R_RHO[j, i] = last_rho
                {each('R_Z[j, i, {j}] = lz{j}', cd, '; ')}
                R_F[j, i, 0], R_F[j, i, 1] = F0, F1
                R_T[j, i, 0], R_T[j, i, 1] = T0, T1
                R_SAT[j, i] = saturated
                {th}, = theta
                R_NORMS[j, i, 0] = math.sqrt({norm_f})
                R_NORMS[j, i, 1] = math.sqrt({norm_a})
                R_NORMS[j, i, 2] = math.sqrt({norm_b})
            if k == steps or not alive:
                continue
            # plant: its clip, then RK4 with the efforts and disturbance held
            T0 = min(max(T0, -plant_limit[0]), plant_limit[0])
            T1 = min(max(T1, -plant_limit[1]), plant_limit[1])
            if {outside}(xs):
                alive, failed, cause = False, t + dt, {_PLANT}
                continue
            args = {prepare}((T0, T1), {_tuple([f'D[k - k0, i, {j}]' for j in range(q)])})
            {', '.join(outs)}, = {rk4}({_tuple([f'x{j}' for j in model.active] + vs.split(', '))},
                {_tuple([f'x{j}' for j in model.cyclic])}, args, h, substeps)
            if not ({' and '.join(f'{finite}({o})' for o in outs)}) or {outside}(
                    {_tuple(config_rows)}):
                alive, failed, cause = False, t + dt, {_PLANT}
                continue
            {xs}, = {', '.join(config_rows)},
            {vs}, = {', '.join(outs[na:na + r])},
        {each('X[i, {j}] = x{j}', n, '; ')}
        {each('V[i, {j}] = v{j}', r, '; ')}
        {each('TH[i, {j}] = theta[{j}]', r * m, '; ')}
        {each('PREV[i, {j}] = prev[{j}]', r * m, '; ')}
        HOLD[i], ALIVE[i], FAILED[i], CAUSE[i] = hold, alive, failed, cause
        LAST_RHO[i] = last_rho
        {each('LAST_Z[i, {j}] = lz{j}', cd, '; ')}
        F_PEAK[i, 0], F_PEAK[i, 1], T_PEAK[i, 0], T_PEAK[i, 1] = fp0, fp1, tp0, tp1
        T_SQ[i, 0], T_SQ[i, 1] = ts0, ts1
        COUNT[i] = count
"""
    return f"def one_start(i, {_PARAMS}):\n" + textwrap.indent(textwrap.dedent(body), "    ")


#: the parameters of the compiled loop (``one_start`` takes the start's index first)
_PARAMS = """k0, k1, steps, X, V, TH, PREV, HOLD, ALIVE, FAILED, CAUSE, LAST_RHO, LAST_Z,
    F_PEAK, T_PEAK, T_SQ, COUNT, DECAY, GAIN, KGAIN, EPS, D, every,
    R_X, R_V, R_VD, R_AD, R_RHO, R_Z, R_F, R_T, R_SAT, R_NORMS,
    dt, dt_ns, h, substeps, limit, plant_limit, anti_windup, margin_min, far_max, freeze"""
#: the parallel loop over the starts (a call per start keeps numba's parallel analysis
#: out of the sample loop)
_CHUNK_SOURCE = f"""
def chunk({_PARAMS}):
    for i in prange(X.shape[0]):
        one_start(i, {_PARAMS})
"""


#: compiled loops of this process, by the config less its argument fields
_COMPILED: dict[str, CompiledModule] = {}
#: ClosedLoopConfig fields the compiled loop takes as arguments (or per-start arrays);
#: every other field keys a loop, so a field added later is keyed until it is listed
#: here (a wrong omission costs a rebuild that finds the same module, never a wrong loop)
ARGUMENT_FIELDS = frozenset({
    "x0", "t_final", "dt", "substeps", "gains", "eps", "effort_limit", "disturbance_bias",
    "disturbance_std", "seed", "record_every", "engine"})
def _cache_key(c: ClosedLoopConfig) -> str:
    def keyable(value: Any) -> Any:
        if isinstance(value, np.ndarray):
            return value.tolist()
        if isinstance(value, dict):
            return sorted((k, keyable(v)) for k, v in value.items())
        return value

    return repr([(f.name, keyable(getattr(c, f.name))) for f in fields(c)
                 if f.name not in ARGUMENT_FIELDS])


def compiled_sample_loop(config: ClosedLoopConfig) -> CompiledModule:
    """The module of ``config``'s compiled loop (:func:`_sample_loop_source`; its
    function ``chunk``), built on first use in this process (~0.1 s) and kept; the
    machine code comes from the disk cache (:func:`cache_dir`) where a process made it
    before, else numba compiles it at the first :meth:`~CompiledModule.ready` (5-15 s)."""
    if config.tracker != "adaptive" or config.stabilizer != "chained":
        raise NhInputError(
            f"engine='compiled' runs the adaptive tracker with the chained-form stabilizer, "
            f"not tracker={config.tracker!r}, stabilizer={config.stabilizer!r}; use "
            "engine='numpy'")
    key = _cache_key(config)
    if key not in _COMPILED:
        try:  # the clear error where it is missing
            require_numba("engine='compiled'", "engine='numpy'")
        except ImportError as exc:
            raise NhInputError(str(exc)) from exc
        spec = Specializer()
        spec.define(_sample_loop_source(ClosedLoop(config), spec))
        spec.define(_CHUNK_SOURCE, parallel=True)
        _COMPILED[key] = spec.build(f"compiled closed loop of {config.system}", cache_dir())
    return _COMPILED[key]


def simulate_batch_compiled(config: ClosedLoopConfig, x0s: np.ndarray,
                            per_start_params: PerStart | None, freeze: bool) -> SimResult:
    """:func:`~nh_experiments.batch.simulate_batch` on the compiled engine (its
    arguments checked there); the same :class:`SimResult`."""
    module = compiled_sample_loop(config)
    b = x0s.shape[0]
    # the batch's objects: they check the config and the per-start parameters exactly as
    # the numpy engine does, and hold the per-start coefficients and disturbance streams
    loop = ClosedLoop(config, batch_shape=(b,), per_start_params=per_start_params)
    system, plant, tracker = loop.system, loop.plant, loop.tracker
    x = np.array(x0s, dtype=float, order="C")  # one layout: one compiled signature
    system.check_state(x)
    n, r, p, q, cd = system.n, system.r, system.p, plant.q, system.chained_dim
    steps, every = config.steps, config.record_every
    n_rec = steps // every + 1

    def per_start(value: Any) -> np.ndarray:  # a writable copy: one compiled signature
        return np.array(np.broadcast_to(np.asarray(value, dtype=float), (b,)))

    coefficients = [per_start(a) for a in (tracker._decay, tracker._gain, tracker._k,
                                           loop.stabilizer.eps)]
    state = dict(
        X=x, V=np.zeros((b, r)), TH=np.zeros((b, r * tracker.m)),
        PREV=np.zeros((b, r * tracker.m)), HOLD=np.ones(b, dtype=bool),  # no previous sample
        ALIVE=np.ones(b, dtype=bool), FAILED=np.full(b, math.inf),
        CAUSE=np.zeros(b, dtype=np.int64), LAST_RHO=np.zeros(b), LAST_Z=np.zeros((b, cd)),
        F_PEAK=np.zeros((b, r)), T_PEAK=np.zeros((b, p)), T_SQ=np.zeros((b, p)),
        COUNT=np.zeros(b))
    rec = dict(
        R_X=np.zeros((n_rec, b, n)), R_V=np.zeros((n_rec, b, r)),
        R_VD=np.zeros((n_rec, b, r)), R_AD=np.zeros((n_rec, b, r)),
        R_RHO=np.zeros((n_rec, b)), R_Z=np.zeros((n_rec, b, cd)),
        R_F=np.zeros((n_rec, b, r)), R_T=np.zeros((n_rec, b, p)),
        R_SAT=np.zeros((n_rec, b), dtype=bool), R_NORMS=np.zeros((n_rec, b, 3)))
    sampled = loop.sampled_tracker
    margin_min, far_max = ((freeze_guard.FREEZE_MARGIN, freeze_guard.DIVERGED_DISTANCE) if freeze
                           else (loop.stabilizer.singular_margin, math.inf))
    constants = (config.dt, round(config.dt * 1e9), config.dt / config.substeps,
                 config.substeps, sampled.effort_limit,
                 np.array(plant.effort_limit_list or [math.inf] * p), sampled.anti_windup,
                 margin_min, far_max, freeze)
    held = np.zeros((CHUNK, b, q))  # the disturbance of each period of a chunk (or none)
    chunk = module.ready("chunk", (0, 1, steps, *state.values(), *coefficients, held, every,
                                   *rec.values(), *constants))
    for k0 in range(0, steps + 1, CHUNK):
        k1 = min(k0 + CHUNK, steps + 1)
        d = held[:k1 - k0]
        if loop.disturbance is not None:
            for k in range(k0, min(k1, steps)):  # sample `steps` advances nothing
                d[k - k0] = loop.disturbance.value(k)
        chunk(k0, k1, steps, *state.values(), *coefficients, d, every, *rec.values(),
              *constants)
        if not freeze and state["CAUSE"].any():
            _raise_first_failure(state["FAILED"], state["CAUSE"])
    t = np.arange(n_rec) * every * config.dt
    return SimResult(
        t=t, x=rec["R_X"], v=rec["R_V"], v_d=rec["R_VD"], vdot_d=rec["R_AD"],
        rho=rec["R_RHO"], z=rec["R_Z"], force=rec["R_F"], effort=rec["R_T"],
        adaptive_norms=rec["R_NORMS"], saturated=rec["R_SAT"], x_final=state["X"],
        v_final=state["V"], force_peak=state["F_PEAK"], effort_peak=state["T_PEAK"],
        effort_rms=effort_rms(state["T_SQ"], state["COUNT"]), failed_at=state["FAILED"],
        config=config)


def _raise_first_failure(failed: np.ndarray, cause: np.ndarray) -> None:
    """``on_singular="raise"``: the error of the first start that stopped."""
    i = int(np.argmin(np.where(cause > 0, failed, math.inf)))
    error, what = _CAUSES[int(cause[i])]
    raise error(f"start {i} {what} at t={failed[i]:.6g} s (engine='compiled')")
