"""The environment of nodes on the real rclpy backend: a sourced ROS 2 Jazzy.

Kept as it is where ``rclpy`` already imports; otherwise made by the repository's
``scripts/ros2_jazzy.sh`` (a Jazzy sourced, ``ros2_ws`` built and sourced), with the
runner's own domain, discovery range and backend choices kept over the script's.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

JAZZY_SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "ros2_jazzy.sh"


def rclpy_importable(env: dict[str, str]) -> bool:
    """Whether a child with this environment can import the real rclpy."""
    probe = subprocess.run([sys.executable, "-c", "import rclpy"], env=env,
                           capture_output=True, timeout=60)
    return probe.returncode == 0


def script_environment(env: dict[str, str]) -> dict[str, str] | str:
    """The environment ``scripts/ros2_jazzy.sh`` makes (a Jazzy sourced, ``ros2_ws``
    built and sourced), or the one line saying why there is none."""
    if not JAZZY_SCRIPT.exists():
        return f"{JAZZY_SCRIPT} is not there (not a repository checkout)"
    proc = subprocess.run(["bash", str(JAZZY_SCRIPT), "--quiet", "env"], env=env,
                          capture_output=True, timeout=1200)
    if proc.returncode != 0:
        why = proc.stderr.decode(errors="replace").strip().splitlines()
        return why[-1] if why else f"ros2_jazzy.sh exited {proc.returncode}"
    return dict(item.split("=", 1) for item in proc.stdout.decode().split("\0") if "=" in item)


def jazzy_environment(env: dict[str, str]) -> dict[str, str]:
    """``env`` with a real ROS 2 Jazzy sourced (for nodes on the rclpy backend).

    Kept as is when rclpy already imports (a sourced ROS machine); otherwise sourced
    through the repository's ``scripts/ros2_jazzy.sh`` (which builds ``ros2_ws``), or a
    clear error saying what to source.
    """
    if rclpy_importable(env):
        return env
    if not JAZZY_SCRIPT.exists():
        raise SystemExit("graph: --backend rclpy needs a sourced ROS 2 Jazzy "
                         "(source /opt/ros/jazzy/setup.bash and your workspace first)")
    sourced = script_environment(env)
    if isinstance(sourced, str):
        raise SystemExit(f"graph: --backend rclpy: {sourced}")
    # The runner's own choices (domain, discovery range, backend) win over the script's.
    for key in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS",
                "CYCLONEDDS_URI", "NH_ROS_BACKEND"):
        if key in env:
            sourced[key] = env[key]
        elif key in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS"):
            # Sourcing sets ROS's default range (SUBNET); the project's default stays:
            # nothing leaves localhost unless the user opted in before starting the run.
            sourced.pop(key, None)
            if key == "ROS_AUTOMATIC_DISCOVERY_RANGE":
                sourced[key] = "LOCALHOST"
    return sourced
