"""Benchmark of the plant core: ``./nh python benchmarks/plant_bench.py``.

Prints, per system, the median and 99th-percentile wall time of one
single-state ``Plant.step`` (dt = 2 ms, 4 RK4 substeps) and the median / p99
time of one batched step of 1000 states.  Figures only; nothing is asserted.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from functools import partial

import numpy as np
from nh_plant.dynamics import SYSTEM_NAMES, make_plant

_STATES = {
    "two_wheel": ([0.5, -0.3, 0.4], [0.3, -0.2]),
    "car": ([0.5, -0.3, 0.4, 0.2], [0.3, -0.2]),
    "hopping": ([0.1, 0.2, 1.5], [0.3, -0.2]),
    "space": ([0.1, 0.2, 1.3], [0.3, -0.2]),
}


def _times(fn: Callable[[], object], repeats: int) -> np.ndarray:
    """Wall time of each of ``repeats`` calls of ``fn`` (seconds)."""
    out = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        fn()
        out[i] = time.perf_counter() - t0
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5000, help="single-state steps timed")
    ap.add_argument("--batch", type=int, default=1000, help="batch size")
    ap.add_argument("--batch-repeats", type=int, default=300, help="batched steps timed")
    ap.add_argument("--substeps", type=int, default=4)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    print(f"plant step, dt = 2 ms, {args.substeps} RK4 substeps (times in microseconds)")
    print(f"{'system':<10} {'single median':>14} {'single p99':>11} "
          f"{'batch' + str(args.batch) + ' median':>18} {'batch p99':>10}")
    for name in SYSTEM_NAMES:
        plant = make_plant(name)
        x0, v0 = (np.array(a, dtype=float) for a in _STATES[name])
        T = np.array([0.7, -0.4])
        for _ in range(200):  # warm up
            plant.step(x0, v0, T, substeps=args.substeps)
        single = _times(partial(plant.step, x0, v0, T, substeps=args.substeps), args.repeats)
        X = x0 + 0.05 * rng.standard_normal((args.batch, plant.n))
        V = v0 + 0.05 * rng.standard_normal((args.batch, plant.r))
        TT = np.broadcast_to(T, (args.batch, plant.p))
        for _ in range(20):
            plant.step(X, V, TT, substeps=args.substeps)
        batch = _times(partial(plant.step, X, V, TT, substeps=args.substeps), args.batch_repeats)
        s_med, s_99 = np.percentile(single, [50, 99]) * 1e6
        b_med, b_99 = np.percentile(batch, [50, 99]) * 1e6
        print(f"{name:<10} {s_med:>14.1f} {s_99:>11.1f} {b_med:>18.0f} {b_99:>10.0f}")


if __name__ == "__main__":
    main()
