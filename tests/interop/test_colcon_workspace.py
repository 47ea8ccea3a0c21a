"""The colcon workspace against a real Jazzy: what ``colcon build --symlink-install``
installs is what ROS users reach through ``ros2 pkg``, ``ros2 interface`` and
``ros2 run`` (nh_msgs through real rosidl: C, C++ and Python typesupports)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = sorted(p.parent.name for p in (ROOT / "src").glob("*/package.xml"))


def _console_scripts(pkg: str) -> set[str]:
    setup = ROOT / "src" / pkg / "setup.py"
    if not setup.exists():
        return set()
    for node in ast.walk(ast.parse(setup.read_text())):
        if isinstance(node, ast.keyword) and node.arg == "entry_points":
            entries = ast.literal_eval(node.value).get("console_scripts", [])
            return {e.split("=", 1)[0].strip() for e in entries}
    return set()


def test_every_package_is_installed(ros2) -> None:
    listed = set(ros2.run(["ros2", "pkg", "list"]).stdout.split())
    assert set(PACKAGES) <= listed, sorted(set(PACKAGES) - listed)


def test_ros2_pkg_executables_lists_every_console_script(ros2) -> None:
    out = ros2.run(["ros2", "pkg", "executables"]).stdout
    found: dict[str, set[str]] = {}
    for line in out.splitlines():
        pkg, _, exe = line.partition(" ")
        found.setdefault(pkg, set()).add(exe.strip())
    for pkg in PACKAGES:
        assert _console_scripts(pkg) == found.get(pkg, set()), pkg


@pytest.mark.parametrize("msg", sorted(p.stem for p in (ROOT / "src/nh_msgs/msg").glob("*.msg")))
def test_ros2_interface_show_gives_the_message_file(ros2, msg: str) -> None:
    shown = ros2.run(["ros2", "interface", "show", f"nh_msgs/msg/{msg}"]).stdout
    source = (ROOT / "src/nh_msgs/msg" / f"{msg}.msg").read_text()
    # Every field and constant line of the .msg appears (interface show expands
    # nested types below their field, indented).
    for line in source.splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            assert re.search(rf"^{re.escape(line)}\s*(#.*)?$", shown, flags=re.M), (line, shown)


def test_nh_msgs_has_every_typesupport(ros2) -> None:
    lib = ros2.workspace / "install" / "nh_msgs" / "lib"
    names = {p.name for p in lib.glob("libnh_msgs__*.so")}
    for support in ("rosidl_generator_c", "rosidl_typesupport_c", "rosidl_typesupport_cpp",
                    "rosidl_typesupport_introspection_c", "rosidl_typesupport_introspection_cpp",
                    "rosidl_generator_py"):
        assert f"libnh_msgs__{support}.so" in names, sorted(names)
    probe = ros2.run([ros2.python, "-c",
                      "from nh_msgs.msg import ReducedVelocityStamped as M; "
                      "from rclpy.serialization import serialize_message as s; "
                      "m = M(v_d=[1.0, 2.0], rho=0.5); print(len(s(m)))"])
    assert int(probe.stdout.strip()) > 0
