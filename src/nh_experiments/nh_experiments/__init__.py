"""Experiments of the project: the paper's protocol, metrics, and the runs behind
``./nh bench`` and ``tests/experiments`` (one concept per module).

* :mod:`.protocol`     gains (the paper's and the project's reference), horizons
* :mod:`.starts`       the initial-condition boxes and the seeded sampler
* :mod:`.metrics`      distance to goal, rho, settling times, effort statistics
* :mod:`.reproduction` paper reproduction per system (paper vs reference gains)
* :mod:`.sweep`        Theorem 1 sweep (final error vs beta, eps^2 ~ 1/beta)
* :mod:`.baselines`    baseline controllers on the same starts and plant
* :mod:`.perf`         per-step compute times, batched throughput, memory
* :mod:`.plots`        comparison figure
* :mod:`.report`       machine info, markdown tables, JSON output
"""
