"""Core performance figures (measurements for the report, not timed tests).

* per-call compute time of ``stabilizer.compute``, ``tracker.update``
  (law (12), single state) and ``plant.step`` (RK4 x4 over 2 ms, single
  state): median and 99th percentile of ``perf_counter_ns`` around each call,
  along a recorded closed-loop trajectory (so the inputs are realistic);
* in-process closed loop (``simulate``, one start): steps per second;
* batched closed loop (``simulate_batch``): system-steps per second (batch
  size x steps / time) at batch 1, 10, 100, 1000, wall-clock and CPU time,
  and the per-block split of a batched step;
* the batched closed loop by engine at batch 1000: numpy against the compiled engine
  (``ClosedLoopConfig(engine="compiled")``, numba) on one thread and on all of numba's
  threads, its start-up in a new process (compiling; loading from the disk cache) and
  the agreement of the final states (issue #12's batch target);
* peak memory: ``tracemalloc`` peak of a batch-1000 run and the process's
  peak resident set size (``nh_node_tools.process_stats.peak_rss_mb``).

The machine is shared: wall-clock figures depend on its load (recorded in
the machine info), and on this VM CPU time is slowed by the load as much as
wall time, so throughputs are the best of 3 repeats (the least disturbed).
"""

from __future__ import annotations

import gc
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any
from unittest import mock

import numpy as np
import targets
from nh_adaptive_tracker.sampled import SampledTracker
from nh_adaptive_tracker.tracker import AdaptiveTracker
from nh_experiments.batch import simulate_batch
from nh_experiments.closed_loop import ClosedLoop, ClosedLoopConfig, simulate
from nh_experiments.report import num, table
from nh_experiments.runs import base_config
from nh_experiments.starts import sample_starts
from nh_kinematic_stabilizer.compiled_core import CompiledStabilizer
from nh_kinematic_stabilizer.sampled import SampledStabilizer
from nh_node_tools.process_stats import peak_rss_mb
from nh_plant.compiled_core import CompiledPlant

from nh_compiled import module_cache
from nh_experiments import protocol

SYSTEMS = ("two_wheel", "car", "hopping", "space")
BATCH_SIZES = (1, 10, 100, 1000)


def _percentiles(ns: list[int]) -> dict[str, float]:
    a = np.asarray(ns, dtype=float) / 1e3
    return {"median_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99)),
            "n": int(a.size)}


def _time_calls(fn: Callable[[int], object], n: int) -> dict[str, float]:
    # warm-up over part of the trajectory: the first block timed in a process otherwise
    # pays for cold caches and lazily built code (seen: +30 % on the first system)
    for i in range(min(n, 300)):
        fn(i)
    samples = []
    for i in range(n):
        t0 = time.perf_counter_ns()
        fn(i)
        samples.append(time.perf_counter_ns() - t0)
    return _percentiles(samples)


def yardstick(_: int) -> int:
    """A fixed pure-Python workload (no project code) timed beside the blocks in every
    pass: the machine's speed in the same seconds. This VM's speed varies from one
    second to the next (by 60 % on a bad day); a pass whose yardstick reads high ran
    on a slow machine, whatever the code."""
    return sum(range(200))


def reference_config(system: str, n: int) -> ClosedLoopConfig:
    """``n`` steps of the closed loop from the system's first seeded start with the
    reference gains, every sample recorded."""
    x0 = sample_starts(system, 1)[0]
    return base_config(system, n * protocol.DT, x0=x0, gains=protocol.REFERENCE_GAINS,
                       record_every=1)


def reference_trajectory(system: str, n: int) -> tuple[Any, ClosedLoop]:
    """:func:`reference_config`'s trajectory and the loop's blocks: what the per-call
    figures are timed along."""
    cfg = reference_config(system, n)
    return simulate(cfg), ClosedLoop(cfg)


#: the compiled cores (``core: compiled``) of this process, by system: built once (numba
#: compiles each in 1-6 s), timed in every pass
_COMPILED_CORES: dict[str, tuple[CompiledStabilizer, CompiledPlant]] = {}


def compiled_cores(system: str, loop: ClosedLoop
                   ) -> tuple[CompiledStabilizer, CompiledPlant] | None:
    """The stabilizer's and the plant's compiled cores for ``loop``'s blocks (in memory,
    built once per process); None without numba."""
    if not module_cache.numba_installed():
        return None
    if system not in _COMPILED_CORES:
        _COMPILED_CORES[system] = (CompiledStabilizer(loop.stabilizer, cache=None),
                                   CompiledPlant(loop.plant, cache=None))
    return _COMPILED_CORES[system]


def per_call_times(system: str, n: int, with_compiled: bool = True
                   ) -> dict[str, dict[str, float]]:
    """Median / p99 per call of the three blocks along a reference-gain trajectory (and
    of the compiled cores, with numba and ``with_compiled``)."""
    traj, loop = reference_trajectory(system, n)
    stab, plant = loop.stabilizer, loop.plant
    cores = compiled_cores(system, loop) if with_compiled else None
    trk = AdaptiveTracker(loop.system.r, protocol.REFERENCE_GAINS, protocol.DT)
    # the nodes' per-sample classes around the same cores (what a node calls per message)
    sampled_stab = SampledStabilizer(stab)
    sampled_trk = SampledTracker(loop.system, AdaptiveTracker(loop.system.r,
                                 protocol.REFERENCE_GAINS, protocol.DT), math.inf)
    dt_ns = int(round(protocol.DT * 1e9))
    xs, vs, T = traj.x, traj.v, traj.effort
    vd, ad = traj.v_d, traj.vdot_d
    gc_was = gc.isenabled()
    gc.disable()
    try:
        out = {
            "stabilizer.compute": _time_calls(lambda i: stab.compute(i * protocol.DT, xs[i], vs[i]),
                                              n),
            "tracker.update": _time_calls(lambda i: trk.update(vs[i], vd[i], ad[i]), n),
            "plant.step": _time_calls(
                lambda i: plant.step(xs[i], vs[i], T[i], dt=protocol.DT,
                                     substeps=protocol.SUBSTEPS), n),
            "SampledStabilizer.step": _time_calls(
                lambda i: sampled_stab.step(i * dt_ns, xs[i], vs[i]), n),
            "SampledTracker.step": _time_calls(
                lambda i: sampled_trk.step(i * dt_ns, xs[i], vs[i], vd[i], ad[i]), n),
            "yardstick": _time_calls(yardstick, n),
        }
        if cores is not None:
            c_stab, c_plant = cores
            out["CompiledStabilizer.compute"] = _time_calls(
                lambda i: c_stab.compute(i * protocol.DT, xs[i], vs[i]), n)
            out["CompiledPlant.step"] = _time_calls(
                lambda i: c_plant.step(xs[i], vs[i], T[i], dt=protocol.DT,
                                       substeps=protocol.SUBSTEPS), n)
    finally:
        if gc_was:
            gc.enable()
    return out


PER_CALL_PASSES = 3


def per_call_passes(n: int, passes: int, compiled_systems: tuple[str, ...] = SYSTEMS
                    ) -> dict[str, dict[str, dict[str, float]]]:
    """:func:`per_call_times` for every system, ``passes`` times interleaved (system by
    system, pass after pass); each block's median and p99 are the medians over the
    passes (one pass alone depended on which system ran first and on the machine's
    minute), ``passes_median_us`` lists the per-pass medians. The compiled cores are
    timed for ``compiled_systems`` (with numba)."""
    runs: dict[str, list[dict[str, dict[str, float]]]] = {s: [] for s in SYSTEMS}
    for _ in range(passes):
        for system in SYSTEMS:
            runs[system].append(per_call_times(system, n, system in compiled_systems))
    out: dict[str, dict[str, dict[str, float]]] = {}
    for system, results in runs.items():
        out[system] = {}
        for block in results[0]:
            medians = [r[block]["median_us"] for r in results]
            out[system][block] = {
                "median_us": float(np.median(medians)),
                "p99_us": float(np.median([r[block]["p99_us"] for r in results])),
                "n": results[0][block]["n"], "passes_median_us": medians}
    return out


def _best_of(fn: Callable[[], object], repeats: int) -> tuple[float, float]:
    """(wall, cpu) seconds of the fastest of ``repeats`` runs of ``fn`` (least disturbed)."""
    best = (math.inf, math.inf)
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        if wall < best[0]:
            best = (wall, cpu)
    return best


def closed_loop_rate(system: str, steps: int, repeats: int = 3) -> dict[str, float]:
    """Steps per second of ``simulate`` (one start, reference gains), best of ``repeats``."""
    x0 = sample_starts(system, 1)[0]
    cfg = base_config(system, steps * protocol.DT, x0=x0, gains=protocol.REFERENCE_GAINS,
                      record_every=1)
    wall, cpu = _best_of(lambda: simulate(cfg), repeats)
    return {"steps": steps, "repeats": repeats, "steps_per_s_wall": steps / wall,
            "steps_per_s_cpu": steps / cpu, "us_per_step_wall": wall / steps * 1e6}


def batch_starts(system: str, batch: int) -> np.ndarray:
    """The benches' batch of ``batch`` starts: the first 20 seeded starts, repeated."""
    base = sample_starts(system, min(batch, 20))
    return np.resize(base, (batch, base.shape[1]))


def batch_config(system: str, steps: int) -> ClosedLoopConfig:
    """A reference-gain batch run of ``steps`` samples recording only its ends."""
    return base_config(system, steps * protocol.DT, gains=protocol.REFERENCE_GAINS,
                       record_every=steps)


def batch_rate(system: str, batch: int, steps: int, repeats: int = 3) -> dict[str, float]:
    """System-steps per second of ``simulate_batch`` at one batch size, best of ``repeats``."""
    starts, cfg = batch_starts(system, batch), batch_config(system, steps)
    wall, cpu = _best_of(lambda: simulate_batch(cfg, starts), repeats)
    return {"batch": batch, "steps": steps, "repeats": repeats,
            "system_steps_per_s_wall": batch * steps / wall,
            "system_steps_per_s_cpu": batch * steps / cpu,
            "us_per_step_wall": wall / steps * 1e6}


#: a new process's first compiled call (import excluded), printed as JSON
_STARTUP_SNIPPET = """
import json, sys, time
from dataclasses import replace
from nh_experiments import compiled
from nh_experiments.batch import simulate_batch
from perf_bench import batch_config, batch_starts
system = sys.argv[1]
cfg = replace(batch_config(system, 1), engine="compiled")
starts = batch_starts(system, 2)
t0 = time.perf_counter()
simulate_batch(cfg, starts)
print(json.dumps({"first_call_s": time.perf_counter() - t0,
                  "from_cache": compiled.compiled_sample_loop(cfg).loaded_from_cache}))
"""


def _new_process(snippet: str, args: list[str], cache: str, what: str) -> dict[str, Any]:
    """The JSON line ``snippet`` prints, run as a new process with ``cache`` as the disk
    cache of compiled code and the benchmarks importable."""
    env = {**os.environ, module_cache.CACHE_ENV: cache,
           "PYTHONPATH": os.pathsep.join([str(Path(__file__).parent),
                                          os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run([sys.executable, "-c", snippet, *args], capture_output=True,
                          text=True, timeout=900, env=env)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode or not lines:
        raise RuntimeError(f"{what} failed ({proc.returncode}): {proc.stderr[-800:]}")
    return json.loads(lines[-1])


def compiled_startup(system: str, cache: str) -> dict[str, float]:
    """The compiled engine's start-up in new processes: the first call (build, then
    compile) with ``cache``, an empty directory, as the disk cache, then in a second
    process the first call that loads the machine code the first left
    (``module_cache.cache_dir``)."""
    out: dict[str, float] = {}
    for name, expect_cached in (("compile_s", False), ("load_s", True)):
        got = _new_process(_STARTUP_SNIPPET, [system], cache,
                           f"compiled start-up of {system}")
        if got["from_cache"] is not expect_cached:
            raise RuntimeError(f"compiled start-up of {system}: expected "
                               f"from_cache={expect_cached}, got {got}")
        out[name] = got["first_call_s"]
    return out


#: a new process building the nodes' compiled cores of every system, printed as JSON
_CORE_STARTUP_SNIPPET = """
import json, sys, time
t0 = time.perf_counter()
import numba
import_s = time.perf_counter() - t0
from nh_experiments.closed_loop import ClosedLoop
from nh_kinematic_stabilizer.compiled_core import CompiledStabilizer
from nh_plant.compiled_core import CompiledPlant
from perf_bench import reference_config
out = {"numba_import_s": import_s}
for system in sys.argv[1:]:
    loop = ClosedLoop(reference_config(system, 10))
    stab, plant = CompiledStabilizer(loop.stabilizer), CompiledPlant(loop.plant)
    out[system] = {"stabilizer_s": stab.build_s, "plant_s": plant.build_s,
                   "from_cache": [stab.loaded_from_cache, plant.loaded_from_cache]}
print(json.dumps(out))
"""


def core_startup(systems: tuple[str, ...] = SYSTEMS) -> dict[str, Any] | None:
    """What ``core: compiled`` adds to a node's start-up, in new processes: numba's
    import, then building each of ``systems``' compiled stabilizer and plant with an empty disk
    cache (compiling), then again in a second process (loading what the first left).
    None without numba."""
    if not module_cache.numba_installed():
        return None
    out: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="nh-cores-") as cache:
        for name, expect_cached in (("compile", False), ("load", True)):
            got = _new_process(_CORE_STARTUP_SNIPPET, list(systems), cache,
                               "compiled cores' start-up")
            for system in systems:
                if got[system]["from_cache"] != [expect_cached] * 2:
                    raise RuntimeError(f"compiled cores of {system}: expected from_cache="
                                       f"{expect_cached}, got {got[system]}")
            out[name] = got
    return out


def engine_comparison(system: str, batch: int, steps: int, rounds: int = 3
                      ) -> dict[str, float] | None:
    """System-steps/s of ``simulate_batch`` on the numpy engine against the compiled one
    on one thread and on all of numba's, best of ``rounds`` interleaved; the compiled
    engine's start-up in a new process (:func:`compiled_startup`: compiling, and loading
    from the disk cache) and the largest difference of the final states. None without
    numba."""
    if not module_cache.numba_installed():
        return None
    import numba

    starts, cfg = batch_starts(system, batch), batch_config(system, steps)
    compiled_cfg = replace(cfg, engine="compiled")
    with tempfile.TemporaryDirectory(prefix="nh-compiled-") as tmp:
        startup = compiled_startup(system, tmp)
        # this process loads what the start-up compiled rather than compiling it again
        with mock.patch.dict(os.environ, {module_cache.CACHE_ENV: tmp}):
            fast = simulate_batch(compiled_cfg, starts)
    ref = simulate_batch(cfg, starts)
    threads = numba.get_num_threads()

    def one_thread() -> None:
        numba.set_num_threads(1)
        try:
            simulate_batch(compiled_cfg, starts)
        finally:
            numba.set_num_threads(threads)

    runs = {"numpy": lambda: simulate_batch(cfg, starts), "compiled_1_thread": one_thread,
            "compiled": lambda: simulate_batch(compiled_cfg, starts)}
    best = dict.fromkeys(runs, math.inf)
    for _ in range(rounds):
        for name, fn in runs.items():
            best[name] = min(best[name], _best_of(fn, 1)[0])
    return {**{name: batch * steps / wall for name, wall in best.items()},
            "threads": threads, "batch": batch, "steps": steps, **startup,
            "max_abs_difference": float(max(np.max(np.abs(fast.x_final - ref.x_final)),
                                            np.max(np.abs(fast.v_final - ref.v_final))))}


def batch_step_inputs(system: str, batch: int) -> tuple[ClosedLoop, Any, Any, Any, Any, Any]:
    """``(loop, x, v, stabilizer output, F, T)``: one batched step's inputs, on states from
    a short reference-gain batch run (t = 0.5 s) of ``batch`` starts."""
    starts = batch_starts(system, batch)
    cfg = base_config(system, 0.5, gains=protocol.REFERENCE_GAINS, record_every=1)
    res = simulate_batch(cfg, starts)
    loop = ClosedLoop(cfg, batch_shape=(batch,))
    x, v = res.x[-1], res.v[-1]
    out = loop.stabilizer.compute(0.5, x, v)
    F = loop.tracker.update(v, out.v_d, out.vdot_d)
    return loop, x, v, out, F, loop.system.efforts_from_force(x, F)


def batch_block_times(system: str, batch: int, n: int) -> dict[str, dict[str, float]]:
    """Where a batched step's time goes: median / p99 per call of each block at ``batch``.

    stabilizer.compute, the batch tracker's update, efforts_from_force and
    plant.step on :func:`batch_step_inputs`.
    """
    loop, x, v, out, F, T = batch_step_inputs(system, batch)
    return {
        "stabilizer.compute": _time_calls(lambda i: loop.stabilizer.compute(0.5, x, v), n),
        "tracker.update (batch)": _time_calls(
            lambda i: loop.tracker.update(v, out.v_d, out.vdot_d), n),
        "efforts_from_force": _time_calls(lambda i: loop.system.efforts_from_force(x, F), n),
        "plant.step": _time_calls(lambda i: loop.plant.step(x, v, T, dt=protocol.DT,
                                                            substeps=protocol.SUBSTEPS), n),
    }


def peak_memory(system: str, batch: int, steps: int) -> dict[str, float]:
    """tracemalloc peak (MiB) of a batch run and the process's peak RSS (MiB) so far."""
    starts = batch_starts(system, batch)
    cfg = base_config(system, steps * protocol.DT, gains=protocol.REFERENCE_GAINS,
                      record_every=1)
    tracemalloc.start()
    try:
        simulate_batch(cfg, starts)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return {"batch": batch, "steps": steps, "recorded_every_step": True,
            "tracemalloc_peak_mib": peak / 2**20, "process_peak_rss_mib": peak_rss_mb()}


__all__ = ["BATCH_SIZES", "SYSTEMS", "batch_block_times", "batch_config", "batch_rate",
           "batch_starts", "closed_loop_rate", "engine_comparison",
           "peak_memory", "per_call_passes", "per_call_times"]


MESSAGE_PATH = Path(__file__).with_name("message_path.py")
PATH_PARTS = ("encode", "write", "decode", "callback")


def message_path_runs(t_final: float, repeats: int) -> list[dict[str, Any]]:
    """``repeats`` composed lockstep runs of benchmarks/message_path.py (each its own
    process): per node and step, encode / write / decode / callback, and the executor."""
    runs = []
    for i in range(repeats):
        cmd = [sys.executable, str(MESSAGE_PATH), "--t-final", str(t_final),
               "--domain-id", str(180 + (os.getpid() + i) % 15)]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
        if proc.returncode or not lines:
            raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}): "
                               f"{proc.stderr[-800:]}")
        runs.append(json.loads(lines[-1]))
    return runs


def _spread(values: list[float]) -> str:
    """``min / median / max`` of repeated runs (graph_bench.spread, formatted)."""
    from graph_bench import spread  # imported here: the graph bench pulls in nh_bringup

    s = spread(values)
    return f"{num(s['min'])} / {num(s['median'])} / {num(s['max'])}"


def message_path_rows(runs: list[dict[str, Any]]) -> list[list[str]]:
    """One row per node: min / median / max over the runs of each part (us per step)."""
    rows = []
    n_nodes = len(runs[0]["us_per_step"])
    for node in runs[0]["us_per_step"]:
        parts = [_spread([r["us_per_step"][node].get(k, 0.0) for r in runs]) for k in PATH_PARTS]
        executor = _spread([r["executor_us_per_step"] / n_nodes for r in runs])
        rows.append([node, *parts, executor])
    return rows


def _yardstick_range(calls: dict[str, dict[str, dict[str, Any]]]) -> str:
    """Lowest and highest per-pass yardstick median over the systems and passes."""
    passes = [m for blocks in calls.values() for m in blocks["yardstick"]["passes_median_us"]]
    return f"{num(min(passes))}-{num(max(passes))}"


#: the per-call table's columns: data["calls"] keys (and the compiled cores', with numba)
CALL_COLUMNS = ("stabilizer.compute", "tracker.update", "plant.step",
                "SampledStabilizer.step", "SampledTracker.step")
COMPILED_CALL_COLUMNS = targets.COMPILED_PER_CALL


def _call_header(key: str) -> str:
    name = {"plant.step": "plant.step, RK4 x4"}.get(key, key)
    target = targets.PER_CALL.get(key)
    return f"{name} ({target.text})" if target else name


def core_startup_lines(startup: dict[str, Any] | None) -> list[str]:
    """The compiled cores' start-up (:func:`core_startup`) as a caption and a table."""
    if startup is None:
        return ["Compiled cores (`core: compiled`): numba is not installed here (an optional "
                "extra, requirements-bench.lock): not timed.", ""]
    rows = [[system, num(startup["compile"][system]["stabilizer_s"]),
             num(startup["load"][system]["stabilizer_s"]),
             num(startup["compile"][system]["plant_s"]),
             num(startup["load"][system]["plant_s"])]
            for system in SYSTEMS if system in startup["compile"]]
    return ["The compiled cores (`core: compiled`: `CompiledStabilizer`, `CompiledPlant`, "
            "the columns above) at a node's start-up, seconds, in new processes: numba's "
            f"import {num(startup['compile']['numba_import_s'])} / "
            f"{num(startup['load']['numba_import_s'])} s (first / second process), then "
            "each core built with an empty disk cache (compiling) and in the second process "
            "(loading what the first left):", "",
            table(["system", "stabilizer: compile", "stabilizer: load", "plant: compile",
                   "plant: load"], rows), ""]


def _perf_section(ctx):  # noqa: ANN001 - sections.BenchContext
    """``./nh bench`` section ``perf``."""
    from sections import SectionOutput
    n_calls = 200 if ctx.quick else 3000
    steps = 20 if ctx.quick else 200
    batches = (1, 10, 100) if ctx.quick else BATCH_SIZES
    data: dict[str, Any] = {"calls": {}, "closed_loop": {}, "batch": {}, "memory": {}}
    rows_calls, rows_loop, rows_batch = [], [], []
    passes = 1 if ctx.quick else PER_CALL_PASSES
    # quick: the compiled cores of one system (numba compiles each in 1-6 s)
    compiled_systems = SYSTEMS[:1] if ctx.quick else SYSTEMS
    data["calls"] = per_call_passes(n_calls, passes, compiled_systems)
    compiled = "CompiledStabilizer.compute" in data["calls"][SYSTEMS[0]]
    columns = [*CALL_COLUMNS, *(COMPILED_CALL_COLUMNS if compiled else ()), "yardstick"]
    for system in SYSTEMS:
        calls = data["calls"][system]
        rows_calls.append([system] + [f"{num(calls[k]['median_us'])} / "
                                      f"{num(calls[k]['p99_us'])}" if k in calls else "-"
                                      for k in columns])
    data["core_startup"] = core_startup(compiled_systems)
    for system in SYSTEMS:
        loop = closed_loop_rate(system, 250 if ctx.quick else 2500)
        data["closed_loop"][system] = loop
        rows_loop.append([system, num(loop["steps_per_s_wall"]), num(loop["steps_per_s_cpu"]),
                          num(loop["us_per_step_wall"])])
        data["batch"][system] = [batch_rate(system, b, steps) for b in batches]
        rows_batch.append([system] + [f"{num(r['system_steps_per_s_wall'])} "
                                      f"({num(r['system_steps_per_s_cpu'])})"
                                      for r in data["batch"][system]])
    big = batches[-1]
    # the compiled engine at batch 1000 (quick: one system at the quick batch; each
    # system's loop compiles in 5-15 s)
    data["engines"] = {}
    for system in SYSTEMS[:1] if ctx.quick else SYSTEMS:
        data["engines"][system] = engine_comparison(system, big, steps)
    rows_engine = [[system, num(f["numpy"]), num(f["compiled_1_thread"]), num(f["compiled"]),
                    num(f["compiled"] / f["numpy"]), num(f["compile_s"]), num(f["load_s"]),
                    num(f["max_abs_difference"])]
                   for system, f in data["engines"].items() if f is not None]
    threads = next((f["threads"] for f in data["engines"].values() if f), 0)
    engine_caption = (
        f"Batched closed loop by engine at batch {big} (the same batch; target "
        f"{targets.PERF['batch_1000'].text}): the numpy engine against the compiled engine "
        "(`ClosedLoopConfig(engine=\"compiled\")`, numba: `nh_experiments/compiled.py`) "
        f"on one thread and on numba's {threads}, system-steps/s wall, best of 3 "
        "interleaved; start-up: a new process's first compiled call (batch 2, import "
        "excluded), compiling with an empty disk cache, then loading what that left "
        "(`module_cache.cache_dir`); difference: of the final states:")
    engine_table = table(["system", "numpy", "compiled, 1 thread",
                          f"compiled, {threads} threads", "compiled / numpy", "compile (s)",
                          "load from cache (s)", "max abs difference"], rows_engine)
    if not rows_engine:
        engine_caption = ("Batched closed loop by engine: numba is not installed here (an "
                          "optional extra, requirements-bench.lock): no compiled engine.")
        engine_table = ""
    rows_split = []
    data["batch_blocks"] = {}
    for system in SYSTEMS:
        split = batch_block_times(system, big, 20 if ctx.quick else 100)
        data["batch_blocks"][system] = split
        rows_split.append([system] + [f"{num(c['median_us'])} / {num(c['p99_us'])}"
                                      for c in split.values()])
    mem = peak_memory("two_wheel", 100 if ctx.quick else 1000, steps)
    data["memory"] = mem
    path_runs = message_path_runs(2.0 if ctx.quick else 20.0, 1 if ctx.quick else 3)
    data["message_path"] = path_runs
    spin = [r["spin_us_per_step"] for r in path_runs]
    md = [f"Per call, single state, microseconds `median / p99` over {n_calls} calls along a "
          f"reference-gain trajectory, the median of {passes} interleaved passes over the "
          "systems (targets of issue #12 in the header; the Sampled* "
          "columns are the nodes' per-message code around the same cores; the Compiled* "
          "columns are the stabilizer's and the plant's one-state path compiled by numba "
          "from the same code, what a node runs with `core: compiled`; the machine's "
          "floor for these figures is the `yardstick` column, a fixed pure-Python "
          "`sum(range(200))` timed in the same passes: where it reads high, the row ran on a "
          f"slower machine; its per-pass medians ranged {_yardstick_range(data['calls'])} us "
          "in this run):", "",
          table(["system", *(_call_header(k) for k in columns)], rows_calls), "",
          *core_startup_lines(data["core_startup"]),
          "In-process closed loop (`simulate`, one start, recording every sample, best of 3):",
          "",
          table(["system", "steps/s (wall)", "steps/s (CPU)", "us/step (wall)"], rows_loop), "",
          f"Batched closed loop (`simulate_batch`, numpy engine, {steps} steps, reference "
          "gains, best of 3), system-steps/s wall (CPU):",
          "", table(["system"] + [f"batch {b}" for b in batches], rows_batch), "",
          engine_caption, "", engine_table, "",
          f"Where a batched step goes at batch {big} (microseconds per call, median / p99):", "",
          table(["system", "stabilizer.compute", "tracker.update (batch)",
                 "efforts_from_force", "plant.step"], rows_split), "",
          "Per-message path of a composed lockstep step (`benchmarks/message_path.py`: the "
          "container's three nodes on the runtime's executor, timers around the codec, the "
          "DDS write, the callbacks and spin_once), microseconds per step, min / median / max "
          f"over {len(path_runs)} runs; target (issue #12) {targets.PERF['encode'].text} per "
          f"node for encode/fill and {targets.PERF['executor'].text} for executor dispatch. "
          "`callback` is the node's own code (message fills, input checks, pairing, the "
          "control law); `executor` is the executor's CPU (wait, collect, take, queueing) "
          "shared out per node:", "",
          table(["node", "encode", "write (DDS)", "decode", "callback", "executor (per node)"],
                message_path_rows(path_runs)), "",
          f"Whole step (CPU of spin_once): {_spread(spin)} us, i.e. "
          f"{_spread([1e6 / s for s in spin])} steps/s if nothing else ran.", "",
          f"Memory: tracemalloc peak {num(mem['tracemalloc_peak_mib'])} MiB for a batch of "
          f"{mem['batch']} two-wheel starts recorded every step over {steps} steps; process "
          f"peak RSS {num(mem['process_peak_rss_mib'])} MiB (whole bench so far).", ""]
    return SectionOutput("\n".join(md), data)


def bench_sections() -> list[tuple[str, str, object]]:
    """(name, title, run) of the core-performance section (benchmarks/bench.py registers it)."""
    return [("perf", "Core performance", _perf_section)]
