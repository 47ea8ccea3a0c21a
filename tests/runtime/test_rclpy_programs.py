"""Stock rclpy programs on the runtime, unchanged, through ``nh_dds_runtime.rclpy_shim``.

* ros2/examples (jazzy): topics, services, guard conditions, executors, from the fetched
  mirror (skipped, with one line, where there is none: a fresh CI clone);
* rclpy_programs/: the project's own programs on the same API surface (always run);
* the import hook itself, and in-process checks of executors, groups and tasks.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest
from rclpy_examples import (
    PROGRAMS,
    SHIM,
    Program,
    extract_examples,
    mirror_missing,
    normalize,
    stamps,
)
from runtime_helpers import child_env

SHIM_DIR = Path(__file__).resolve().parents[2] / "src/nh_dds_runtime/nh_dds_runtime/shim"


# --------------------------------------------------------------------------- the hook

IMPORTS = textwrap.dedent("""
    from example_interfaces.srv import AddTwoInts
    import rclpy
    import rclpy.executors
    from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
    from rclpy.clock import Clock, ClockType
    from rclpy.duration import Duration
    from rclpy.exceptions import ParameterNotDeclaredException, ROSInterruptException
    from rclpy.executors import (ExternalShutdownException, MultiThreadedExecutor,
                                 SingleThreadedExecutor)
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
    from rclpy.task import Future, Task
    from rclpy.time import Time
    from rclpy.timer import Rate
    from rclpy.wait_for_message import wait_for_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    from std_srvs.srv import SetBool, Trigger
    assert rclpy.__nh_dds_runtime__ and rclpy.executors is sys.modules['rclpy.executors']
    assert AddTwoInts.Request(a=1, b=2).b == 2 and SetBool.Response().success is False
    assert String(data='x').data == 'x' and JointState().name == []
    for missing in ('rclpy.action', 'example_interfaces.action', 'rclpy.qos_event'):
        try:
            __import__(missing)
        except ModuleNotFoundError as exc:
            print(missing, '->', exc)
    try:
        from std_msgs.msg import NoSuchType  # noqa: F401
    except ImportError as exc:
        print('NoSuchType ->', type(exc).__name__)
    print('imports ok')
""")


def test_shim_serves_rclpy_and_interfaces(tmp_path, domain_id) -> None:
    prog = tmp_path / "imports.py"
    prog.write_text("import sys\n" + IMPORTS)
    proc = subprocess.run([*SHIM, str(prog)], env=child_env(domain_id), capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "imports ok" in out
    assert "rclpy.action -> rclpy.action is not supported by nh_dds_runtime" in out
    assert "example_interfaces.action -> example_interfaces.action is not supported" in out
    assert "rclpy.qos_event -> rclpy.qos_event is not provided by nh_dds_runtime" in out
    assert "NoSuchType -> InterfaceError" in out


def test_sitecustomize_on_pythonpath(domain_id) -> None:
    """``PYTHONPATH=<shim>``: a program importing a message package before rclpy."""
    code = ("from std_msgs.msg import String\nimport rclpy\n"
            "print(rclpy.__nh_dds_runtime__, String.__module__)")
    env = child_env(domain_id, PYTHONPATH=str(SHIM_DIR))
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["True", "std_msgs.msg"]


def test_a_real_rclpy_is_not_shadowed_unless_asked(tmp_path, domain_id) -> None:
    fake = tmp_path / "ros" / "rclpy"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text("REAL = True\n")
    prog = tmp_path / "which.py"
    prog.write_text("import rclpy\nprint('real' if getattr(rclpy, 'REAL', False) else "
                    "'runtime')\n")
    env = child_env(domain_id, PYTHONPATH=str(tmp_path / "ros"))
    proc = subprocess.run([*SHIM, str(prog)], env=env, capture_output=True, text=True,
                          timeout=60)
    assert proc.stdout.strip() == "real", proc.stderr
    assert "a real rclpy is importable: using it" in proc.stderr
    for forced in ([*SHIM, "--force", str(prog)], [*SHIM, str(prog)]):
        extra = {} if "--force" in forced else {"NH_RCLPY_SHIM": "1"}
        proc = subprocess.run(forced, env=dict(env, **extra), capture_output=True, text=True,
                              timeout=60)
        assert proc.stdout.strip() == "runtime", proc.stderr
    site = subprocess.run([sys.executable, str(prog)], capture_output=True, text=True,
                          env=dict(env, PYTHONPATH=f"{SHIM_DIR}:{tmp_path / 'ros'}"),
                          timeout=60)
    assert site.stdout.strip() == "real", site.stderr


# --------------------------------------------------------------------------- own programs


def _shim(script: str | Path, *args: str) -> list[str]:
    return [*SHIM, str(script), *args]


def test_talker_and_listener_programs(domain_id) -> None:
    env = child_env(domain_id)
    listener = Program(_shim(PROGRAMS / "listener.py"), env)
    talker = Program(_shim(PROGRAMS / "talker.py"), env)
    try:
        assert talker.finish(60) and talker.proc.returncode == 0, talker.describe()
        listener.finish(60)
        assert listener.proc.returncode == 0, listener.describe()
    finally:
        talker.interrupt()
        listener.interrupt()
    assert normalize(talker.output) == [
        f'[INFO] [program_talker]: Publishing: "Hello World: {i}"' for i in range(5)]
    assert normalize(listener.output) == [
        '[INFO] [program_listener]: wait_for_message: True "Hello World: 0"',
        *(f'[INFO] [program_listener]: I heard: "Hello World: {i}"' for i in range(1, 5)),
        "[INFO] [program_listener]: heard 5 messages",
    ]


SERVICE_CLIENT_LINES = [
    "[INFO] [program_adder_client]: spin_until_future_complete: 2 + 3 = 5",
    "[INFO] [program_adder_client]: coroutine timer: 40 + 2 = 42",
    "[INFO] [program_adder_client]: create_task: (5 + 6) * 2 = 22",
]


def test_service_programs(domain_id) -> None:
    env = child_env(domain_id)
    server = Program(_shim(PROGRAMS / "add_two_ints_server.py"), env)
    try:
        client = Program(_shim(PROGRAMS / "add_two_ints_client.py"), env)
        client.finish(60)
        assert client.proc.returncode == 0, client.describe()
        assert server.wait_for("a: 11 b: 11", 10), server.describe()
    finally:
        server.interrupt()
    assert server.proc.returncode == 0, server.describe()
    assert [line for line in normalize(client.output)
            if "waiting again" not in line] == SERVICE_CLIENT_LINES
    assert normalize(server.output) == [
        f"[INFO] [program_adder]: Incoming request a: {a} b: {b}"
        for a, b in ((2, 3), (40, 2), (5, 6), (11, 11))]


EXECUTOR_DEMO_LINES = [
    "exclusive group overlapped: False",
    "reentrant group overlapped: True",
    "guard callback ran in the spinning thread: True",
    "timer cancel/reset: True True True True",
    "rate slept 3 times: True",
    "custom executor ran a custom group: True True",
]


def test_executors_demo_program(domain_id) -> None:
    demo = Program(_shim(PROGRAMS / "executors_demo.py"), child_env(domain_id))
    demo.finish(120)
    assert demo.proc.returncode == 0, demo.describe()
    assert normalize(demo.output) == EXECUTOR_DEMO_LINES


# --------------------------------------------------------------------------- ros2/examples


@pytest.fixture(scope="module")
def examples(tmp_path_factory) -> Path:
    reason = mirror_missing()
    if reason:
        pytest.skip(reason)
    return extract_examples(tmp_path_factory.mktemp("ros2_examples"))


TOPIC_PAIRS = [
    ("publisher_member_function", "subscriber_member_function"),
    ("publisher_local_function", "subscriber_lambda"),
    ("publisher_old_school", "subscriber_old_school"),
]


@pytest.mark.parametrize(("publisher", "subscriber"), TOPIC_PAIRS)
def test_stock_topic_examples(examples, domain_id, publisher, subscriber) -> None:
    env = child_env(domain_id)
    topics = examples / "topics"
    sub = Program(_shim(topics / f"minimal_subscriber/examples_rclpy_minimal_subscriber/"
                        f"{subscriber}.py"), env)
    pub = Program(_shim(topics / f"minimal_publisher/examples_rclpy_minimal_publisher/"
                        f"{publisher}.py"), env)
    try:
        heard = sub.wait_for('I heard: "Hello World: 3"', 30)
    finally:
        pub_out, sub_out = pub.interrupt(), sub.interrupt()
    assert heard, f"{sub.describe()}\n{pub.describe()}"
    published = [line for line in normalize(pub_out) if "Publishing" in line]
    assert published[:4] == [
        f'[INFO] [minimal_publisher]: Publishing: "Hello World: {i}"' for i in range(4)]
    got = [line for line in normalize(sub_out) if "I heard" in line]
    first = int(got[0].rsplit(" ", 1)[1].strip('"'))
    assert got == [f'[INFO] [minimal_subscriber]: I heard: "Hello World: {i}"'
                   for i in range(first, first + len(got))]


CLIENTS = ["client", "client_async", "client_async_callback", "client_async_member_function"]


@pytest.mark.parametrize("service", ["service", "service_member_function"])
def test_stock_service_examples(examples, domain_id, service) -> None:
    env = child_env(domain_id)
    base = examples / "services"
    server = Program(_shim(base / f"minimal_service/examples_rclpy_minimal_service/"
                           f"{service}.py"), env)
    clients = CLIENTS if service == "service_member_function" else CLIENTS[:1]
    try:
        for name in clients:
            client = Program(_shim(base / f"minimal_client/examples_rclpy_minimal_client/"
                                   f"{name}.py"), env)
            client.finish(60)
            assert client.proc.returncode == 0, client.describe()
            lines = [line for line in normalize(client.output) if "waiting again" not in line]
            node = "minimal_client_async" if "async" in name and "callback" not in name else (
                "minimal_client")
            assert lines == [f"[INFO] [{node}]: Result of add_two_ints: for 41 + 1 = 42"], (
                client.describe())
    finally:
        out = server.interrupt()
    assert normalize(out).count("a: 41 b: 1") == len(clients), server.describe()
    assert normalize(out).count("[INFO] [minimal_service]: Incoming request") == len(clients)


GUARD_LINES = [
    "[INFO] [demo_guard_condition]: waiting for 'spin_once' to finish...",
    "[INFO] [demo_guard_condition]: timer callback triggered guard condition",
    "[INFO] [demo_guard_condition]: ...'spin_once' finished!",
    "[INFO] [demo_guard_condition]: waiting for 'spin_once' to finish...",
    "[INFO] [demo_guard_condition]: guard callback called shutdown",
    "[INFO] [demo_guard_condition]: ...'spin_once' finished!",
]


def test_stock_guard_condition_example(examples, domain_id) -> None:
    prog = Program(_shim(examples / "guard_conditions/examples_rclpy_guard_conditions/"
                         "trigger_guard_condition.py"), child_env(domain_id))
    prog.finish(60)
    assert prog.proc.returncode == 0, prog.describe()
    assert normalize(prog.output) == GUARD_LINES


def _executor_example(examples: Path, module: str, env: dict) -> Program:
    return Program([*SHIM, "-m", f"examples_rclpy_executors.{module}"], env,
                   cwd=examples / "executors")


@pytest.mark.parametrize("module", ["composed", "callback_group", "custom_executor"])
def test_stock_executor_examples(examples, domain_id, module) -> None:
    prog = _executor_example(examples, module, child_env(domain_id))
    try:
        ok = prog.wait_for('I heard: "Hello World: 2"', 30)
    finally:
        out = prog.interrupt()
    assert ok, prog.describe()
    lines = normalize(out)
    talker = "double_talker" if module == "callback_group" else "talker"
    for i in range(3):
        assert f'[INFO] [{talker}]: Publishing: "Hello World: {i}"' in lines
        assert f'[INFO] [listener]: I heard: "Hello World: {i}"' in lines
    if module == "callback_group":  # timers of 1 s and 0.5 s in one exclusive group
        times = stamps(out, "Publishing")
        assert len(times) >= 3 and times[2] - times[1] < 0.1, out


def test_stock_executor_talker_listener(examples, domain_id) -> None:
    env = child_env(domain_id)
    listener = _executor_example(examples, "listener", env)
    talker = _executor_example(examples, "talker", env)
    try:
        ok = listener.wait_for('I heard: "Hello World: 2"', 30)
    finally:
        talker.interrupt()
        listener.interrupt()
    assert ok, f"{listener.describe()}\n{talker.describe()}"
    assert talker.proc.returncode == 0 and listener.proc.returncode == 0  # Ctrl-C is caught


def test_stock_custom_callback_group_example(examples, domain_id) -> None:
    """The token bucket: ten tokens (plus the refills meanwhile) spent at the timer's
    0.1 s, then one publication per refill (0.5 s)."""
    prog = _executor_example(examples, "custom_callback_group", child_env(domain_id))
    try:
        ok = prog.wait_for(lambda out: len(stamps(out, "Publishing")) >= 16, 30)
    finally:
        out = prog.interrupt()
    assert ok, prog.describe()
    times = stamps(out, "Publishing")
    gaps = [b - a for a, b in zip(times, times[1:], strict=False)]
    assert max(gaps[:9]) < 0.25 and min(gaps[13:15]) > 0.3, gaps


# --------------------------------------------------------------------------- in process


def test_wait_for_message_times_out_and_receives(ros) -> None:
    from nh_dds_runtime.seam import Node, import_message
    from nh_dds_runtime.wait_for_message import wait_for_message

    string = import_message("std_msgs/msg/String")
    node = Node("waiter")
    start = time.monotonic()
    assert wait_for_message(string, node, "nobody", time_to_wait=0.3) == (False, None)
    assert 0.25 < time.monotonic() - start < 3.0
    assert node.subscriptions == []  # the temporary subscription is gone
    pub = node.create_publisher(string, "somebody", 10)
    threading.Timer(0.3, lambda: pub.publish(string(data="hi"))).start()
    ok, msg = ros.wait_for_message(string, node, "somebody", time_to_wait=10.0)
    assert ok and msg.data == "hi"


def test_multithreaded_executor_reraises_callback_errors(ros) -> None:
    from nh_dds_runtime.seam import MultiThreadedExecutor, Node

    node = Node("raiser")

    def boom() -> None:
        raise ValueError("from a worker")

    node.create_timer(0.01, boom)
    executor = MultiThreadedExecutor(num_threads=2)
    executor.add_node(node)
    with pytest.raises(ValueError, match="from a worker"):
        end = time.monotonic() + 5
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
    executor.shutdown()


def test_coroutine_holds_an_exclusive_group(ros) -> None:
    """As in rclpy: a coroutine awaiting a client in the same mutually exclusive group
    keeps the response from being handled (the reason for the reentrant group in
    ros2/examples' client_async_callback.py); with a reentrant client it completes."""
    from nh_dds_runtime.callback_groups import ReentrantCallbackGroup
    from nh_dds_runtime.seam import Node, SingleThreadedExecutor, import_service

    srv_type = import_service("example_interfaces/srv/AddTwoInts")
    server, user = Node("exclusive_server"), Node("exclusive_user")
    server.create_service(srv_type, "add", lambda req, res: setattr(res, "sum", req.a + req.b)
                          or res)
    results = {}
    for name, group in (("exclusive", None), ("reentrant", ReentrantCallbackGroup())):
        client = user.create_client(srv_type, "/add", callback_group=group)

        async def call(client=client, name=name) -> None:
            results[name] = (await client.call_async(srv_type.Request(a=1, b=2))).sum

        executor = SingleThreadedExecutor()
        executor.add_node(server)
        executor.add_node(user)
        assert client.wait_for_service(timeout_sec=10)
        if group is None:
            executor.create_task(call)  # a task holds no group: it completes
            end = time.monotonic() + 10
            while name not in results and time.monotonic() < end:
                executor.spin_once(timeout_sec=0.1)
            assert results.pop(name) == 3
            timer = user.create_timer(0.01, call)  # default (exclusive) group
        else:
            timer = user.create_timer(0.01, call, callback_group=group)
        end = time.monotonic() + (1.0 if group is None else 10.0)
        while name not in results and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.1)
        timer.cancel()
        executor.shutdown()
        user.destroy_client(client)
        user.destroy_timer(timer)
    assert results == {"reentrant": 3}
