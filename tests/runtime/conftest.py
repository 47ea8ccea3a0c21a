"""Fixtures for the runtime tests (the private domain and loopback confinement come from
tests/conftest.py)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest


@pytest.fixture
def ros(domain_id: int) -> Iterator[object]:
    """``rclpy`` (this runtime) initialized on the test's private domain."""
    from nh_dds_runtime.seam import rclpy

    rclpy.init(args=[], domain_id=domain_id)
    try:
        yield rclpy
    finally:
        rclpy.try_shutdown()
