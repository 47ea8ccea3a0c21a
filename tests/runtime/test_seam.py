"""Backend selection in nh_dds_runtime.seam (each case in a fresh interpreter)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

PROBE = textwrap.dedent("""
    import sys
    import nh_dds_runtime.seam as seam
    print("BACKEND", seam.BACKEND)
    print("NODE", seam.Node.__module__)
    print("MSG", seam.import_message("std_msgs/msg/String").__module__)
    print("CYCLONE", "cyclonedds" in sys.modules)
""")


def _stub_rclpy(root: Path) -> None:
    """A minimal package tree that looks like rclpy + std_msgs to the seam."""
    modules = {
        "rclpy/__init__.py": "def init(*, args=None, context=None, domain_id=None): pass\n",
        "rclpy/executors.py": (
            "class ExternalShutdownException(Exception): pass\n"
            "class SingleThreadedExecutor: pass\n"
            "class MultiThreadedExecutor: pass\n"
        ),
        "rclpy/utilities.py": "def remove_ros_args(args=None): return list(args or [])\n",
        "rclpy/clock.py": "class Clock: pass\nclass ClockType: pass\n",
        "rclpy/duration.py": "class Duration: pass\n",
        "rclpy/node.py": "class Node:\n    STUB = True\n",
        "rclpy/parameter.py": "class Parameter: pass\n",
        "rclpy/qos.py": (
            "class DurabilityPolicy: pass\nclass HistoryPolicy: pass\n"
            "class QoSProfile: pass\nclass ReliabilityPolicy: pass\n"
            "qos_profile_sensor_data = object()\nqos_profile_system_default = object()\n"
        ),
        "rclpy/time.py": "class Time: pass\n",
        "std_msgs/__init__.py": "",
        "std_msgs/msg/__init__.py": "class String:\n    pass\n",
    }
    for rel, text in modules.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def _probe(env_extra: dict[str, str], pythonpath: Path | None = None):
    env = {k: v for k, v in os.environ.items() if k != "NH_ROS_BACKEND"}
    env.update(env_extra)
    paths = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    if pythonpath is not None:
        paths.insert(0, str(pythonpath))
    env["PYTHONPATH"] = os.pathsep.join(paths)
    return subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True,
                          text=True, timeout=60)


@pytest.fixture(scope="module")
def stub_dir(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("stub_rclpy")
    _stub_rclpy(root)
    return root


def test_auto_picks_real_rclpy_when_importable(stub_dir: Path) -> None:
    result = _probe({}, stub_dir)
    assert result.returncode == 0, result.stderr
    assert "BACKEND rclpy" in result.stdout
    assert "NODE rclpy.node" in result.stdout
    assert "MSG std_msgs.msg" in result.stdout
    assert "CYCLONE False" in result.stdout  # the rclpy path never touches cyclonedds


def test_auto_without_rclpy_uses_dds() -> None:
    result = _probe({})
    assert result.returncode == 0, result.stderr
    assert "BACKEND dds" in result.stdout and "NODE nh_dds_runtime.node" in result.stdout


def test_forced_dds_ignores_rclpy(stub_dir: Path) -> None:
    result = _probe({"NH_ROS_BACKEND": "dds"}, stub_dir)
    assert "BACKEND dds" in result.stdout, result.stderr


def test_forced_rclpy_fails_clearly_when_missing() -> None:
    result = _probe({"NH_ROS_BACKEND": "rclpy"})
    assert result.returncode != 0
    assert "NH_ROS_BACKEND=rclpy but rclpy cannot be imported" in result.stderr


def test_broken_rclpy_falls_back_with_warning(tmp_path: Path) -> None:
    (tmp_path / "rclpy").mkdir()
    (tmp_path / "rclpy" / "__init__.py").write_text(
        "raise ImportError('libpython3.12.so: cannot open shared object file')\n")
    result = _probe({}, tmp_path)
    assert "BACKEND dds" in result.stdout, result.stderr
    assert "rclpy is installed but failed to import" in result.stderr


def test_unknown_backend_value() -> None:
    result = _probe({"NH_ROS_BACKEND": "zenoh"})
    assert result.returncode != 0 and "NH_ROS_BACKEND='zenoh' is not one of" in result.stderr
