"""What the one-state path compiled would give per call (issue #12's per-call targets).

A probe, not shipped code: for each system it compiles, with numba, the same one-state
methods the nodes run -- the stabilizer's chart check, chained form, law rates and
Theorem 1 blend; the plant's domain check, effort clip, ``prepare`` and unrolled RK4 --
through :class:`~nh_experiments.specializer.Specializer` (as the experiments' compiled
engine does, nothing restated), wraps each in the Python a node's call would still
need (the state as floats, the output arrays: :class:`StabilizerOutput`, ``(x, v)``),
and times it against ``stabilizer.compute`` and ``plant.step`` on the same closed-loop
trajectory, interleaved. Outputs must agree (max abs difference printed); the compile
time (in memory, both functions, to their first call) is reported: a node would load
the machine code from numba's disk cache instead (~0.4 s a closed loop,
``results/perf.md``), after importing numba (~0.5 s, ``results/kernels.md``).

    ./nh python benchmarks/one_state_probe.py [--calls N] [--passes K] [--out FILE]

Needs numba (``requirements-bench.lock``).
"""

from __future__ import annotations

import argparse
import gc
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from nh_experiments.closed_loop import ClosedLoop
from nh_experiments.report import num, table
from nh_experiments.specializer import Specializer
from nh_kinematic_stabilizer.stabilizer import StabilizerOutput, one_state_output
from nh_plant.integrator import unrolled_rk4_source
from perf_bench import _time_calls, reference_trajectory, yardstick

from nh_experiments import protocol

SYSTEMS = ("two_wheel", "car", "hopping", "space")


def _names(prefix: str, count: int) -> list[str]:
    return [f"{prefix}{j}" for j in range(count)]


def compiled_stabilizer(loop: ClosedLoop) -> Callable[[float, np.ndarray, np.ndarray],
                                                      StabilizerOutput]:
    """``compute(t, x, v)`` of ``loop.stabilizer`` for one state, its arithmetic and
    checks compiled (module docstring); a state outside the chart raises ValueError."""
    stab, system = loop.stabilizer, loop.system
    spec = Specializer()
    chained = spec.function(system._chained_parts)
    chart = spec.function(system._chart_values)
    rates = spec.function(stab._one_state_rates)
    blend = spec.function(stab._blend)
    xs, vs = _names("x", system.n), _names("v", system.r)
    n_chart = len(system._chart_values(system.goal.tolist()))
    margins = " and ".join(f"cv[{j}][1] > {stab.singular_margin!r}" for j in range(n_chart))
    none = f"(0.0,) * {7 + system.chained_dim}"
    src = (f"def compute(t, {', '.join(xs + vs)}):\n"
           f"    if not math.isfinite({' + '.join(xs + vs)}):\n"
           f"        return 1, {none}\n"
           + (f"    cv = {chart}(({', '.join(xs)},))\n"
              f"    if not ({margins}):\n"
              f"        return 2, {none}\n" if n_chart else "")
           + f"    z, Tm, w, R = {chained}(({', '.join(xs)},), ({', '.join(vs)},))\n"
           f"    b = {blend}({rates}(t, z, w, {stab.eps!r}), Tm, R, {stab.eps!r})\n"
           f"    return 0, b + z\n")
    spec.define(src)
    fn = spec.build(f"one-state stabilizer of {system.name}").module.compute
    eps = stab.eps

    def compute(t: float, x: np.ndarray, v: np.ndarray) -> StabilizerOutput:
        status, flat = fn(t, *x.tolist(), *v.tolist())
        if status:
            raise ValueError("non-finite state" if status == 1 else "outside the chart")
        return one_state_output(np.array(flat), eps)  # the Python path's layout

    return compute


def compiled_plant_step(loop: ClosedLoop) -> Callable[..., tuple[np.ndarray, np.ndarray]]:
    """``step(x, v, T)`` of ``loop.plant`` for one state (dt, substeps of the protocol,
    a zero disturbance, as the compiled engine's), its checks, clip and RK4 compiled
    (module docstring)."""
    plant = loop.plant
    model = plant.model
    na, nc, r, p = len(model.active), len(model.cyclic), plant.r, plant.p
    spec = Specializer()
    rk4 = spec.source(unrolled_rk4_source(na + r, nc), {0: model.rates})
    prepare = spec.function(model.prepare)
    outside = spec.function(model.domain_error_scalar, predicate=True)
    xs, vs, ts = _names("x", plant.n), _names("v", r), _names("T", p)
    limits = plant._limit_list or [math.inf] * p
    clip = "".join(f"    {t} = min(max({t}, {-L!r}), {L!r})\n"
                   for t, L in zip(ts, limits, strict=True) if math.isfinite(L))
    active = ", ".join(xs[i] for i in model.active)
    cyclic = ", ".join(xs[i] for i in model.cyclic)
    none = f"(0.0,) * {na + r + nc}"
    src = (f"def step({', '.join(xs + vs + ts)}):\n"
           f"    if not math.isfinite({' + '.join(xs + vs + ts)}):\n"
           f"        return 1, {none}\n"
           f"    if {outside}(({', '.join(xs)},)):\n"
           f"        return 2, {none}\n"
           + clip +
           f"    args = {prepare}(({', '.join(ts)},), {(0.0,) * plant.q!r})\n"
           f"    out = {rk4}(({active}{', ' if active else ''}{', '.join(vs)},), "
           f"({cyclic}{',' if cyclic else ''}), args, {protocol.DT / protocol.SUBSTEPS!r}, "
           f"{protocol.SUBSTEPS})\n"
           f"    return 0, out\n")
    spec.define(src)
    fn = spec.build(f"one-state plant step of {plant.name}").module.step
    pick_config = plant._pick_config  # the Python step's own unpacking

    def step(x: np.ndarray, v: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        status, out = fn(*x.tolist(), *v.tolist(), *T.tolist())
        if status:
            raise ValueError("non-finite input" if status == 1 else "outside the domain")
        return np.array(pick_config(out)), np.array(out[na:na + r])

    return step


def _median_us(fn: Callable[[int], Any], n: int) -> float:
    return _time_calls(fn, n)["median_us"]  # timed as the perf bench's per-call figures


def _difference(a: Any, b: Any) -> float:
    return float(np.max(np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))))


def probe(system: str, calls: int, passes: int) -> dict[str, Any]:
    """Per-call medians (median over ``passes`` interleaved passes), agreement, compile."""
    traj, loop = reference_trajectory(system, calls)
    stab, plant = loop.stabilizer, loop.plant
    xs, vs, T = traj.x, traj.v, traj.effort
    dt = protocol.DT
    t0 = time.perf_counter()  # numba compiles at the first call
    c_stab = compiled_stabilizer(loop)
    c_stab(0.0, xs[0], vs[0])
    c_plant = compiled_plant_step(loop)
    c_plant(xs[0], vs[0], T[0])
    compile_s = time.perf_counter() - t0
    diff_stab = max(_difference(a, b)
                    for i in range(0, calls, 7)
                    for a, b in zip(stab.compute(i * dt, xs[i], vs[i]),
                                    c_stab(i * dt, xs[i], vs[i]), strict=True))
    diff_plant = max(_difference(a, b)
                     for i in range(0, calls, 7)
                     for a, b in zip(plant.step(xs[i], vs[i], T[i], dt=dt,
                                                substeps=protocol.SUBSTEPS),
                                     c_plant(xs[i], vs[i], T[i]), strict=True))
    blocks: dict[str, Callable[[int], Any]] = {
        "stabilizer.compute": lambda i: stab.compute(i * dt, xs[i], vs[i]),
        "compiled stabilizer": lambda i: c_stab(i * dt, xs[i], vs[i]),
        "plant.step": lambda i: plant.step(xs[i], vs[i], T[i], dt=dt,
                                           substeps=protocol.SUBSTEPS),
        "compiled plant": lambda i: c_plant(xs[i], vs[i], T[i]),
    }
    runs: dict[str, list[float]] = {k: [] for k in blocks}
    gc_was = gc.isenabled()
    gc.disable()
    try:
        for _ in range(passes):
            for name, fn in blocks.items():
                runs[name].append(_median_us(fn, calls))
    finally:
        if gc_was:
            gc.enable()
    return {"system": system, "median_us": {k: float(np.median(v)) for k, v in runs.items()},
            "max_abs_difference": {"stabilizer": diff_stab, "plant": diff_plant},
            "compile_s": compile_s}


def report(rows: list[dict[str, Any]], yardstick_us: float) -> str:
    head = ["system", "stabilizer.compute (Python)", "compiled", "ratio",
            "plant.step (Python)", "compiled", "ratio", "max abs difference (stab., plant)",
            "compile (s)"]
    body = []
    for r in rows:
        m = r["median_us"]
        body.append([r["system"], num(m["stabilizer.compute"]), num(m["compiled stabilizer"]),
                     num(m["stabilizer.compute"] / m["compiled stabilizer"]),
                     num(m["plant.step"]), num(m["compiled plant"]),
                     num(m["plant.step"] / m["compiled plant"]),
                     f"{num(r['max_abs_difference']['stabilizer'])}, "
                     f"{num(r['max_abs_difference']['plant'])}",
                     num(r["compile_s"])])
    return ("## One state compiled: a probe (`benchmarks/one_state_probe.py`)\n\n"
            "Microseconds per call, median over interleaved passes, on one closed-loop "
            "trajectory per system; the compiled columns include the Python a node's call "
            "would keep (the state as floats, the output arrays). Targets (issue #12): "
            "stabilizer <= 10 us, plant step <= 20 us. Machine yardstick "
            f"(`sum(range(200))`): {num(yardstick_us)} us.\n\n" + table(head, body) + "\n")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=3000)
    ap.add_argument("--passes", type=int, default=3)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    rows = [probe(s, args.calls, args.passes) for s in SYSTEMS]
    yard = _median_us(yardstick, args.calls)
    text = report(rows, yard)
    print(text)
    if args.out is not None:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
