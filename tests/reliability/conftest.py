"""Fixtures for the reliability tests: a private DDS domain per test, loopback only.

Domain ids are claimed with an exclusive ``flock`` (as in tests/runtime), so
parallel test runs on one machine never share a domain.
"""

from __future__ import annotations

import fcntl
import os
import tempfile
from collections.abc import Iterator

import pytest


@pytest.fixture(autouse=True)
def _runtime_env(monkeypatch: pytest.MonkeyPatch) -> None:
    """This runtime, confined to loopback, whatever the developer's shell says."""
    monkeypatch.setenv("NH_ROS_BACKEND", "dds")
    for var in ("CYCLONEDDS_URI", "ROS_AUTOMATIC_DISCOVERY_RANGE", "NH_DDS_NETWORK",
                "ROS_STATIC_PEERS", "NH_INTERFACE_PATH"):
        monkeypatch.delenv(var, raising=False)


def _claim_domain(start: int) -> tuple[int, int]:
    for k in range(232):
        did = 1 + (start + k) % 232
        path = os.path.join(tempfile.gettempdir(), f"nh_dds_domain_{did}.lock")
        fd = os.open(path, os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        return did, fd
    raise RuntimeError("no free DDS domain id for the test")


_counter = [0]


@pytest.fixture
def domain_id() -> Iterator[int]:
    """A DDS domain id nobody else on this machine uses during the test."""
    _counter[0] += 1
    did, fd = _claim_domain(os.getpid() * 11 + _counter[0] * 17)
    previous = os.environ.get("ROS_DOMAIN_ID")
    os.environ["ROS_DOMAIN_ID"] = str(did)
    try:
        yield did
    finally:
        if previous is None:
            os.environ.pop("ROS_DOMAIN_ID", None)
        else:
            os.environ["ROS_DOMAIN_ID"] = previous
        os.close(fd)
