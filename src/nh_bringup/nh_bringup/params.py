"""One mapping from the nodes' parameters (params YAML + overrides) to a ClosedLoopConfig.

The node graph and the in-process simulator must run the same experiment;
this module is the only place that knows which node parameter feeds which
field of :class:`~nh_experiments.closed_loop.ClosedLoopConfig`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from nh_adaptive_tracker.tracker import TrackerGains
from nh_analysis.run_params import RunParameters
from nh_experiments.closed_loop import ClosedLoopConfig
from nh_node_tools.schema import group, load_schema


def node_parameters(params_file: Path, overrides: list[str] | None = None) -> dict[str, dict]:
    """Effective parameters per node name from a ros__parameters file and ``name:=value``s.

    Follows the node semantics used by the runtime: ``/**`` applies to every
    node, then the node's own section, then the overrides (to every node), then
    the ``node:name:=value`` ones (to that node). Nested mappings flatten to
    dotted names. The analysis reads a recorded run's parameters the same way
    (:class:`~nh_analysis.run_params.RunParameters`), so both agree.
    """
    return RunParameters.from_params_file(params_file, overrides or ()).per_node()


def closed_loop_config(params_file: Path, overrides: list[str] | None = None,
                       **fields) -> ClosedLoopConfig:
    """The in-process equivalent of a graph run with these parameters.

    Each node's parameters are resolved by that node's schema (defaults for what is
    not given, int-to-float coercion, the nodes' checks: a value a node would refuse
    raises ValueError naming the parameter)."""
    p = node_parameters(params_file, overrides)
    plant, stab, trk = (load_schema(node).resolve(p[node])
                        for node in ("plant", "kinematic_stabilizer", "adaptive_tracker"))
    if trk["effort_limit"] != plant["effort_limit"]:
        raise ValueError("tracker and plant effort limits differ: no in-process equivalent")
    cfg = dict(
        system=plant["system"],
        x0=np.array(plant["initial_state"], dtype=float),
        t_final=plant["t_final"],
        dt=plant["dt"],
        substeps=plant["substeps"],
        gains=TrackerGains(k=trk["k"], sigma=trk["sigma"], beta=trk["beta"]),
        eps=stab["eps"],
        law=stab["law"],
        time_scale=stab["time_scale"],
        tracker=trk["law"],
        goal=np.array(stab["goal"], dtype=float),
        plant_params=group(plant, "dynamics"),
        effort_limit=plant["effort_limit"],
        disturbance_bias=plant["disturbance_bias"],
        disturbance_std=plant["disturbance_std"],
        seed=plant["seed"],
    )
    cfg.update(fields)
    return ClosedLoopConfig(**cfg)
