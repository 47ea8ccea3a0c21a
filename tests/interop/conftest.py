"""A real ROS 2 Jazzy for the interop tests, or one line saying why there is none.

``ros2`` (session fixture) sources a Jazzy with ``scripts/ros2_jazzy.sh``: the one
already sourced (a ROS machine), ``/opt/ros/jazzy``, or the shared minimal build
(installed on first use), and builds ``ros2_ws`` against it with colcon. Every
test in this directory uses it; without any Jazzy they all skip with the script's
reason. Child processes get the sourced environment plus this test's private
domain and loopback-only discovery (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``),
so real ROS tools and runtime nodes see each other and nothing else.
"""

from __future__ import annotations

import os
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@dataclass
class Ros2:
    """The sourced Jazzy environment (a dict) and helpers to run real ROS programs."""

    base_env: dict[str, str]
    domain: int = 0

    def env(self, backend: str = "rclpy", **extra: str) -> dict[str, str]:
        """Environment for a child: the sourced Jazzy, the test's domain, loopback only,
        and ``NH_ROS_BACKEND`` for project nodes (``rclpy`` or ``dds``)."""
        env = dict(self.base_env)
        env.update(ROS_DOMAIN_ID=str(self.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                   NH_ROS_BACKEND=backend, PYTHONUNBUFFERED="1")
        for var in ("CYCLONEDDS_URI", "ROS_STATIC_PEERS", "NH_DDS_NETWORK"):
            env.pop(var, None)
        env.update(extra)
        return env

    def run(self, cmd: list[str] | str, timeout: float = 60.0, check: bool = True,
            **extra: str) -> subprocess.CompletedProcess:
        """Run a command (a list, or a bash line) in the sourced environment."""
        shell = isinstance(cmd, str)
        proc = subprocess.run(["bash", "-c", cmd] if shell else cmd, env=self.env(**extra),
                              capture_output=True, text=True, timeout=timeout)
        if check and proc.returncode != 0:
            raise AssertionError(f"{cmd!r} exited {proc.returncode}\nstdout:\n{proc.stdout}\n"
                                 f"stderr:\n{proc.stderr}")
        return proc

    def popen(self, cmd: list[str], backend: str = "rclpy", **kwargs) -> subprocess.Popen:
        return subprocess.Popen(cmd, env=self.env(backend), stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True, **kwargs)

    def run_graph(self, run) -> dict:  # noqa: ANN001 - nh_bringup.graph_config.GraphRun
        """Run a graph with the runner itself inside the sourced Jazzy (its children
        inherit it); fails the test with the summary when the run fails."""
        import json

        from nh_bringup.graph_supervisor import run_graph

        saved = dict(os.environ)
        os.environ.clear()
        os.environ.update(self.env())
        try:
            code, summary = run_graph(run)
        finally:
            os.environ.clear()
            os.environ.update(saved)
        assert code == 0, json.dumps(summary, indent=1)
        return summary

    @property
    def python(self) -> str:
        """The project's interpreter: imports rclpy from the sourced Jazzy (numpy 2.x)."""
        import sys

        return sys.executable

    @property
    def workspace(self) -> Path:
        return ROOT / "ros2_ws"


_cached: dict[str, object] = {}


def _source() -> dict[str, str] | str:
    if "env" not in _cached:
        from nh_bringup.graph_environment import script_environment

        env = {k: v for k, v in os.environ.items() if k != "NH_ROS_BACKEND"}
        _cached["env"] = script_environment(env)
    return _cached["env"]  # type: ignore[return-value]


@pytest.fixture(scope="session")
def ros2_session() -> Ros2:
    env = _source()
    if isinstance(env, str):
        pytest.skip(f"no real ROS 2 Jazzy: {env}")
    return Ros2(base_env=env)


@pytest.fixture
def ros2(ros2_session: Ros2, domain_id: int) -> Iterator[Ros2]:
    """The real Jazzy on this test's private DDS domain."""
    yield Ros2(base_env=ros2_session.base_env, domain=domain_id)
