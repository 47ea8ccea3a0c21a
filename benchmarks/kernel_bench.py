"""Generated Python against compiled (numba) kernels from the same source: the measurement
behind issue #12's choice of how a formula serves one state and batches.

The laws' single-state functions in ``_generated_laws.py`` (``*_full_scalar``: plain
``math`` on floats) are the source; numba compiles that very function (``njit``), so
both columns compute the same operations. Per law:

- one state: the Python function, and the compiled one called from Python (what the
  stabilizer node's 500 Hz path would call); then ``KinematicStabilizer.compute`` with
  either (the law is only a part of a call);
- a batch: the generated numpy function against a compiled loop of the scalar function;
- start-up: numba's import, the first call (compilation) without a cache, and in a
  fresh process with numba's on-disk cache warm (``cache=True``): what every node start
  would pay;
- agreement: the largest difference of the two over the batch;
- elementary functions on a batch: numpy's ufuncs against a compiled loop of ``math``
  (what a compiled plant stage would call);
- the plant's batched step: ``plant.step`` (numpy) against one compiled loop over the
  batch built from the plant's own one-state source (the model's ``rates``, written for
  ``math`` and numpy alike, and the integrator's unrolled RK4, specialized by
  :class:`nh_compiled.specializer.Specializer`: :func:`compiled_plant_step`), for the
  four systems, serial and as a ``prange`` loop over the batch's independent starts
  (numba's threads, one per CPU): what the second core adds once the per-call overhead
  is compiled away.

The whole batched closed loop compiled is an engine of the experiments
(``simulate_batch(engine="compiled")``); the perf bench times it (``results/perf.md``).
Nothing is asserted; ``./nh bench --only kernels`` writes ``results/kernels.md``.
numba is an optional extra (requirements-bench.lock): the nodes import it only with
``core: compiled`` (their one-state paths compiled, timed per call in ``results/perf.md``).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
from law_bench import _alternating
from nh_compiled.specializer import Specializer
from nh_experiments.report import num, table
from nh_kinematic_stabilizer.laws import make_law
from nh_kinematic_stabilizer.stabilizer import KinematicStabilizer
from nh_plant.dynamics import SYSTEM_NAMES, Plant, make_plant
from nh_plant.integrator import unrolled_rk4_source
from perf_bench import batch_step_inputs

from nh_experiments import protocol
from nh_kinematic_stabilizer import _generated_laws
from nh_kinematics import make_system

#: law -> (a chained state, a system whose stabilizer uses the law)
LAWS = {
    "rho_exponential": ([0.3, -0.2, 0.5], "two_wheel"),
    "rho_exponential_4": ([0.3, -0.2, 0.5, 0.1], "car"),
}
_STATES = {"two_wheel": ([0.5, -0.3, 0.4], [0.3, -0.2]),
           "car": ([0.5, -0.3, 0.4, 0.2], [0.3, -0.2])}

# Run in a fresh process: numba's import, then compiling (or loading from the cache)
# and calling one generated law once; prints the two times as JSON.
_START_UP = """
import json, sys, time
t0 = time.perf_counter()
import numba
t1 = time.perf_counter()
from nh_kinematic_stabilizer import _generated_laws
fn = numba.njit(cache=True)(getattr(_generated_laws, sys.argv[1] + "_full_scalar"))
fn(*json.loads(sys.argv[2]))
t2 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "first_call_s": t2 - t1}))
"""


def _start_up(name: str, args: list[float]) -> dict[str, float]:
    """Import and first-call times in fresh processes: cold cache, then warm."""
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="nh-numba-cache-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for label in ("cold", "warm"):
            proc = subprocess.run([sys.executable, "-c", _START_UP, name, json.dumps(args)],
                                  env=env, capture_output=True, text=True, timeout=600)
            if proc.returncode != 0:
                raise RuntimeError(f"numba start-up run failed:\n{proc.stderr[-2000:]}")
            got = json.loads(proc.stdout.strip().splitlines()[-1])
            out["import_s"] = got["import_s"]
            out[f"first_call_{label}_s"] = got["first_call_s"]
    return out


def _compiled_batch(numba: Any, scalar: Callable[..., tuple[float, ...]], d: int,
                    n_params: int) -> Callable[..., None]:
    """A compiled loop of the compiled ``scalar`` over a batch (``Z`` columns are states):
    written out per arity, since numba cannot star-unpack an array."""
    zs = ", ".join(f"Z[{k}, i]" for k in range(d))
    ps = ", ".join(f"params[{k}]" for k in range(n_params))
    src = (f"def run(t, Z, params, out):\n"
           f"    for i in range(t.size):\n"
           f"        r = scalar(t[i], {zs}{', ' + ps if ps else ''})\n"
           f"        for j in range(len(r)):\n"
           f"            out[j, i] = r[j]\n")
    namespace: dict[str, Any] = {"scalar": scalar}
    exec(compile(src, f"<compiled batch {d}+{n_params}>", "exec"), namespace)
    return numba.njit(namespace["run"])


def elementary_functions(numba: Any, batch: int, repeats: int, rounds: int
                         ) -> dict[str, dict[str, float]]:
    """Microseconds for ``batch`` elements: numpy's ufunc against a compiled loop of
    ``math`` (the plants' RK4 stages are mostly tan, sin, cos and products)."""
    x = np.random.default_rng(1).uniform(-1.0, 1.0, batch)
    out = np.empty_like(x)
    loops: dict[str, Any] = {}
    for name in ("tan", "sin", "cos", "sqrt"):
        src = (f"def loop(x, out):\n    for i in range(x.size):\n"
               f"        out[i] = math.{name}(abs(x[i]) if {name!r} == 'sqrt' else x[i])\n")
        namespace: dict[str, Any] = {"math": math}
        exec(compile(src, f"<loop {name}>", "exec"), namespace)
        loops[name] = numba.njit(namespace["loop"])
        loops[name](x, out)
    ax = np.abs(x)
    res: dict[str, dict[str, float]] = {}
    for name, loop in loops.items():
        arg = ax if name == "sqrt" else x
        r = _alternating([partial(getattr(np, name), arg, out=out), partial(loop, x, out)],
                         repeats, rounds)
        res[name] = {"numpy_us": r[0], "compiled_loop_us": r[1]}
    return res


def compiled_plant_step(numba: Any, system: str, parallel: bool = False
                        ) -> tuple[Callable[..., Any], Plant]:
    """The plant's batched step (RK4 x substeps, efforts and disturbance held) as one
    compiled loop over the batch, built from the plant's own one-state code: the
    integrator's unrolled RK4 with the model's ``rates`` (and what it calls), specialized
    by :class:`~nh_compiled.specializer.Specializer`. Returns ``(step(x, v, T, d, h, substeps),
    plant)``: ``step`` takes and returns what ``plant.step`` does (no clipping or
    validation: the comparison is the arithmetic). ``parallel``: the loop over the batch
    as numba's ``prange`` (one thread per CPU)."""
    plant = make_plant(system)
    model = plant.model
    ns, nc = len(model.active) + plant.r, len(model.cyclic)
    spec = Specializer()
    rk4 = spec.source(unrolled_rk4_source(ns, nc), {0: model.rates})
    n_args = len(model.prepare([0.0] * plant.p, [0.0] * plant.q))
    cols = lambda name, lo, hi: ", ".join(f"{name}[{k}, i]" for k in range(lo, hi))  # noqa: E731
    loop = (f"def run(Y, A, h, substeps, out):\n"
            f"    for i in {'prange' if parallel else 'range'}(Y.shape[1]):\n"
            f"        r = {rk4}(({cols('Y', 0, ns)},), ({cols('Y', ns, ns + nc)},), "
            f"({cols('A', 0, n_args)},), h, substeps)\n"
            + "".join(f"        out[{j}, i] = r[{j}]\n" for j in range(ns + nc)))
    spec.define(loop, parallel=parallel)
    run = spec.build(f"compiled {system} batch step").module.run
    na, perm = len(model.active), model.config_perm
    rows = [*model.active, *(None for _ in range(plant.r)), *model.cyclic]

    def step(x: np.ndarray, v: np.ndarray, T: np.ndarray, d: np.ndarray, h: float,
             substeps: int) -> tuple[np.ndarray, np.ndarray]:
        Y = np.empty((ns + nc, x.shape[0]))
        for k, i in enumerate(rows):
            Y[k] = x[:, i] if i is not None else v[:, k - na]
        A = np.stack(np.broadcast_arrays(*model.prepare([T[:, j] for j in range(plant.p)],
                                                        [d[:, j] for j in range(plant.q)])))
        out = np.empty_like(Y)
        run(Y, A, h, substeps, out)
        xn = np.stack([out[j] if j < na else out[j + plant.r] for j in perm], axis=-1)
        return xn, out[na:na + plant.r].T

    return step, plant


def plant_batch_states(system: str, batch: int) -> tuple[np.ndarray, ...]:
    """(x, v, T, d): a batched step's states and efforts (:func:`perf_bench.batch_step_inputs`)
    and a disturbance, so both columns also run the disturbance terms."""
    loop, x, v, _, _, T = batch_step_inputs(system, batch)
    d = 0.1 * np.random.default_rng(2).standard_normal((batch, loop.plant.q))
    return x, v, T, d


def plant_comparison(numba: Any, batch: int, repeats: int, rounds: int
                     ) -> dict[str, dict[str, float]]:
    """Per system: ``plant.step`` on a batch (numpy) against the compiled loop of the same
    one-state source (:func:`compiled_plant_step`), microseconds per step, and agreement."""
    res: dict[str, dict[str, float]] = {}
    h_dt, sub = protocol.DT, protocol.SUBSTEPS
    for system in SYSTEM_NAMES:
        x, v, T, d = plant_batch_states(system, batch)
        t0 = time.perf_counter()  # building and compiling (numba compiles at the first call)
        step, plant = compiled_plant_step(numba, system)
        xc, vc = step(x, v, T, d, h_dt / sub, sub)
        compile_s = time.perf_counter() - t0
        parallel, _ = compiled_plant_step(numba, system, parallel=True)
        xp_, vp_ = parallel(x, v, T, d, h_dt / sub, sub)
        xr, vr = plant.step(x, v, T, dt=h_dt, substeps=sub, disturbance=d)
        r = _alternating([partial(plant.step, x, v, T, dt=h_dt, substeps=sub, disturbance=d),
                          partial(step, x, v, T, d, h_dt / sub, sub),
                          partial(parallel, x, v, T, d, h_dt / sub, sub)], repeats, rounds)
        res[system] = {"numpy_us": r[0], "compiled_us": r[1], "parallel_us": r[2],
                       "threads": numba.get_num_threads(), "compile_s": compile_s,
                       "max_abs_difference": float(max(np.max(np.abs(a - b)) for a, b in (
                           (xc, xr), (vc, vr), (xp_, xr), (vp_, vr))))}
    return res


def kernel_comparison(quick: bool = False, batch: int = 1000) -> dict[str, Any]:
    """The figures of the module docstring, per law (``{"numba": None}`` without numba)."""
    try:
        import numba
    except ImportError:
        return {"numba": None}
    repeats, rounds = (300, 1) if quick else (5000, 3)
    b_repeats = 20 if quick else 200
    rng = np.random.default_rng(0)
    laws: dict[str, Any] = {}
    for name, (z0, system) in LAWS.items():
        law = make_law(name)
        params = law._gen_params()
        py = getattr(_generated_laws, f"{name}_full_scalar")
        vec = getattr(_generated_laws, f"{name}_full_numpy")
        args = [1.3, *z0, *params]
        t0 = time.perf_counter()
        jit = numba.njit(py)
        jit(*args)
        compile_s = time.perf_counter() - t0
        run = _compiled_batch(numba, jit, len(z0), len(params))
        t = rng.uniform(0.0, 10.0, batch)
        Z = np.asarray(z0)[:, None] + 0.1 * rng.standard_normal((len(z0), batch))
        out = np.empty((len(py(*args)), batch))
        ptuple = np.asarray(params, dtype=float)
        run(t, Z, ptuple, out)
        ref = np.stack(np.broadcast_arrays(*vec(t, *Z, *params)))
        # the stabilizer's call with the law's function replaced by the compiled one
        stab_py = KinematicStabilizer(make_system(system))
        stab_jit = KinematicStabilizer(make_system(system))
        stab_jit.law._g_full_scalar = jit
        x, v = (np.array(a) for a in _STATES[system])
        one = _alternating([partial(py, *args), partial(jit, *args),
                            partial(stab_py.compute, 1.3, x, v),
                            partial(stab_jit.compute, 1.3, x, v)], repeats, rounds)
        many = _alternating([partial(vec, t, *Z, *params),
                             partial(run, t, Z, ptuple, out)], b_repeats, rounds)
        laws[name] = {
            "system": system, "python_us": one[0], "numba_us": one[1],
            "compute_python_us": one[2], "compute_numba_us": one[3],
            "batch": batch, "numpy_batch_us": many[0], "numba_batch_us": many[1],
            "max_abs_difference": float(np.max(np.abs(out - ref))),
            "compile_in_process_s": compile_s,
            **_start_up(name, args),
        }
    funcs = elementary_functions(numba, batch, b_repeats * 10, rounds)
    plants = plant_comparison(numba, batch, b_repeats, rounds)
    return {"numba": numba.__version__, "laws": laws, "elementary": funcs, "plants": plants}


def report(r: dict[str, Any]) -> str:
    if r["numba"] is None:
        return ("numba is not installed here (it is in requirements.lock): no comparison.\n"
                "| law |\n|---|\n")
    rows_call, rows_start = [], []
    for name, f in r["laws"].items():
        rows_call.append([
            f"{name} ({f['system']})", num(f["python_us"]), num(f["numba_us"]),
            num(f["compute_python_us"]), num(f["compute_numba_us"]),
            num(f["numpy_batch_us"]), num(f["numba_batch_us"]), num(f["max_abs_difference"])])
        rows_start.append([
            name, num(f["import_s"] * 1e3), num(f["first_call_cold_s"] * 1e3),
            num(f["first_call_warm_s"] * 1e3), num(f["compile_in_process_s"] * 1e3)])
    b = next(iter(r["laws"].values()))["batch"]
    rows_plant = [[name, num(f["numpy_us"]), num(f["compiled_us"]),
                   num(f["numpy_us"] / f["compiled_us"]), num(b / f["compiled_us"] * 1e6),
                   num(f["parallel_us"]), num(b / f["parallel_us"] * 1e6),
                   num(f["max_abs_difference"]), num(f["compile_s"] * 1e3)]
                  for name, f in r.get("plants", {}).items()]
    threads = next((f["threads"] for f in r.get("plants", {}).values()), 1)
    rows_fn = [[name, num(f["numpy_us"]), num(f["compiled_loop_us"]),
                num(f["compiled_loop_us"] / f["numpy_us"])]
               for name, f in r["elementary"].items()]
    return "\n".join([
        f"numba {r['numba']} compiling the generated single-state law (`*_full_scalar`, the "
        "same source as the Python column), microseconds per call (best of interleaved "
        "medians):", "",
        table(["law (system)", "one state: Python", "numba (called from Python)",
               "stabilizer.compute: Python law", "numba law", f"batch {b}: generated numpy",
               "compiled loop", "max abs difference"], rows_call), "",
        "Start-up, milliseconds (fresh processes; the cache is numba's on-disk cache):", "",
        table(["law", "import numba", "first call, cold cache", "first call, warm cache",
               "compile in this process"], rows_start), "",
        f"Elementary functions on {b} elements, microseconds (numpy's ufuncs are vectorized; "
        "the compiled loop calls libm per element, as a compiled RK4 stage would):", "",
        table(["function", "numpy", "compiled loop", "ratio"], rows_fn), "",
        f"The plant's batched step at batch {b} (RK4 x {protocol.SUBSTEPS}, efforts and a "
        "disturbance held, states from a closed-loop run), microseconds per step: "
        "`plant.step` (numpy, with its validation) against one compiled loop built from the "
        "plant's own one-state source (the model's `rates`, `half_angle_sincos`, the "
        "integrator's unrolled RK4; packing and unpacking included, no validation). "
        "`plant alone allows` is what the compiled step leaves for a closed loop whose "
        "other parts cost nothing; `parallel` is the same loop as numba's `prange` on "
        f"{threads} threads (the starts are independent; results bit-identical):", "",
        table(["system", "plant.step (numpy)", "compiled loop", "ratio",
               "plant alone allows (system-steps/s)", f"parallel, {threads} threads",
               "parallel allows (system-steps/s)", "max abs difference",
               "compile (ms)"], rows_plant), ""])


def _section(ctx: Any) -> Any:
    from sections import SectionOutput

    r = kernel_comparison(quick=ctx.quick)
    return SectionOutput(report(r), r)


def bench_sections() -> list[tuple[str, str, object]]:
    """(name, title, run) of this module's section (benchmarks/bench.py registers it)."""
    return [("kernels", "Generated Python against compiled (numba) kernels", _section)]


if __name__ == "__main__":
    print(report(kernel_comparison(quick="--quick" in sys.argv)))
