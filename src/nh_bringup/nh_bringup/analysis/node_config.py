"""What the stabilizer and tracker nodes build from their parameters, without ROS.

Mirrors the ``declare`` calls of ``stabilizer_node.py`` and ``tracker_node.py``
(names, defaults, checks, int-to-float coercion), so that an offline re-run
builds exactly the cores the nodes built.  If a node gains a parameter that
changes its numbers, add it here: ``tests/analysis/test_analysis_rerun.py``
fails otherwise (a re-run of an unchanged bag must reproduce it bit for bit),
and ``tests/reliability/test_declared_parameters.py`` fails when
:data:`DECLARED` and the nodes' declarations differ.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from nh_adaptive_tracker.tracker import TrackerGains, make_tracker
from nh_kinematic_stabilizer.laws import LAW_NAMES, default_law_name
from nh_kinematic_stabilizer.stabilizer import KinematicStabilizer
from nh_kinematics.errors import NhInputError

from nh_kinematics import KINEMATIC_PARAMETERS, SYSTEM_NAMES, KinematicSystem, make_system

TRACKER_NODE_LAWS = ("adaptive", "proportional")  # the tracker node's choices
# Parameters each node declares (``kinematics.*`` stands for the system's group).
DECLARED: dict[str, tuple[str, ...]] = {
    "kinematic_stabilizer": ("system", "kinematics.*", "goal", "law", "eps", "singular_margin",
                             "time_scale", "mode", "max_state_age", "time_jump", "summary_file",
                             "qos_reliability", "qos_depth", "thread_priority", "cpu_affinity"),
    "adaptive_tracker": ("system", "kinematics.*", "law", "k", "sigma", "beta", "dt",
                         "effort_limit", "anti_windup", "mode", "max_input_age",
                         "stale_check_rate", "time_jump", "summary_file", "qos_reliability",
                         "qos_depth", "thread_priority", "cpu_affinity"),
}


class ConfigError(ValueError):
    """A node parameter that the node itself would refuse (named in the message)."""


def declares(node: str, name: str) -> bool:
    """True if node ``node`` declares parameter ``name``."""
    names = DECLARED.get(node, ())
    return name in names or (name.startswith("kinematics.") and "kinematics.*" in names)


def _value(
    params: Mapping[str, Any],
    name: str,
    default: Any,
    check: Callable[[Any], bool] | None = None,
    requirement: str = "",
    choices: Sequence[Any] | None = None,
) -> Any:
    """``node_tools.declare`` without a node: default, coercion and validation."""
    value = params.get(name, default)
    if isinstance(default, bool) and not isinstance(value, bool):
        raise ConfigError(f"parameter {name!r}={value!r} must be true or false")
    if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if isinstance(default, float) and not (isinstance(value, float) and math.isfinite(value)):
        raise ConfigError(f"parameter {name!r}={value!r} must be a finite number")
    if isinstance(default, list) and default and isinstance(default[0], float):
        try:
            value = [float(a) for a in value]
        except (TypeError, ValueError):
            raise ConfigError(f"parameter {name!r}={value!r} must be a list of numbers") from None
        if not all(math.isfinite(a) for a in value):
            raise ConfigError(f"parameter {name!r}={value!r} must contain finite numbers")
    if choices is not None and value not in choices:
        raise ConfigError(f"parameter {name!r}={value!r} must be one of {list(choices)}")
    if check is not None and not check(value):
        raise ConfigError(f"parameter {name!r}={value!r} must be {requirement}")
    return value


def _kinematics(params: Mapping[str, Any], system: str) -> dict[str, float]:
    return {key: _value(params, f"kinematics.{key}", float(default), lambda a: a > 0, "> 0")
            for key, default in KINEMATIC_PARAMETERS[system].items()}


def controller_system(params: Mapping[str, Any], with_goal: bool = True) -> KinematicSystem:
    """The kinematic system a controller node builds (the stabilizer's also has the goal)."""
    name = _value(params, "system", "two_wheel", choices=SYSTEM_NAMES)
    kin = _kinematics(params, name)
    try:
        if not with_goal:
            return make_system(name, **kin)
        paper_goal = make_system(name, **kin).goal.tolist()
        goal = _value(params, "goal", paper_goal, lambda a: len(a) == len(paper_goal),
                      f"a list of {len(paper_goal)} numbers")
        return make_system(name, goal=goal, **kin)
    except NhInputError as exc:
        raise ConfigError(str(exc)) from None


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
    system = controller_system(params)
    return StabilizerConfig(
        system=system,
        law=_value(params, "law", default_law_name(system.chained_dim), choices=LAW_NAMES),
        eps=_value(params, "eps", 1e-3, lambda a: a > 0, "> 0"),
        singular_margin=_value(params, "singular_margin", 1e-3, lambda a: a >= 0, ">= 0"),
        time_scale=_value(params, "time_scale", 1.0, lambda a: a > 0, "> 0"),
        time_jump=_value(params, "time_jump", 1.0, lambda a: a > 0, "> 0"),
    )


def tracker_config(params: Mapping[str, Any]) -> TrackerConfig:
    """From the tracker node's effective parameters."""
    system = controller_system(params, with_goal=False)
    try:
        gains = TrackerGains(k=_value(params, "k", 10.0, lambda a: a > 0, "> 0"),
                             sigma=_value(params, "sigma", 0.1, lambda a: a > 0, "> 0"),
                             beta=_value(params, "beta", 10.0, lambda a: a > 0, "> 0"))
    except NhInputError as exc:
        raise ConfigError(str(exc)) from None
    return TrackerConfig(
        system=system,
        law=_value(params, "law", "adaptive", choices=TRACKER_NODE_LAWS),
        gains=gains,
        dt=_value(params, "dt", 0.002, lambda a: a > 0, "> 0"),
        effort_limit=_value(params, "effort_limit", 1000.0, lambda a: a > 0, "> 0"),
        anti_windup=_value(params, "anti_windup", True),
        time_jump=_value(params, "time_jump", 1.0, lambda a: a > 0, "> 0"),
    )
