"""Analysis of recorded runs: metrics, figures, offline re-run.

CLIs: ``python -m nh_analysis BAG [BAG ...]`` (metrics tables, JSON, PNG
figures; ``ros2 run nh_analysis analyze``) and ``python -m nh_analysis.rerun BAG``
(recorded states through the controller cores; ``ros2 run nh_analysis rerun``).

Modules: ``run_params`` (a run's parameters per node, from the bag), ``node_config``
(what the controller nodes build from them), ``timeline`` (publication order of recorded
messages), ``run_data`` (a bag as time series), ``metrics``, ``report`` (text tables),
``units``, ``figures``, ``robot_drawing``, ``rerun`` (recorded states through the
nodes' own per-sample logic, ``nh_kinematic_stabilizer.sampled`` and
``nh_adaptive_tracker.sampled``).  Submodules are not imported here, so ``python -m``
runs them cleanly.
"""
