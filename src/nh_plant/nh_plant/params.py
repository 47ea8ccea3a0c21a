"""Physical parameters of the four systems (the paper's values by default).

Only the plant (and the experiment harness) may read these: masses and
inertias are the "unknown dynamics" of the paper.  Each parameter set is a
frozen dataclass with

* ``as_dict()``                      plain ``{name: value}`` copy,
* ``scaled(factor, names=None)``     multiply parameters by ``factor`` (default:
                                     the inertial ones, which leaves R(x) and
                                     B(x) unchanged whenever only mass *ratios*
                                     enter them),
* ``with_errors(**rel)``             per-parameter relative error,
                                     ``p -> p (1 + rel[p])``, e.g.
                                     ``CarParams().with_errors(m=0.3, I_f=-0.3)``
                                     for "model with 30 % error" experiments.

Class attributes ``INERTIAL`` and ``KINEMATIC`` say which fields are inertial
(mass/inertia) and which are geometric/actuator constants.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from typing import ClassVar, Self

from nh_kinematics.errors import check_number

from .errors import PlantInputError


@dataclass(frozen=True)
class _Params:
    """Common behaviour: validation, dict view, scaling, relative errors."""

    SYSTEM: ClassVar[str] = ""
    INERTIAL: ClassVar[tuple[str, ...]] = ()
    KINEMATIC: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        for f in fields(self):
            value = check_number(f"{self.SYSTEM}: parameter {f.name}", getattr(self, f.name),
                                 error=PlantInputError)
            object.__setattr__(self, f.name, value)

    def as_dict(self) -> dict[str, float]:
        """Return the parameters as a plain dict (a copy)."""
        return asdict(self)

    def scaled(self, factor: float, names: tuple[str, ...] | None = None) -> Self:
        """Return a copy with the named fields (default: ``INERTIAL``) times ``factor``."""
        chosen = self.INERTIAL if names is None else names
        return self.with_errors(**{name: float(factor) - 1.0 for name in chosen})

    def with_errors(self, **relative_errors: float) -> Self:
        """Return a copy with ``p -> p * (1 + relative_errors[p])`` for each given field."""
        known = {f.name for f in fields(self)}
        changes: dict[str, float] = {}
        for name, rel in relative_errors.items():
            if name not in known:
                raise PlantInputError(
                    f"{self.SYSTEM}: unknown parameter {name!r}; expected one of {sorted(known)}"
                )
            changes[name] = getattr(self, name) * (1.0 + float(rel))
        return replace(self, **changes)


@dataclass(frozen=True)
class TwoWheelParams(_Params):
    """Two-wheel robot (20): mass m, yaw inertia J, wheel/axle constants p1, p2."""

    SYSTEM: ClassVar[str] = "two_wheel"
    INERTIAL: ClassVar[tuple[str, ...]] = ("m", "J")
    KINEMATIC: ClassVar[tuple[str, ...]] = ("p1", "p2")
    m: float = 10.0
    J: float = 10.0
    p1: float = 1.0
    p2: float = 1.0


@dataclass(frozen=True)
class CarParams(_Params):
    """Car-like robot (21): mass m, front/rear inertias I_f, I_r, wheel base l."""

    SYSTEM: ClassVar[str] = "car"
    INERTIAL: ClassVar[tuple[str, ...]] = ("m", "I_f", "I_r")
    KINEMATIC: ClassVar[tuple[str, ...]] = ("l",)
    m: float = 20.0
    I_f: float = 20.0
    I_r: float = 20.0
    l: float = 0.5


@dataclass(frozen=True)
class HoppingParams(_Params):
    """Hopping robot in flight: body inertia J about the pin, point leg mass m.

    R(x) depends only on the ratio m/J, so ``scaled`` (both by one factor)
    keeps the kinematics exact.
    """

    SYSTEM: ClassVar[str] = "hopping"
    INERTIAL: ClassVar[tuple[str, ...]] = ("J", "m")
    KINEMATIC: ClassVar[tuple[str, ...]] = ()
    J: float = 10.0
    m: float = 5.0


@dataclass(frozen=True)
class SpaceParams(_Params):
    """Space robot: vehicle inertia J, two links of length l with point masses m."""

    SYSTEM: ClassVar[str] = "space"
    INERTIAL: ClassVar[tuple[str, ...]] = ("J", "m")
    KINEMATIC: ClassVar[tuple[str, ...]] = ("l",)
    J: float = 20.0
    m: float = 5.0
    l: float = 1.0


PARAM_TYPES: dict[str, type[_Params]] = {
    "two_wheel": TwoWheelParams,
    "car": CarParams,
    "hopping": HoppingParams,
    "space": SpaceParams,
}


def default_params(name: str) -> _Params:
    """Return the paper's parameter set for system ``name``."""
    try:
        return PARAM_TYPES[name]()
    except KeyError:
        raise PlantInputError(
            f"unknown system {name!r}; expected one of {tuple(PARAM_TYPES)}"
        ) from None
