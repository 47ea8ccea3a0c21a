"""Where DDS traffic may go: domain id validation and the Cyclone DDS configuration.

The default keeps every packet on the loopback interface (the equivalent of
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, but stricter: rmw_cyclonedds only disables
multicast, we also bind to ``lo``), so a test or demo never talks to the LAN.

Selection, first match wins:
  * ``CYCLONEDDS_URI`` set by the user: used as is (Cyclone reads it itself).
  * ``NH_DDS_NETWORK``: ``localhost`` | ``subnet`` | ``off`` | an interface name or address.
  * ``ROS_AUTOMATIC_DISCOVERY_RANGE``: ``LOCALHOST`` | ``SUBNET`` | ``OFF`` | ``SYSTEM_DEFAULT``
    (with ``ROS_STATIC_PEERS`` honoured for SUBNET/LOCALHOST, as rmw does).
  * otherwise ``localhost``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

__all__ = ["NetworkConfigError", "NetworkPlan", "domain_id_from_env", "plan_network"]

MAX_DOMAIN_ID = 232


class NetworkConfigError(ValueError):
    """Bad ROS_DOMAIN_ID / discovery range / network selection."""


def domain_id_from_env(explicit: int | None = None, env: Mapping[str, str] | None = None) -> int:
    """The DDS domain: ``explicit`` if given, else ``ROS_DOMAIN_ID`` (default 0), checked."""
    env = os.environ if env is None else env
    if explicit is not None:
        value: object = explicit
        source = "domain_id"
    else:
        raw = env.get("ROS_DOMAIN_ID", "").strip()
        if not raw:
            return 0
        source = "ROS_DOMAIN_ID"
        try:
            value = int(raw, 10)
        except ValueError:
            raise NetworkConfigError(
                f"ROS_DOMAIN_ID={raw!r} is not an integer; expected 0..{MAX_DOMAIN_ID}"
            ) from None
    if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value <= MAX_DOMAIN_ID:
        raise NetworkConfigError(f"{source}={value!r} is out of range; expected 0..{MAX_DOMAIN_ID}")
    return value


@dataclass(frozen=True)
class NetworkPlan:
    """What the runtime passes to ``dds_create_domain`` (``None`` = Cyclone's own default)."""

    mode: str  # "user", "localhost", "subnet", "off", "interface", "system_default"
    config_xml: str | None

    @property
    def loopback_only(self) -> bool:
        return self.mode == "localhost"


def _peers_xml(peers: list[str]) -> str:
    if not peers:
        return ""
    return "<Peers>" + "".join(f"<Peer address={quoteattr(p)}/>" for p in peers) + "</Peers>"


def _static_peers(env: Mapping[str, str]) -> list[str]:
    return [p.strip() for p in env.get("ROS_STATIC_PEERS", "").split(";") if p.strip()]


def localhost_config(extra_peers: list[str] | None = None) -> str:
    """Loopback only: interface ``lo``, no multicast, unicast discovery to 127.0.0.1."""
    peers = ["127.0.0.1", *(extra_peers or [])]
    return (
        "<CycloneDDS><Domain id='any'>"
        "<General><Interfaces><NetworkInterface name='lo'/></Interfaces>"
        "<AllowMulticast>false</AllowMulticast></General>"
        "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
        "<MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>"
        f"{_peers_xml(peers)}</Discovery>"
        "</Domain></CycloneDDS>"
    )


def subnet_config(peers: list[str] | None = None) -> str:
    """rmw_cyclonedds' SUBNET range: multicast as Cyclone's default, participant indices
    (fixed unicast ports, as rmw sets them), static peers added."""
    return (
        "<CycloneDDS><Domain id='any'><Discovery><ParticipantIndex>auto</ParticipantIndex>"
        f"<MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>{_peers_xml(peers or [])}"
        "</Discovery></Domain></CycloneDDS>"
    )


def _off_config() -> str:
    # rmw_cyclonedds' OFF range: no multicast, no peers, a per-process domain tag.
    return (
        "<CycloneDDS><Domain id='any'>"
        "<General><AllowMulticast>false</AllowMulticast></General>"
        "<Discovery><ParticipantIndex>none</ParticipantIndex>"
        f"<Tag>ros_discovery_off_{os.getpid()}</Tag></Discovery>"
        "</Domain></CycloneDDS>"
    )


def _interface_config(name: str) -> str:
    attr = "address" if any(c in name for c in ".:") else "name"
    return (
        "<CycloneDDS><Domain id='any'><General><Interfaces>"
        f"<NetworkInterface {attr}={quoteattr(name)}/>"
        "</Interfaces></General></Domain></CycloneDDS>"
    )


def plan_network(env: Mapping[str, str] | None = None) -> NetworkPlan:
    """Decide the Cyclone configuration from the environment (see module docstring)."""
    env = os.environ if env is None else env
    if env.get("CYCLONEDDS_URI", "").strip():
        return NetworkPlan("user", None)
    choice = env.get("NH_DDS_NETWORK", "").strip()
    if choice:
        low = choice.lower()
        if low == "localhost":
            return NetworkPlan("localhost", localhost_config())
        if low == "subnet":
            return NetworkPlan("subnet", None)
        if low == "off":
            return NetworkPlan("off", _off_config())
        return NetworkPlan("interface", _interface_config(choice))
    rng = env.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "").strip().upper()
    if rng in ("", "LOCALHOST"):
        return NetworkPlan("localhost", localhost_config(_static_peers(env)))
    if rng == "SUBNET":
        return NetworkPlan("subnet", subnet_config(_static_peers(env)))
    if rng == "OFF":
        return NetworkPlan("off", _off_config())
    if rng == "SYSTEM_DEFAULT":
        return NetworkPlan("system_default", None)
    raise NetworkConfigError(
        f"ROS_AUTOMATIC_DISCOVERY_RANGE={rng!r} is not one of LOCALHOST, SUBNET, OFF, "
        "SYSTEM_DEFAULT"
    )
