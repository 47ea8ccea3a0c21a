"""Kinematic descriptions shared by stabilizer and tracker: constraint maps,
chained forms, actuator maps.  Pure numpy; no dynamics (see docs/CORE_API.md).

``make_system(name, goal=None, **params)`` builds one of ``SYSTEM_NAMES``; a
goal of None is the paper's goal.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .base import ChainedTerms, KinematicSystem, chained_vector_field, wrap_angle
from .car import CarRobot
from .errors import NhInputError, SingularStateError
from .hopping import HoppingRobot
from .space_robot import SpaceRobot
from .two_wheel import TwoWheelRobot

_CLASSES: dict[str, type[KinematicSystem]] = {
    "two_wheel": TwoWheelRobot,
    "car": CarRobot,
    "hopping": HoppingRobot,
    "space": SpaceRobot,
}
SYSTEM_NAMES: tuple[str, ...] = tuple(_CLASSES)

# The keyword parameters ``make_system`` takes per system, with the paper's values:
# what a node declares as ``kinematics.<name>``.
KINEMATIC_PARAMETERS: dict[str, dict[str, float]] = {
    "two_wheel": {"p1": 1.0, "p2": 1.0},
    "car": {"l": 0.5},
    "hopping": {"mass_ratio": 0.5},
    "space": {"J": 20.0, "m": 5.0, "l": 1.0},
}


def make_system(
    name: str, goal: Sequence[float] | np.ndarray | None = None, **params: object
) -> KinematicSystem:
    """Kinematic system ``name`` about ``goal`` (None: the paper's) with kinematic params."""
    try:
        cls = _CLASSES[name]
    except (KeyError, TypeError):
        raise NhInputError(
            f"unknown system {name!r}; expected one of {', '.join(SYSTEM_NAMES)}"
        ) from None
    try:
        return cls(goal, **params)  # type: ignore[arg-type]
    except TypeError as exc:
        raise NhInputError(f"{name}: bad kinematic parameters {sorted(params)}: {exc}") from None


__all__ = [
    "KINEMATIC_PARAMETERS",
    "SYSTEM_NAMES",
    "CarRobot",
    "ChainedTerms",
    "HoppingRobot",
    "KinematicSystem",
    "NhInputError",
    "SingularStateError",
    "SpaceRobot",
    "TwoWheelRobot",
    "chained_vector_field",
    "make_system",
    "wrap_angle",
]
