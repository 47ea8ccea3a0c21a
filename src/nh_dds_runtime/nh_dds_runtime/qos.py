"""QoS profiles (rclpy API) and their explicit mapping to Cyclone DDS QoS.

Every policy that matters for matching a Jazzy endpoint is set explicitly, the way
rmw_cyclonedds does it; nothing relies on the Python binding's defaults (keep-last 1,
auto-dispose), which differ from ROS's (keep-last 10, reliable, volatile).
"""

from __future__ import annotations

from enum import IntEnum
from typing import Any

from cyclonedds.qos import Policy, Qos
from cyclonedds.util import duration

from .clock import Duration

__all__ = [
    "DurabilityPolicy",
    "HistoryPolicy",
    "InvalidQoSProfileException",
    "LivelinessPolicy",
    "QoSProfile",
    "ReliabilityPolicy",
    "dds_qos",
    "for_services",
    "profile_from_dds",
    "qos_profile_parameter_events",
    "qos_profile_parameters",
    "qos_profile_sensor_data",
    "qos_profile_services_default",
    "qos_profile_system_default",
    "as_profile",
]

# A reliable writer blocks at most this long when its history is full. rmw_cyclonedds
# uses infinity; a bound keeps a 500 Hz loop alive if a reader stalls (it is not part of
# QoS matching, so interop is unaffected).
MAX_BLOCKING_TIME_NS = 100_000_000


class HistoryPolicy(IntEnum):
    SYSTEM_DEFAULT = 0
    KEEP_LAST = 1
    KEEP_ALL = 2
    UNKNOWN = 3


class ReliabilityPolicy(IntEnum):
    SYSTEM_DEFAULT = 0
    RELIABLE = 1
    BEST_EFFORT = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4


class DurabilityPolicy(IntEnum):
    SYSTEM_DEFAULT = 0
    TRANSIENT_LOCAL = 1
    VOLATILE = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4


class LivelinessPolicy(IntEnum):
    SYSTEM_DEFAULT = 0
    AUTOMATIC = 1
    MANUAL_BY_TOPIC = 3
    UNKNOWN = 4
    BEST_AVAILABLE = 5


class InvalidQoSProfileException(Exception):
    """Raised when constructing a QoSProfile with invalid arguments."""

    def __init__(self, *args: Any) -> None:
        Exception.__init__(self, "Invalid QoSProfile", *args)


_UNSPECIFIED = Duration()
_FIELDS = (
    "history",
    "depth",
    "reliability",
    "durability",
    "lifespan",
    "deadline",
    "liveliness",
    "liveliness_lease_duration",
    "avoid_ros_namespace_conventions",
)


class QoSProfile:
    """rclpy.qos.QoSProfile: unspecified policies take rmw's defaults (reliable, volatile)."""

    __slots__ = tuple(f"_{f}" for f in _FIELDS)

    def __init__(self, **kwargs: Any) -> None:
        unknown = set(kwargs) - set(_FIELDS)
        if unknown:
            raise TypeError(f"Invalid arguments passed to QoSProfile: {sorted(unknown)}")
        if "history" not in kwargs:
            if "depth" not in kwargs:
                raise InvalidQoSProfileException("History and/or depth settings are required.")
            kwargs["history"] = HistoryPolicy.KEEP_LAST
        self.history = kwargs["history"]
        if self.history == HistoryPolicy.KEEP_LAST and "depth" not in kwargs:
            raise InvalidQoSProfileException("History set to KEEP_LAST without a depth setting.")
        self.depth = kwargs.get("depth", 10)
        self.reliability = kwargs.get("reliability", ReliabilityPolicy.RELIABLE)
        self.durability = kwargs.get("durability", DurabilityPolicy.VOLATILE)
        self.lifespan = kwargs.get("lifespan", _UNSPECIFIED)
        self.deadline = kwargs.get("deadline", _UNSPECIFIED)
        self.liveliness = kwargs.get("liveliness", LivelinessPolicy.SYSTEM_DEFAULT)
        self.liveliness_lease_duration = kwargs.get("liveliness_lease_duration", _UNSPECIFIED)
        self.avoid_ros_namespace_conventions = kwargs.get("avoid_ros_namespace_conventions", False)

    def __setattr__(self, name: str, value: Any) -> None:
        enum = {
            "_history": HistoryPolicy,
            "_reliability": ReliabilityPolicy,
            "_durability": DurabilityPolicy,
            "_liveliness": LivelinessPolicy,
        }
        key = name if name.startswith("_") else f"_{name}"
        if key not in self.__slots__:
            raise AttributeError(f"QoSProfile has no policy '{name}'")
        if key in enum:
            value = enum[key](value)
        elif key == "_depth":
            if not isinstance(value, int) or isinstance(value, bool) or value < 0:
                raise InvalidQoSProfileException(f"depth must be a non-negative int, got {value!r}")
        elif key in ("_lifespan", "_deadline", "_liveliness_lease_duration"):
            if not isinstance(value, Duration):
                raise TypeError(f"QoSProfile.{key[1:]} must be a Duration")
        object.__setattr__(self, key, value)

    def __getattr__(self, name: str) -> Any:
        if f"_{name}" in type(self).__slots__:
            return object.__getattribute__(self, f"_{name}")
        raise AttributeError(name)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, QoSProfile):
            return NotImplemented
        return all(getattr(self, f) == getattr(other, f) for f in _FIELDS)

    def __repr__(self) -> str:
        items = ", ".join(f"{f}={getattr(self, f)!r}" for f in _FIELDS[:4])
        return f"QoSProfile({items})"


qos_profile_system_default = QoSProfile(
    history=HistoryPolicy.SYSTEM_DEFAULT,
    depth=0,
    reliability=ReliabilityPolicy.SYSTEM_DEFAULT,
    durability=DurabilityPolicy.SYSTEM_DEFAULT,
)
qos_profile_sensor_data = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=5,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
qos_profile_services_default = QoSProfile(depth=10)
qos_profile_parameters = QoSProfile(depth=1000)
qos_profile_parameter_events = QoSProfile(depth=1000)


def as_profile(qos_or_depth: QoSProfile | int) -> QoSProfile:
    """rclpy accepts an int for "keep last N, reliable, volatile" (ROS defaults)."""
    if isinstance(qos_or_depth, QoSProfile):
        return qos_or_depth
    if isinstance(qos_or_depth, int) and not isinstance(qos_or_depth, bool):
        return QoSProfile(depth=qos_or_depth)
    raise TypeError(f"qos_profile must be a QoSProfile or an int depth, got {qos_or_depth!r}")


def for_services(profile: QoSProfile) -> QoSProfile:
    """A service/client profile with BEST_AVAILABLE resolved as rmw_dds_common does for
    services (reliable, volatile, automatic liveliness): no discovery can decide it."""
    resolved = QoSProfile(**{f: getattr(profile, f) for f in _FIELDS})
    if resolved.reliability == ReliabilityPolicy.BEST_AVAILABLE:
        resolved.reliability = ReliabilityPolicy.RELIABLE
    if resolved.durability == DurabilityPolicy.BEST_AVAILABLE:
        resolved.durability = DurabilityPolicy.VOLATILE
    if resolved.liveliness == LivelinessPolicy.BEST_AVAILABLE:
        resolved.liveliness = LivelinessPolicy.AUTOMATIC
    return resolved


def _ns(d: Duration) -> int | None:
    return d.nanoseconds if d.nanoseconds > 0 else None


def profile_from_dds(qos: Qos) -> QoSProfile:
    """The QoSProfile a discovered endpoint's DDS QoS amounts to (rmw_cyclonedds'
    ``dds_qos_to_rmw_qos``); an infinite duration stays ``2**63 - 1`` ns, as rmw reports."""

    def get(policy: Any) -> Any:
        try:
            return qos[policy]
        except KeyError:
            return None

    history = get(Policy.History)
    reliability = get(Policy.Reliability)
    durability = get(Policy.Durability)
    liveliness = get(Policy.Liveliness)
    kwargs: dict[str, Any] = {}
    if isinstance(history, Policy.History.KeepLast):
        kwargs.update(history=HistoryPolicy.KEEP_LAST, depth=int(history.depth))
    elif history is not None:
        kwargs.update(history=HistoryPolicy.KEEP_ALL, depth=0)
    else:
        kwargs.update(history=HistoryPolicy.UNKNOWN, depth=0)
    kwargs["reliability"] = (ReliabilityPolicy.BEST_EFFORT
                             if reliability == Policy.Reliability.BestEffort
                             else ReliabilityPolicy.RELIABLE)
    kwargs["durability"] = (DurabilityPolicy.VOLATILE if durability in (None,
                            Policy.Durability.Volatile) else DurabilityPolicy.TRANSIENT_LOCAL)
    if isinstance(liveliness, Policy.Liveliness.ManualByTopic):
        kwargs["liveliness"] = LivelinessPolicy.MANUAL_BY_TOPIC
    else:
        kwargs["liveliness"] = LivelinessPolicy.AUTOMATIC
    lease = getattr(liveliness, "lease_duration", None)
    deadline, lifespan = get(Policy.Deadline), get(Policy.Lifespan)
    for name, value in (("liveliness_lease_duration", lease),
                        ("deadline", getattr(deadline, "deadline", None)),
                        ("lifespan", getattr(lifespan, "lifespan", None))):
        kwargs[name] = Duration(nanoseconds=int(value) if value is not None else 2**63 - 1)
    return QoSProfile(**kwargs)


def dds_qos(profile: QoSProfile, *, user_data: bytes, writer: bool,
            ignore_local: bool = False) -> Qos:
    """Cyclone DDS QoS for a ROS endpoint, following rmw_cyclonedds' create_readwrite_qos.

    BEST_AVAILABLE is resolved statically: a writer offers the strongest policies
    (reliable, transient-local), a reader requests the weakest so it matches anything.
    ``ignore_local``: the endpoint matches nothing in its own participant (an
    intra-process writer, which delivers there itself: ``intra_process``).
    """
    if profile.history == HistoryPolicy.KEEP_ALL:
        history = Policy.History.KeepAll
    else:
        history = Policy.History.KeepLast(depth=profile.depth if profile.depth > 0 else 1)

    reliability = profile.reliability
    if reliability == ReliabilityPolicy.BEST_AVAILABLE:
        reliability = ReliabilityPolicy.RELIABLE if writer else ReliabilityPolicy.BEST_EFFORT
    if reliability == ReliabilityPolicy.BEST_EFFORT:
        rel = Policy.Reliability.BestEffort
    else:  # RELIABLE and SYSTEM_DEFAULT (rmw_cyclonedds maps the latter to reliable)
        rel = Policy.Reliability.Reliable(max_blocking_time=MAX_BLOCKING_TIME_NS)

    durability = profile.durability
    if durability == DurabilityPolicy.BEST_AVAILABLE:
        durability = DurabilityPolicy.TRANSIENT_LOCAL if writer else DurabilityPolicy.VOLATILE
    policies = [
        history,
        rel,
        Policy.WriterDataLifecycle(autodispose=False),
        Policy.DataRepresentation(use_cdrv0_representation=True),
        Policy.Userdata(data=user_data),
    ]
    if durability == DurabilityPolicy.TRANSIENT_LOCAL:
        policies.append(Policy.Durability.TransientLocal)
        policies.append(
            Policy.DurabilityService(
                cleanup_delay=0,
                history=history,
                max_samples=-1,
                max_instances=-1,
                max_samples_per_instance=-1,
            )
        )
    else:
        policies.append(Policy.Durability.Volatile)

    lease = _ns(profile.liveliness_lease_duration)
    lease_ns = lease if lease is not None else duration(infinite=True)
    if profile.liveliness == LivelinessPolicy.MANUAL_BY_TOPIC:
        policies.append(Policy.Liveliness.ManualByTopic(lease_duration=lease_ns))
    else:
        policies.append(Policy.Liveliness.Automatic(lease_duration=lease_ns))
    if _ns(profile.deadline) is not None:
        policies.append(Policy.Deadline(deadline=profile.deadline.nanoseconds))
    if _ns(profile.lifespan) is not None and writer:
        policies.append(Policy.Lifespan(lifespan=profile.lifespan.nanoseconds))
    if ignore_local:
        policies.append(Policy.IgnoreLocal.Participant)
    return Qos(*policies)
