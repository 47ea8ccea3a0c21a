"""Component container: several of the project's nodes in one process, one executor.

    ros2 run nh_bringup container plant kinematic_stabilizer adaptive_tracker \\
        --ros-args --params-file src/nh_bringup/config/car.yaml
    ./nh run nh_bringup container kinematic_stabilizer adaptive_tracker --ros-args ...

The Python counterpart of ``rclcpp_components``' ``component_container`` with
its nodes loaded at start: one context, one single-threaded executor, and the
nodes still talking over their topics (so a composed graph is the same graph,
bit for bit in lockstep, as three processes). What composition saves is the
inter-process wake-ups: a lockstep step is three callbacks in one thread instead
of three processes woken in turn. Parameters work as for separate processes:
``--params-file`` sections by node name, ``-p node:name:=value`` for one node.

Use it for simulation (everything composed) and, on hardware, for the two
controllers (``kinematic_stabilizer adaptive_tracker``) beside a separate driver.

On this project's runtime the nodes' samples to each other also skip DDS
(intra-process delivery, rclcpp's ``use_intra_process_comms``: see
``nh_dds_runtime.intra_process``; the same bytes, so the same graph bit for bit),
while other processes still get every sample over DDS. ``--no-intra-process`` turns
that off (the A/B of it); real rclpy has no intra-process path and ignores it.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable
from typing import Any

#: Node name -> ``module:Class`` of every node the container can load.
COMPONENTS = {
    "plant": "nh_plant.plant_node:PlantNode",
    "kinematic_stabilizer": "nh_kinematic_stabilizer.stabilizer_node:StabilizerNode",
    "adaptive_tracker": "nh_adaptive_tracker.tracker_node:TrackerNode",
    "recorder": "nh_bringup.recorder_node:RecorderNode",
    "foxglove_bridge": "nh_bringup.foxglove_bridge_node:FoxgloveBridgeNode",
}
#: the flag that sends the container's samples to each other over DDS (the graph runner
#: passes it too: so this module imports nothing heavy until main runs)
NO_INTRA_PROCESS = "--no-intra-process"
USAGE = (f"usage: container NODE [NODE ...] [{NO_INTRA_PROCESS}] [--ros-args ...]   (NODE: "
         + ", ".join(COMPONENTS) + ")")


def component(name: str) -> Callable[[], Any]:
    """The node class registered as ``name``."""
    if name not in COMPONENTS:
        raise SystemExit(f"container: no node {name!r}\n{USAGE}")
    module, cls = COMPONENTS[name].split(":")
    return getattr(importlib.import_module(module), cls)


def main(args: list[str] | None = None) -> None:
    from nh_node_tools.node_tools import run_nodes

    argv = list(sys.argv if args is None else args)
    rest = argv[1:]
    ros_at = rest.index("--ros-args") if "--ros-args" in rest else len(rest)
    names = rest[:ros_at]
    intra_process = NO_INTRA_PROCESS not in names
    names = [n for n in names if n != NO_INTRA_PROCESS]
    if not names:
        raise SystemExit(USAGE)
    if len(set(names)) != len(names):
        raise SystemExit(f"container: a node is named twice in {names}")
    factories = [component(n) for n in names]
    raise SystemExit(run_nodes(factories, "container", [argv[0], *rest[ros_at:]],
                               intra_process=intra_process))


if __name__ == "__main__":
    main()
