"""The simulation protocol shared by the experiments: gains, ball radius, timing.

The paper's gains (Section 4, "not tuned", the same for all four systems):
k = 10, sigma = 0.1, beta = 10, eps = 1e-3, 2 ms sampling.  The project
reports every experiment with them and with the **reference gains** k = 100
(sigma, beta, eps unchanged).  :data:`SHIPPED` says which set each system's
params file (``src/nh_bringup/config/<system>.yaml``) uses: the paper's
wherever they work (issue #15): the two-wheel, hopping and space robots
(the hopping robot once its reduced velocity is the shape rate of the
paper's Section 2).  The car keeps k = 100: no member of the four-state law
family searched by ``experiments.car_law`` converges with k = 10 (README).
"""

from __future__ import annotations

from nh_adaptive_tracker.tracker import TrackerGains

#: The paper's gains (Section 4).
PAPER_GAINS = TrackerGains(k=10.0, sigma=0.1, beta=10.0)
#: The project's reference gains: the paper's with k raised to 100.
REFERENCE_GAINS = TrackerGains(k=100.0, sigma=0.1, beta=10.0)
#: Named gain sets, in report order.
GAIN_SETS: dict[str, TrackerGains] = {"paper": PAPER_GAINS, "reference": REFERENCE_GAINS}
#: The gain set of each system's shipped params file.
SHIPPED: dict[str, str] = {"two_wheel": "paper", "car": "reference", "hopping": "paper",
                           "space": "paper"}
#: Radius of the Theorem 1 ball (rho units), the paper's.
EPS = 1e-3
#: Control period (s) and plant RK4 substeps per period.
DT = 0.002
SUBSTEPS = 4
#: Samples between recorded points of the experiments' time series (0.1 s).
RECORD_EVERY = 50
#: Horizon (s) of the reproduction runs per system (the space robot is the slowest).
HORIZON: dict[str, float] = {"two_wheel": 60.0, "car": 60.0, "hopping": 60.0, "space": 90.0}
#: Theorem 1: eps scales as eps_ref sqrt(beta_ref / beta) (eps^2 proportional to 1/beta).
BETA_REF = 10.0


def eps_for_beta(beta: float) -> float:
    """Theorem 1 scaling: ``eps = EPS sqrt(BETA_REF / beta)``."""
    return EPS * (BETA_REF / float(beta)) ** 0.5


def shipped_gains(system: str) -> TrackerGains:
    """The gains of ``system``'s params file (:data:`SHIPPED`)."""
    return GAIN_SETS[SHIPPED[system]]
