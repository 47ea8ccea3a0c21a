"""Issue #15 findings from a handful of starts (fast; the 20-start tables are the bench's).

* Hopping robot, reduced velocity = shape rates (hip angle, r): the paper's
  gains (k = 10, sigma = 0.1, beta = 10, eps = 1e-3) converge; rho stays below
  1e-2 well before 60 s (20 starts: 28.1 / 30.8 s median / worst).
* Car, four-state law of design/method.md: a start inside the start box,
  (1.2, -0.8, 0.5, -0.3), reaches the steering singularity within seconds
  with k = 10 and counts as failed in the tables; with k = 100 it does not.
* The tables count such a start as failed and not converged.
"""

from __future__ import annotations

import numpy as np
from nh_experiments.batch import simulate_batch
from nh_experiments.freeze_guard import FREEZE_MARGIN
from nh_experiments.runs import Variant, base_config, run_variants
from nh_experiments.starts import sample_starts

from nh_experiments import metrics, protocol

#: A start of the car's box that used to reach phi = pi/2 at k = 10 (issue #15).
CAR_SINGULAR_START = np.array([1.2, -0.8, 0.5, -0.3])


def test_hopping_converges_with_the_paper_gains() -> None:
    starts = sample_starts("hopping", 3)
    res = run_variants(base_config("hopping", 40.0), starts,
                       [Variant("paper", protocol.PAPER_GAINS)])["paper"]
    rho = metrics.chained_rho("hopping", res.x)
    assert not np.isfinite(res.failed_at).any()
    # rho < 1e-2 at every recorded time from 35 s on, from rho0 ~ 1
    assert np.all(rho[0] > 0.5), rho[0]
    assert np.all(rho[res.t >= 35.0] < 1e-2), rho[-1]
    s = metrics.summarize(metrics.run_metrics(res))
    assert s["converged"] == 3 and s["failed"] == 0
    # the hip channel: the efforts stay moderate (no high-gain transient)
    assert np.max(res.effort_peak) < 300.0


def test_car_start_reaches_the_steering_singularity_at_k10_not_at_k100() -> None:
    starts = np.stack([CAR_SINGULAR_START, sample_starts("car", 1)[0]])
    res = run_variants(base_config("car", 5.0), starts,
                       [Variant(n, g) for n, g in protocol.GAIN_SETS.items()])
    paper, ref = res["paper"], res["reference"]
    # k = 10: the first start is stopped within 5 s, next to |phi| = pi/2
    assert np.isfinite(paper.failed_at[0]) and paper.failed_at[0] < 5.0
    # (its state is held where it was stopped: within FREEZE_MARGIN of phi = pi/2)
    assert np.max(np.abs(paper.x[:, 0, 3])) > 0.5 * np.pi - FREEZE_MARGIN - 1e-9
    # k = 100: neither start fails, the steering stays far from the singularity
    assert not np.isfinite(ref.failed_at).any()
    assert np.max(np.abs(ref.x[..., 3])) < 1.2
    # the table counts it: failed, not converged, never settled
    s = metrics.summarize(metrics.run_metrics(paper))
    assert s["failed"] == 1 and s["converged"] == 0
    assert s["settle_0.01"]["worst"] == np.inf


def test_failed_start_in_the_table_of_a_freeze_batch() -> None:
    """A diverging start's last state may lie outside the chart: rho is inf there,
    not an exception (metrics.chained_rho)."""
    x = np.array([[0.0, 0.0, 0.2, 0.1], [0.0, 0.0, -2.5, 0.0]])
    rho = metrics.chained_rho("car", x)
    assert np.isfinite(rho[0]) and rho[1] == np.inf
    cfg = base_config("car", 0.2, gains=protocol.PAPER_GAINS)
    r = simulate_batch(cfg, CAR_SINGULAR_START[None], on_singular="freeze")
    assert not np.isfinite(r.failed_at).any()  # 0.2 s: still alive
