"""The same rclpy programs on real rclpy and on the runtime give the same output, and
talk to each other: ros2/examples (from the fetched mirror) and rclpy_programs/.

Real rclpy: ``python PROGRAM.py`` in the sourced Jazzy. Runtime: the same file through
``python -m nh_dds_runtime.rclpy_shim --force`` (forced: a real rclpy is importable).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "runtime"))

from rclpy_examples import (  # noqa: E402
    PROGRAMS,
    SHIM,
    Program,
    extract_examples,
    mirror_missing,
    normalize,
)
from test_rclpy_programs import (  # noqa: E402
    EXECUTOR_DEMO_LINES,
    GUARD_LINES,
    SERVICE_CLIENT_LINES,
)

BACKENDS = ("rclpy", "runtime")


def _cmd(ros2, backend: str, script: Path) -> list[str]:
    if backend == "rclpy":
        return [ros2.python, str(script)]
    return [*SHIM, "--force", str(script)]


def _env(ros2, backend: str) -> dict[str, str]:
    return ros2.env("rclpy" if backend == "rclpy" else "dds")


@pytest.fixture(scope="module")
def stock(tmp_path_factory) -> Path:
    reason = mirror_missing()
    if reason:
        pytest.skip(reason)
    return extract_examples(tmp_path_factory.mktemp("ros2_examples"))


@pytest.mark.parametrize("backend", BACKENDS)
def test_executors_demo_same_on_both(ros2, backend) -> None:
    demo = Program(_cmd(ros2, backend, PROGRAMS / "executors_demo.py"), _env(ros2, backend))
    demo.finish(120)
    assert demo.proc.returncode == 0, demo.describe()
    # rclpy warns about the tasks its executor.shutdown() left behind; the runtime does not
    lines = [line for line in normalize(demo.output)
             if not line.startswith("The following exception was never retrieved")]
    assert lines == EXECUTOR_DEMO_LINES


@pytest.mark.parametrize(("talker_on", "listener_on"),
                         [("rclpy", "runtime"), ("runtime", "rclpy")])
def test_talker_listener_across_backends(ros2, talker_on, listener_on) -> None:
    listener = Program(_cmd(ros2, listener_on, PROGRAMS / "listener.py"),
                       _env(ros2, listener_on))
    talker = Program(_cmd(ros2, talker_on, PROGRAMS / "talker.py"), _env(ros2, talker_on))
    try:
        talker.finish(60)
        listener.finish(60)
    finally:
        talker.interrupt()
        listener.interrupt()
    assert talker.proc.returncode == 0, talker.describe()
    assert listener.proc.returncode == 0, listener.describe()
    assert normalize(talker.output) == [
        f'[INFO] [program_talker]: Publishing: "Hello World: {i}"' for i in range(5)]
    assert normalize(listener.output)[-1] == "[INFO] [program_listener]: heard 5 messages"


def test_service_programs_across_backends(ros2) -> None:
    probe = subprocess.run([ros2.python, "-c", "import example_interfaces.srv"],
                           env=ros2.env(), capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.skip("example_interfaces is not in this Jazzy install: AddTwoInts programs "
                    "run on the runtime only (tests/runtime/test_rclpy_programs.py)")
    for server_on, client_on in (("rclpy", "runtime"), ("runtime", "rclpy")):
        server = Program(_cmd(ros2, server_on, PROGRAMS / "add_two_ints_server.py"),
                         _env(ros2, server_on))
        try:
            client = Program(_cmd(ros2, client_on, PROGRAMS / "add_two_ints_client.py"),
                             _env(ros2, client_on))
            client.finish(60)
        finally:
            server.interrupt()
        assert client.proc.returncode == 0, client.describe()
        assert [line for line in normalize(client.output)
                if "waiting again" not in line] == SERVICE_CLIENT_LINES


@pytest.mark.parametrize("backend", BACKENDS)
def test_stock_guard_condition_same_on_both(ros2, stock, backend) -> None:
    script = stock / "guard_conditions/examples_rclpy_guard_conditions/trigger_guard_condition.py"
    prog = Program(_cmd(ros2, backend, script), _env(ros2, backend))
    prog.finish(60)
    assert prog.proc.returncode == 0, prog.describe()
    assert normalize(prog.output) == GUARD_LINES


@pytest.mark.parametrize(("publisher_on", "subscriber_on"),
                         [("rclpy", "runtime"), ("runtime", "rclpy")])
def test_stock_topics_across_backends(ros2, stock, publisher_on, subscriber_on) -> None:
    sub_script = stock / ("topics/minimal_subscriber/examples_rclpy_minimal_subscriber/"
                          "subscriber_member_function.py")
    pub_script = stock / ("topics/minimal_publisher/examples_rclpy_minimal_publisher/"
                          "publisher_member_function.py")
    sub = Program(_cmd(ros2, subscriber_on, sub_script), _env(ros2, subscriber_on))
    pub = Program(_cmd(ros2, publisher_on, pub_script), _env(ros2, publisher_on))
    try:
        heard = sub.wait_for('I heard: "Hello World: 3"', 30)
    finally:
        pub.interrupt()
        sub.interrupt()
    assert heard, f"{sub.describe()}\n{pub.describe()}"
