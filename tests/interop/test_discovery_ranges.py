"""Discovery ranges: a runtime node is found by real ROS 2 tools exactly when an
rclpy node with the same settings would be.

For each combination of ``ROS_AUTOMATIC_DISCOVERY_RANGE`` / ``ROS_STATIC_PEERS`` on
the publishing side and on the real ``ros2 topic echo`` side, a lone realtime
plant publishes ``/odom``. The runtime plant must be heard where it should be
(and, for the combinations run on both backends, exactly where a real rclpy
plant is heard): a regression in the runtime's Cyclone configuration shows up
here, not as "the graph is visible but no data arrives" on a user's machine.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
UNSET = None

# (publisher env, echo env, heard from the runtime, heard from rclpy or None: not run)
CASES = [
    ({"ROS_AUTOMATIC_DISCOVERY_RANGE": UNSET}, {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"},
     True, None),
    ({"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"},
     {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}, True, True),
    ({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}, {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"},
     True, True),
    ({"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": "127.0.0.1"},
     {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": "127.0.0.1"},
     True, None),
    # The one known difference (README, "Plant on the robot"): an rmw_cyclonedds SUBNET
    # participant (Cyclone 0.10) is also found by a LOCALHOST peer on the same host;
    # the runtime's (Cyclone 11, which does not send its discovery to loopback in
    # SUBNET mode) is not. Asserted both ways so that a change shows up.
    ({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}, {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"},
     False, True),
    ({"ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF"}, {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"},
     False, False),
]


def _env(ros2, backend: str, settings: dict) -> dict[str, str]:
    """The sourced Jazzy (whose setup sets ROS's own default range) with ``settings``
    applied: a value sets the variable, UNSET removes it."""
    env = ros2.env(backend)
    env.pop("ROS_STATIC_PEERS", None)
    for key, value in settings.items():
        if value is UNSET:
            env.pop(key, None)
        else:
            env[key] = value
    return env


def _heard(ros2, backend: str, pub: dict, sub: dict, timeout: float) -> tuple[bool, str]:
    """Whether real ``ros2 topic echo`` (settings ``sub``) gets /odom from a lone plant on
    ``backend`` (settings ``pub``) within ``timeout``; and what was seen."""
    plant = subprocess.Popen(
        [ros2.python, "-m", "nh_plant.plant_node", "--ros-args", "--params-file",
         str(ROOT / "src/nh_bringup/config/two_wheel.yaml"), "-p", "plant:mode:=realtime",
         "-p", "plant:expected_subscribers:=0", "-p", "plant:t_final:=0.0"],
        env=_env(ros2, backend, pub), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True)
    try:
        echo = subprocess.run(
            ["timeout", "-s", "INT", "-k", "5", str(timeout), "ros2", "topic", "echo", "--once",
             "--no-daemon", "--field", "child_frame_id", "/odom", "nav_msgs/msg/Odometry"],
            env=_env(ros2, "rclpy", sub),
            capture_output=True, text=True, timeout=timeout + 30, check=False)
    finally:
        plant.terminate()
        log = plant.communicate(timeout=30)[0]
    heard = "base_link" in echo.stdout
    return heard, f"echo: {echo.stdout!r} {echo.stderr[-500:]!r}\nplant log:\n{log[-1500:]}"


@pytest.mark.parametrize(("pub", "sub", "by_runtime", "by_rclpy"), CASES,
                         ids=[f"{'+'.join(f'{k[4:7]}={v}' for k, v in p.items())}->"
                              f"{'+'.join(f'{k[4:7]}={v}' for k, v in s.items())}"
                              for p, s, _, _ in CASES])
def test_runtime_is_heard_where_rclpy_is(ros2, pub: dict, sub: dict, by_runtime: bool,
                                         by_rclpy: bool | None) -> None:
    heard, detail = _heard(ros2, "dds", pub, sub, 25.0 if by_runtime else 8.0)
    assert heard == by_runtime, detail
    if by_rclpy is not None:
        heard, detail = _heard(ros2, "rclpy", pub, sub, 25.0 if by_rclpy else 8.0)
        assert heard == by_rclpy, detail
