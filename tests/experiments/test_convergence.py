"""Convergence of the full dynamic loop (stabilizer + adaptive tracker + true plant).

Issue: "Convergence, full dynamic loop ... from 10 seeded initial conditions
in a box the README states".  The boxes and the sampler live in
``nh_experiments.starts`` (README, section "Experiments"); the
first 10 starts of seed ``DEFAULT_SEED`` are used for every system.

The model is unknown to the controller (adaptive tracker (12), no H, D, G).
Distance to the goal (``experiments.metrics``): the max-abs per coordinate of
``x - x_goal`` (heading wrapped) and rho, the homogeneous norm of the chained
coordinates.  "Converges 100x by T_c" means: for every start, both measures
are at most 1/100 of their initial value at every recorded time (0.1 s) from
T_c to the end of the horizon.

Measured (10 starts; T* = the earliest time from which the 100x claim holds
for all starts), after issue #15 (hopping robot with v = shape rates):

=========  =========  =======  ====================  =====
system     gains      horizon  T* (rho, distance)    T_c
=========  =========  =======  ====================  =====
two_wheel  reference  50 s     37.1 s, 34.3 s        42 s
car        reference  50 s     31.4 s, 31.7 s        40 s
hopping    reference  55 s     37.2 s, 45.2 s        49 s
space      reference  80 s     52.4 s, 65.9 s        72 s
two_wheel  paper      50 s     27.2 s, 26.9 s        35 s
hopping    paper      55 s     28.0 s, 32.8 s        38 s
space      paper      80 s     46.1 s, 56.3 s        65 s
car        paper      50 s     never                 --
=========  =========  =======  ====================  =====

The paper's gains (k = 10) stabilize three of the four systems; the car with
the four-state law stalls (rho ~ 0.3-0.4 at 50 s, a limit cycle) -- asserted
here as the documented finding (README, "The paper's gains"; the law search
is ``experiments.car_law``).  The hopping robot used to stall too, with the
absolute leg rate as reduced velocity; with the shape rates of the paper's
Section 2 it converges with k = 10 (issue #15).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from nh_experiments.batch import fastest_engine
from nh_experiments.runs import Variant, base_config, run_variants
from nh_experiments.starts import sample_starts
from nh_experiments.sweep import BETAS, theorem1_sweep

from nh_experiments import metrics, protocol

pytestmark = pytest.mark.slow

N_STARTS = 10
HORIZON = {"two_wheel": 50.0, "car": 50.0, "hopping": 55.0, "space": 80.0}
#: (system, gain set) -> T_c: the 100x reduction holds from T_c to the horizon.
CONVERGES_BY = {
    ("two_wheel", "reference"): 42.0,
    ("car", "reference"): 40.0,
    ("hopping", "reference"): 49.0,
    ("space", "reference"): 72.0,
    ("two_wheel", "paper"): 35.0,
    ("hopping", "paper"): 38.0,
    ("space", "paper"): 65.0,
}
#: systems the paper's gains do not stabilize within the horizon
PAPER_GAINS_STALL = ("car",)
FACTOR = 100.0
#: the compiled engine where numba is installed (``./nh test`` installs it): equal to the
#: numpy engine to rounding (tests/experiments/test_compiled_engine.py) and ~4x faster on
#: these runs, compilation included; the numpy engine otherwise
ENGINE = fastest_engine()


@functools.cache
def _runs(system: str):
    """Both gain sets from the same 10 starts, one batch (cached per system)."""
    starts = sample_starts(system, N_STARTS)
    variants = [Variant(name, gains) for name, gains in protocol.GAIN_SETS.items()]
    return run_variants(base_config(system, HORIZON[system], engine=ENGINE), starts, variants)


def _measures(system: str, gains: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    r = _runs(system)[gains]
    return r.t, {"rho": metrics.chained_rho(system, r.x), "distance": metrics.distance(system, r.x)}


def _converged(t: np.ndarray, series: np.ndarray, t_c: float) -> np.ndarray:
    """Per start: the 100x claim from t_c to the end (module docstring)."""
    return metrics.reduction_holds(t, series, FACTOR, t_c)


def _report(system: str, gains: str, t: np.ndarray, m: dict[str, np.ndarray]) -> str:
    parts = [f"{system}/{gains}:"]
    for name, s in m.items():
        t_star = metrics.settle_time(t, s / s[0], 1.0 / FACTOR)
        parts.append(f"{name}0 {s[0].min():.3g}..{s[0].max():.3g}, final {s[-1].min():.2e}.."
                     f"{s[-1].max():.2e}, T* {np.max(t_star):.1f} s")
    return "  ".join(parts)


@pytest.mark.parametrize("system", ["two_wheel", "car", "hopping", "space"])
def test_reference_gains_converge_100x(system: str) -> None:
    t, m = _measures(system, "reference")
    print(_report(system, "reference", t, m))
    assert not np.any(np.isfinite(_runs(system)["reference"].failed_at))
    t_c = CONVERGES_BY[(system, "reference")]
    for name, series in m.items():
        ok = _converged(t, series, t_c)
        assert ok.all(), f"{system}: {name} not 100x below its start from {t_c} s: {~ok}"
    # rho ends near the Theorem 1 ball (eps = 1e-3), not at it by accident of the start
    assert np.all(m["rho"][-1] < 3e-3)


@pytest.mark.parametrize("system", ["two_wheel", "hopping", "space"])
def test_paper_gains_converge_for_two_wheel_hopping_and_space(system: str) -> None:
    t, m = _measures(system, "paper")
    print(_report(system, "paper", t, m))
    t_c = CONVERGES_BY[(system, "paper")]
    for name, series in m.items():
        ok = _converged(t, series, t_c)
        assert ok.all(), f"{system}: {name} not 100x below its start from {t_c} s: {~ok}"


@pytest.mark.parametrize("system", PAPER_GAINS_STALL)
def test_paper_gains_do_not_converge_for_the_car(system: str) -> None:
    """Regression of the documented finding: k = 10 leaves the car's rho stalled."""
    t, m = _measures(system, "paper")
    print(_report(system, "paper", t, m))
    horizon = HORIZON[system]
    for name, series in m.items():
        # the criterion that the reference gains pass fails for every start,
        # even over just the last 10 s of the run
        assert not np.any(_converged(t, series, horizon - 10.0)), name
    rho = m["rho"]
    assert np.all(rho[-1] > 0.1), rho[-1]
    assert np.all(rho[t >= horizon - 10.0] > 1e-2)


def test_theorem1_final_error_shrinks_with_beta_under_the_paper_disturbance() -> None:
    """Two-wheel, paper's gains and disturbance, eps = 1e-3 sqrt(10/beta), 5 starts.

    Final error bound = max of rho over the last 10 s of a 60 s run.  Measured
    (median / worst over the starts): beta 10: 0.53 / 2.96; 30: 0.14 / 2.02;
    100: 0.040 / 1.01; 300: 0.026 / 0.15; 1000: 0.010 / 0.042.
    F_max per start (peak |F_1| of the undisturbed beta = 10 run): 30-540 N.
    """
    starts = sample_starts("two_wheel", 5)
    res = theorem1_sweep(base_config("two_wheel", 60.0, engine=ENGINE), starts,
                         protocol.PAPER_GAINS, betas=BETAS, disturbed=True)
    rows = res.trend()
    for row in rows:
        print({k: round(v, 5) if isinstance(v, float) else v for k, v in row.items()})
    assert not res.failed.any()
    med = np.array([r["rho_median"] for r in rows])
    worst = np.array([r["rho_worst"] for r in rows])
    dist_med = np.array([r["distance_median"] for r in rows])
    assert np.all(np.diff(med) < 0), med
    assert np.all(np.diff(worst) < 0), worst
    assert np.all(np.diff(dist_med) < 0), dist_med
    assert med[-1] < med[0] / 10.0 and worst[-1] < worst[0] / 10.0
