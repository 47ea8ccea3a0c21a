"""Benchmark of the chained-form laws: ``./nh python benchmarks/law_bench.py``.

Per law, the median wall time of one call of ``evaluate_full`` and ``evaluate``
for one state (the stabilizer node's 500 Hz hot path: the generated scalar
``math`` code) and for a batch of 1000 states (the generated numpy code), next
to the hand-derived numpy laws that preceded the generated ones
(src/nh_kinematic_stabilizer/test/_hand_laws.py, the reference of test_generated_laws.py);
also ``_full`` (what the stabilizer calls: no input validation) and the bare
generated scalar function ``fn`` (no validation, no packing into arrays).
Then ``KinematicStabilizer.compute`` for one state, per system, with the
generated law and with the hand-derived one.  Old and new are timed in
alternating rounds (the minimum over rounds of each median), so a loaded
machine skews both alike.  Figures only; nothing is asserted.
"""

from __future__ import annotations

import argparse
import importlib.util
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
from nh_kinematic_stabilizer.laws import make_law
from nh_kinematic_stabilizer.stabilizer import KinematicStabilizer

from nh_kinematic_stabilizer import _generated_laws
from nh_kinematics import make_system

_HAND = (Path(__file__).resolve().parents[1] / "src" / "nh_kinematic_stabilizer" / "test"
         / "_hand_laws.py")
_LAWS = {
    "smooth_time_varying": [0.3, -0.2, 0.5],
    "rho_exponential": [0.3, -0.2, 0.5],
    "rho_exponential_4": [0.3, -0.2, 0.5, 0.1],
}
_SYSTEMS = {
    "two_wheel": ([0.5, -0.3, 0.4], [0.3, -0.2]),
    "car": ([0.5, -0.3, 0.4, 0.2], [0.3, -0.2]),
    "hopping": ([0.1, 0.2, 1.5], [0.3, -0.2]),
    "space": ([0.1, 0.2, 1.3], [0.3, -0.2]),
}


def _hand_laws() -> dict[str, type] | None:
    if not _HAND.exists():
        return None
    spec = importlib.util.spec_from_file_location("_hand_laws", _HAND)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.HAND_LAWS


def _median_us(fn: Callable[[], object], repeats: int) -> float:
    for _ in range(min(100, repeats)):  # warm up
        fn()
    out = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        fn()
        out[i] = time.perf_counter() - t0
    return float(np.median(out)) * 1e6


def _alternating(fns: list[Callable[[], object] | None], repeats: int,
                 rounds: int) -> list[float]:
    best = [np.inf] * len(fns)
    for _ in range(rounds):
        for k, fn in enumerate(fns):
            if fn is not None:
                best[k] = min(best[k], _median_us(fn, repeats))
    return best


def _pair(old: float, new: float) -> str:
    return f"{old:>8.2f} {new:>7.2f}" if np.isfinite(old) else f"{'-':>8} {new:>7.2f}"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5000, help="single-state calls per round")
    ap.add_argument("--batch", type=int, default=1000, help="batch size")
    ap.add_argument("--batch-repeats", type=int, default=200, help="batched calls per round")
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds")
    args = ap.parse_args(argv)
    hand = _hand_laws()
    rng = np.random.default_rng(0)
    b = args.batch
    print("chained-form laws, median per call in microseconds (old = hand-derived numpy, "
          "new = generated)")
    print(f"{'law':<20} {'full 1: old':>12} {'new':>7} {'w 1: old':>9} {'new':>7} "
          f"{'_full 1: old':>13} {'new':>7} {'fn':>6} "
          f"{f'full {b}: old':>14} {'new':>7} {f'w {b}: old':>11} {'new':>7}")
    for name, z0 in _LAWS.items():
        law = make_law(name)
        ref = hand[name]() if hand else None
        z = np.array(z0)
        Z = z + 0.1 * rng.standard_normal((b, len(z)))
        T = rng.uniform(0.0, 10.0, b)
        fn = getattr(_generated_laws, f"{name}_full_scalar")
        p = law._gen_params()
        one = _alternating(
            [partial(ref.evaluate_full, 1.3, z) if ref else None,
             partial(law.evaluate_full, 1.3, z),
             partial(ref.evaluate, 1.3, z) if ref else None,
             partial(law.evaluate, 1.3, z),
             partial(ref._full, np.float64(1.3), z) if ref else None,
             partial(law._full, np.float64(1.3), z),
             partial(fn, 1.3, *z0, *p)], args.repeats, args.rounds)
        many = _alternating(
            [partial(ref.evaluate_full, T, Z) if ref else None,
             partial(law.evaluate_full, T, Z),
             partial(ref.evaluate, T, Z) if ref else None,
             partial(law.evaluate, T, Z)], args.batch_repeats, args.rounds)
        print(f"{name:<20} {_pair(one[0], one[1]):>20} {_pair(one[2], one[3]):>17} "
              f"{_pair(one[4], one[5]):>21} {one[6]:>6.2f} "
              f"{_pair(many[0], many[1]):>22} {_pair(many[2], many[3]):>19}")
    print("KinematicStabilizer.compute, one state, median per call in microseconds")
    print(f"{'system':<20} {'old':>8} {'new':>7}  law")
    for name, (x0, v0) in _SYSTEMS.items():
        stab = KinematicStabilizer(make_system(name))
        x, v = np.array(x0), np.array(v0)
        old = None
        if hand:
            old = KinematicStabilizer(make_system(name))
            old.law = hand[stab.law.name]()  # same interface (_t, _rho, _full, z2_gain)
        r = _alternating([partial(old.compute, 1.3, x, v) if old else None,
                          partial(stab.compute, 1.3, x, v)], args.repeats, args.rounds)
        print(f"{name:<20} {_pair(r[0], r[1])}  {stab.law.name}")


if __name__ == "__main__":
    main()
