"""One mapping from the nodes' parameters (params YAML + overrides) to a ClosedLoopConfig.

The node graph and the in-process simulator must run the same experiment;
this module is the only place that knows which node parameter feeds which
field of :class:`~nh_bringup.closed_loop.ClosedLoopConfig`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from nh_adaptive_tracker.tracker import TrackerGains

from nh_bringup.analysis.run_params import RunParameters
from nh_bringup.closed_loop import ClosedLoopConfig


def node_parameters(params_file: Path, overrides: list[str] | None = None) -> dict[str, dict]:
    """Effective parameters per node name from a ros__parameters file and ``name:=value``s.

    Follows the node semantics used by the runtime: ``/**`` applies to every
    node, then the node's own section, then the overrides (to every node), then
    the ``node:name:=value`` ones (to that node). Nested mappings flatten to
    dotted names. The analysis reads a recorded run's parameters the same way
    (:class:`~nh_bringup.analysis.run_params.RunParameters`), so both agree.
    """
    return RunParameters.from_params_file(params_file, overrides or ()).per_node()


def closed_loop_config(params_file: Path, overrides: list[str] | None = None,
                       **fields) -> ClosedLoopConfig:
    """The in-process equivalent of a graph run with these parameters."""
    p = node_parameters(params_file, overrides)
    plant, stab, trk = p["plant"], p["kinematic_stabilizer"], p["adaptive_tracker"]
    dyn = {k.split(".", 1)[1]: float(v) for k, v in plant.items() if k.startswith("dynamics.")}
    if trk.get("effort_limit", 1000.0) != plant.get("effort_limit", 1000.0):
        raise ValueError("tracker and plant effort limits differ: no in-process equivalent")
    cfg = dict(
        system=plant["system"],
        x0=np.array(plant["initial_state"], dtype=float),
        t_final=float(plant.get("t_final", 60.0)),
        dt=float(plant.get("dt", 0.002)),
        substeps=int(plant.get("substeps", 4)),
        gains=TrackerGains(k=float(trk.get("k", 10.0)), sigma=float(trk.get("sigma", 0.1)),
                           beta=float(trk.get("beta", 10.0))),
        eps=float(stab.get("eps", 1e-3)),
        law=stab.get("law") or None,
        time_scale=float(stab.get("time_scale", 1.0)),
        tracker=trk.get("law", "adaptive"),
        goal=None if "goal" not in stab else np.array(stab["goal"], dtype=float),
        plant_params=dyn or None,
        effort_limit=float(plant.get("effort_limit", 1000.0)),
        disturbance_bias=float(plant.get("disturbance_bias", 0.0)),
        disturbance_std=float(plant.get("disturbance_std", 0.0)),
        seed=int(plant.get("seed", 0)),
    )
    cfg.update(fields)
    return ClosedLoopConfig(**cfg)
