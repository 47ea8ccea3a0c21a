"""Private DDS domains for tests, shared by every test directory.

Domain ids are claimed with an exclusive ``flock`` on
``/tmp/nh_dds_domain_<id>.lock`` (starting from an offset derived from the
pid), so concurrent test runs on one machine never share a domain; the lock
dies with the process.
"""

from __future__ import annotations

import fcntl
import os
import tempfile

FIRST_DOMAIN, LAST_DOMAIN = 1, 232
#: Variables that would take DDS off loopback or change interfaces; tests clear them.
CONFINED = ("CYCLONEDDS_URI", "ROS_AUTOMATIC_DISCOVERY_RANGE", "NH_DDS_NETWORK",
            "ROS_STATIC_PEERS", "NH_INTERFACE_PATH")


def claim_domain(start: int) -> tuple[int, int]:
    """(domain id, lock fd) of a domain nobody else on this machine holds."""
    span = LAST_DOMAIN - FIRST_DOMAIN + 1
    for k in range(span):
        did = FIRST_DOMAIN + (start + k) % span
        path = os.path.join(tempfile.gettempdir(), f"nh_dds_domain_{did}.lock")
        fd = os.open(path, os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        return did, fd
    raise RuntimeError("no free DDS domain id for the test")


def node_env(domain: int) -> dict[str, str]:
    """Environment for child node processes: this runtime, loopback, the given domain."""
    env = {k: v for k, v in os.environ.items() if k not in CONFINED}
    env.update(NH_ROS_BACKEND="dds", ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
    return env
