"""Where DDS traffic may go: domain id validation and the Cyclone DDS configuration.

The default keeps every packet on the loopback interface (the equivalent of
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, but stricter: rmw_cyclonedds only disables
multicast, we also select interface ``lo``), so a test or demo never talks to the LAN.
Cyclone still binds its receive sockets to 0.0.0.0; the context pins them to ``lo``
(:func:`pin_sockets_to_loopback`), so nothing arriving on another interface reaches
Cyclone's parser. Every configuration built here also bounds the sample size
(:data:`MAX_SAMPLE_SIZE`, Cyclone's ``Internal/MaxSampleSize``).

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

__all__ = [
    "MAX_SAMPLE_SIZE", "NetworkConfigError", "NetworkPlan", "domain_id_from_env",
    "pin_sockets_to_loopback", "plan_network", "udp_socket_fds",
]

MAX_DOMAIN_ID = 232
#: Largest serialized sample (bytes) Cyclone accepts or sends in every configuration the
#: runtime builds: a larger one is dropped by Cyclone's receive path (``drop_oversize``)
#: before it is reassembled, delivered or decoded. The graph's messages are < 1 KiB; the
#: largest the runtime itself sends (type descriptions, parameter lists) are a few KiB.
MAX_SAMPLE_SIZE = 1 << 20
_LIMITS_XML = f"<Internal><MaxSampleSize>{MAX_SAMPLE_SIZE}B</MaxSampleSize></Internal>"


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
        f"{_peers_xml(peers)}</Discovery>{_LIMITS_XML}"
        "</Domain></CycloneDDS>"
    )


def subnet_config(peers: list[str] | None = None) -> str:
    """rmw_cyclonedds' SUBNET range: multicast as Cyclone's default, participant indices
    (fixed unicast ports, as rmw sets them), static peers added."""
    return (
        "<CycloneDDS><Domain id='any'><Discovery><ParticipantIndex>auto</ParticipantIndex>"
        f"<MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>{_peers_xml(peers or [])}"
        f"</Discovery>{_LIMITS_XML}</Domain></CycloneDDS>"
    )


def _off_config() -> str:
    # rmw_cyclonedds' OFF range: no multicast, no peers, a per-process domain tag.
    return (
        "<CycloneDDS><Domain id='any'>"
        "<General><AllowMulticast>false</AllowMulticast></General>"
        "<Discovery><ParticipantIndex>none</ParticipantIndex>"
        f"<Tag>ros_discovery_off_{os.getpid()}</Tag></Discovery>{_LIMITS_XML}"
        "</Domain></CycloneDDS>"
    )


def _interface_config(name: str) -> str:
    attr = "address" if any(c in name for c in ".:") else "name"
    return (
        "<CycloneDDS><Domain id='any'><General><Interfaces>"
        f"<NetworkInterface {attr}={quoteattr(name)}/>"
        f"</Interfaces></General>{_LIMITS_XML}</Domain></CycloneDDS>"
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


def udp_socket_fds() -> set[int]:
    """The file descriptors of this process that are sockets (Linux ``/proc``; else empty)."""
    out = set()
    try:
        names = os.listdir("/proc/self/fd")
    except OSError:
        return out
    for name in names:
        try:
            if os.readlink(f"/proc/self/fd/{name}").startswith("socket:"):
                out.add(int(name))
        except OSError:
            continue
    return out


def pin_sockets_to_loopback(fds: set[int]) -> tuple[int, list[str]]:
    """Restrict the wildcard-bound UDP sockets among ``fds`` to interface ``lo``.

    Cyclone DDS 11.0.1 binds its unicast (and multicast) *receive* sockets to 0.0.0.0
    whatever the interface selection (``ddsi_udp.c``: ``bind_to_any`` for
    ``DDSI_TRAN_QOS_RECV_UC``; no option changes it), so a packet from another host sent
    to any of this host's addresses would reach its RTPS parser. ``SO_BINDTODEVICE``
    ``lo`` on those sockets (allowed unprivileged on Linux >= 5.7 for a socket not yet
    bound to a device) makes the kernel deliver to them only what arrives on ``lo``:
    this host's own traffic. Returns (sockets pinned, errors)."""
    import socket

    pinned, errors = 0, []
    opt = getattr(socket, "SO_BINDTODEVICE", 25)
    for fd in sorted(fds):
        try:
            sock = socket.socket(fileno=os.dup(fd))
        except OSError:
            continue
        try:
            if sock.type != socket.SOCK_DGRAM or sock.family not in (
                    socket.AF_INET, socket.AF_INET6):
                continue
            if sock.getsockname()[0] not in ("0.0.0.0", "::"):
                continue  # Cyclone's transmit socket: bound to 127.0.0.1 already
            try:
                sock.setsockopt(socket.SOL_SOCKET, opt, b"lo\0")
                pinned += 1
            except OSError as exc:
                errors.append(f"port {sock.getsockname()[1]}: {exc.strerror or exc}")
        finally:
            sock.close()
    return pinned, errors
