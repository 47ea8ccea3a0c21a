"""What the stabilizer and tracker nodes build from their parameters, without ROS.

The parameters are resolved by the nodes' own schemas (``nh_node_tools.schema``:
``stabilizer_parameters.yaml``, ``tracker_parameters.yaml``): the same names,
defaults, int-to-float coercion and checks as the nodes' declarations, so that an
offline re-run builds exactly the cores the nodes built, and refuses exactly what
they refuse (machine-dependent checks such as CPU numbers aside: a bag may be
re-run on another machine).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from nh_adaptive_tracker.tracker import TrackerGains, make_tracker
from nh_kinematic_stabilizer.stabilizer import KinematicStabilizer
from nh_kinematics.errors import NhInputError
from nh_node_tools.schema import group, load_schema

from nh_kinematics import KinematicSystem, make_system

STABILIZER = "kinematic_stabilizer"
TRACKER = "adaptive_tracker"
TRACKER_NODE_LAWS = tuple(load_schema(TRACKER)["law"].choices or ())  # the tracker node's


class ConfigError(ValueError):
    """A node parameter that the node itself would refuse (named in the message)."""


def declares(node: str, name: str, system: str | None = None) -> bool:
    """True if node ``node`` declares parameter ``name`` (for ``system``; None: any)."""
    return load_schema(node).declares(name, system)


def resolve(node: str, params: Mapping[str, Any]) -> dict[str, Any]:
    """Every parameter of ``node`` as the node would run with it (see ``NodeSchema.resolve``)."""
    try:
        return load_schema(node).resolve(params)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def _system(values: Mapping[str, Any], with_goal: bool) -> KinematicSystem:
    goal = values["goal"] if with_goal else None
    try:
        return make_system(values["system"], goal=goal, **group(values, "kinematics"))
    except NhInputError as exc:
        raise ConfigError(f"parameter 'goal': {exc}" if with_goal else str(exc)) from None


def controller_system(params: Mapping[str, Any], with_goal: bool = True) -> KinematicSystem:
    """The kinematic system a controller node builds (the stabilizer's also has the goal)."""
    return _system(resolve(STABILIZER if with_goal else TRACKER, params), with_goal)


@dataclass(frozen=True)
class StabilizerConfig:
    """The stabilizer node's numbers."""

    system: KinematicSystem
    law: str
    eps: float
    singular_margin: float
    time_scale: float
    time_jump: float

    def build(self) -> KinematicStabilizer:
        try:
            return KinematicStabilizer(self.system, law=self.law, eps=self.eps,
                                       singular_margin=self.singular_margin,
                                       time_scale=self.time_scale)
        except NhInputError as exc:
            raise ConfigError(str(exc)) from None


@dataclass(frozen=True)
class TrackerConfig:
    """The tracker node's numbers."""

    system: KinematicSystem
    law: str
    gains: TrackerGains
    dt: float
    effort_limit: float
    anti_windup: bool
    time_jump: float

    def build(self) -> Any:
        try:
            return make_tracker(self.law, self.system.r, self.gains, self.dt)
        except NhInputError as exc:
            raise ConfigError(str(exc)) from None


def stabilizer_config(params: Mapping[str, Any]) -> StabilizerConfig:
    """From the stabilizer node's effective parameters (``RunParameters.node``)."""
    v = resolve(STABILIZER, params)
    return StabilizerConfig(system=_system(v, True), law=v["law"], eps=v["eps"],
                            singular_margin=v["singular_margin"], time_scale=v["time_scale"],
                            time_jump=v["time_jump"])


def tracker_config(params: Mapping[str, Any]) -> TrackerConfig:
    """From the tracker node's effective parameters."""
    v = resolve(TRACKER, params)
    try:
        gains = TrackerGains(k=v["k"], sigma=v["sigma"], beta=v["beta"])
    except NhInputError as exc:
        raise ConfigError(str(exc)) from None
    return TrackerConfig(system=_system(v, False), law=v["law"], gains=gains, dt=v["dt"],
                         effort_limit=v["effort_limit"], anti_windup=v["anti_windup"],
                         time_jump=v["time_jump"])
