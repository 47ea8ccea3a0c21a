"""Helpers shared by the runtime tests (child processes, spinning until a condition)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent


def child_env(domain_id: int, **extra: str) -> dict[str, str]:
    env = dict(os.environ)
    env.update({"ROS_DOMAIN_ID": str(domain_id), "NH_ROS_BACKEND": "dds",
                "PYTHONUNBUFFERED": "1"})
    env.update(extra)
    return env


def start_helper(script: str, args: list[str], env: dict[str, str]) -> subprocess.Popen:
    """Start ``tests/runtime/<script>`` with this interpreter."""
    return subprocess.Popen(
        [sys.executable, str(HERE / script), *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def spin_until(
    rclpy: Any, node: Any, predicate: Callable[[], Any], timeout: float = 10.0
) -> bool:
    """Spin ``node`` until ``predicate()`` is true or ``timeout`` seconds pass."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        rclpy.spin_once(node, timeout_sec=0.05)
    return bool(predicate())
