"""Fixtures for every test: this runtime on loopback, and a private DDS domain per test."""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest
from dds_domains import CONFINED, claim_domain

_counter = [0]


@pytest.fixture(autouse=True)
def _runtime_env(monkeypatch: pytest.MonkeyPatch) -> None:
    """This runtime, confined to loopback, whatever the developer's shell says."""
    monkeypatch.setenv("NH_ROS_BACKEND", "dds")
    for var in CONFINED:
        monkeypatch.delenv(var, raising=False)


@pytest.fixture(autouse=True, scope="session")
def _compiled_loop_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """The compiled engine's disk cache is this session's (shared by its tests, never the
    developer's ~/.cache/nh), unless NH_CACHE_DIR names one."""
    if "NH_CACHE_DIR" in os.environ:
        yield
        return
    if "PYTEST_XDIST_WORKER" in os.environ:
        # One cache for the session's workers (its temporary root): what one compiled
        # the others load (entries are written whole, named by their text's hash).
        path = tmp_path_factory.getbasetemp().parent / "nh-cache"
        path.mkdir(exist_ok=True)
    else:
        path = tmp_path_factory.mktemp("nh-cache")
    os.environ["NH_CACHE_DIR"] = str(path)
    try:
        yield
    finally:
        os.environ.pop("NH_CACHE_DIR", None)


@pytest.fixture
def domain_id() -> Iterator[int]:
    """A DDS domain id nobody else on this machine uses during the test (also exported
    as ROS_DOMAIN_ID for the test and the processes it starts)."""
    _counter[0] += 1
    did, fd = claim_domain(os.getpid() * 7 + _counter[0] * 13)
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
