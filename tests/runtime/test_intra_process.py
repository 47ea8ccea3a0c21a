"""Intra-process delivery (``nh_dds_runtime.intra_process``): a context's own samples skip
DDS yet behave as over DDS -- each once, in order, as deep as the subscription's history,
by DDS's QoS rules -- and other processes still get every sample over DDS."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator

import pytest
from nh_dds_runtime.intra_process import IntraSampleInfo, accepts, offers_intra_process
from nh_dds_runtime.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from nh_dds_runtime.seam import Duration, Node, SingleThreadedExecutor, import_message
from runtime_helpers import child_env, start_helper

Int = import_message("std_msgs/msg/Int64")
String = import_message("std_msgs/msg/String")

RELIABLE = QoSProfile(depth=100)
BEST_EFFORT = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


@pytest.fixture
def intra(ros) -> Iterator[object]:
    """This runtime's rclpy with intra-process delivery on (as the container sets it)."""
    from nh_dds_runtime.context import get_default_context

    context = get_default_context()
    context.use_intra_process_comms = True
    try:
        yield ros
    finally:
        context.use_intra_process_comms = False  # (init resets it too)


def _spin_until(executor: SingleThreadedExecutor, predicate, timeout: float = 10.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end and not predicate():
        executor.spin_once(timeout_sec=0.05)
    return bool(predicate())


def test_each_sample_arrives_once_in_order_with_its_publisher(intra) -> None:
    talker, listener = Node("talker"), Node("listener")
    got: list[tuple[int, object]] = []
    sub = listener.create_subscription(Int, "/counts", lambda m, info: got.append(
        (m.data, info)), RELIABLE)
    pub = talker.create_publisher(Int, "/counts", RELIABLE)
    executor = SingleThreadedExecutor()
    executor.add_node(talker)
    executor.add_node(listener)
    assert pub.get_subscription_count() == 1 and sub.get_publisher_count() == 1
    before = time.time_ns()
    for i in range(20):
        pub.publish(Int(data=i))
    assert _spin_until(executor, lambda: len(got) >= 20), got
    time.sleep(0.2)  # a copy over DDS would have come by now
    executor.spin_once(timeout_sec=0.1)
    assert [n for n, _ in got] == list(range(20))
    assert sub.take_all() == []  # nothing in the DDS reader: the writer ignores it
    info = got[0][1]
    assert info["publisher_gid"] == pub._gid
    assert before <= info["source_timestamp"] <= info["received_timestamp"]
    executor.shutdown()


def test_another_process_still_gets_every_sample_over_dds(intra, domain_id: int) -> None:
    node = Node("talker")
    local: list[str] = []
    node.create_subscription(String, "chatter", lambda m: local.append(m.data), RELIABLE)
    pub = node.create_publisher(String, "chatter", 10)
    listener = start_helper("listener_node.py", ["--ros-args", "-p", "expected:=5"],
                            child_env(domain_id))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        matched = _spin_until(executor, lambda: pub.get_subscription_count() == 2, 30.0)
        assert matched, f"matched {pub.get_subscription_count()} (want 1 local + 1 remote)"
        for i in range(5):
            pub.publish(String(data=f"n{i}"))
        out, err = listener.communicate(timeout=30)
    finally:
        if listener.poll() is None:
            listener.kill()
            listener.communicate()
    assert listener.returncode == 0, err
    assert [line for line in out.splitlines() if line.startswith("heard")] == [
        f"heard: n{i}" for i in range(5)]
    assert _spin_until(executor, lambda: len(local) >= 5)
    assert local == [f"n{i}" for i in range(5)]
    executor.shutdown()


def test_a_subscription_keeps_the_newest_samples_of_its_depth(intra) -> None:
    node = Node("shallow")
    got: list[int] = []
    node.create_subscription(Int, "/burst", lambda m: got.append(m.data), 3)
    pub = node.create_publisher(Int, "/burst", 10)
    for i in range(10):  # before any executor: they wait in the subscription's queue
        pub.publish(Int(data=i))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    assert _spin_until(executor, lambda: len(got) >= 3)
    executor.spin_once(timeout_sec=0.2)
    assert got == [7, 8, 9]
    executor.shutdown()


def test_qos_decides_as_over_dds(intra) -> None:
    node = Node("qos")
    reliable: list[int] = []
    best_effort: list[int] = []
    node.create_subscription(Int, "/weak", lambda m: reliable.append(m.data), RELIABLE)
    node.create_subscription(Int, "/strong", lambda m: best_effort.append(m.data),
                             BEST_EFFORT)
    weak = node.create_publisher(Int, "/weak", BEST_EFFORT)
    strong = node.create_publisher(Int, "/strong", RELIABLE)
    assert weak.get_subscription_count() == 0  # a reliable reader refuses best effort
    assert strong.get_subscription_count() == 1
    weak.publish(Int(data=1))
    strong.publish(Int(data=2))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    assert _spin_until(executor, lambda: best_effort == [2])
    executor.spin_once(timeout_sec=0.2)
    assert reliable == []


def test_a_latched_topic_reaches_a_late_local_subscriber_over_dds(intra) -> None:
    node = Node("latch")
    pub = node.create_publisher(String, "/description", LATCHED)
    assert not offers_intra_process(pub.qos_profile)
    pub.publish(String(data="old"))
    pub.publish(String(data="robot"))
    got: list[str] = []
    node.create_subscription(String, "/description", lambda m: got.append(m.data), LATCHED)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    assert _spin_until(executor, lambda: got)
    executor.spin_once(timeout_sec=0.2)
    assert got == ["robot"]  # depth 1, once


def test_timers_guards_and_threads_run_while_intra_samples_never_stop(intra) -> None:
    """A ping-pong between two nodes refills the ready queue forever (a composed lockstep
    loop): the executor still looks at its timers and guard conditions, and another
    Python thread still gets the GIL (polling DDS every 1 ms starved it: a 0.1 s
    threading.Timer ran 2-3 s late or not at all)."""
    ping, pong = Node("ping"), Node("pong")
    to_pong = ping.create_publisher(Int, "/ping", 1)
    to_ping = pong.create_publisher(Int, "/pong", 1)
    exchanged = [0]

    def bounce(pub, msg) -> None:
        exchanged[0] += 1
        pub.publish(Int(data=msg.data + 1))

    pong.create_subscription(Int, "/ping", lambda m: bounce(to_ping, m), 1)
    ping.create_subscription(Int, "/pong", lambda m: bounce(to_pong, m), 1)
    ticks: list[int] = []
    ping.create_timer(0.01, lambda: ticks.append(exchanged[0]))
    woken: list[int] = []
    guard = pong.create_guard_condition(lambda: woken.append(exchanged[0]))
    executor = SingleThreadedExecutor()
    executor.add_node(ping)
    executor.add_node(pong)
    fired: list[float] = []

    def from_thread() -> None:
        fired.append(time.monotonic() - t0)
        guard.trigger()

    to_pong.publish(Int(data=0))
    t0 = time.monotonic()
    threading.Timer(0.1, from_thread).start()
    assert _spin_until(executor, lambda: len(ticks) >= 5 and woken, 20.0), (ticks, woken)
    assert ticks[-1] > ticks[0] > 0, ticks  # the exchange went on between the ticks
    assert fired[0] < 2.0, f"the 0.1 s timer thread ran {fired[0]:.2f} s after its start"
    executor.shutdown()


def test_a_sample_published_from_another_thread_wakes_a_blocked_spin(intra) -> None:
    node = Node("woken")
    got: list[int] = []
    node.create_subscription(Int, "/late", lambda m: got.append(m.data), 10)
    pub = node.create_publisher(Int, "/late", 10)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    executor.spin_once(timeout_sec=0.05)  # the wait set is built
    threading.Timer(0.2, lambda: pub.publish(Int(data=7))).start()
    t0 = time.monotonic()
    while not got and time.monotonic() - t0 < 10.0:
        executor.spin_once(timeout_sec=10.0)
    assert got == [7]
    assert time.monotonic() - t0 < 5.0  # woken by the sample, not by the timeout
    executor.shutdown()


def test_a_destroyed_subscription_gets_nothing(intra) -> None:
    node = Node("gone")
    got: list[int] = []
    sub = node.create_subscription(Int, "/gone", lambda m: got.append(m.data), 10)
    pub = node.create_publisher(Int, "/gone", 10)
    assert pub.get_subscription_count() == 1
    node.destroy_subscription(sub)
    assert pub.get_subscription_count() == 0
    pub.publish(Int(data=1))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    executor.spin_once(timeout_sec=0.2)
    assert got == []


def test_which_profiles_take_part() -> None:
    assert offers_intra_process(RELIABLE) and offers_intra_process(BEST_EFFORT)
    assert not offers_intra_process(LATCHED)
    assert not offers_intra_process(QoSProfile(depth=1, deadline=Duration(seconds=1)))
    assert not offers_intra_process(QoSProfile(depth=1, lifespan=Duration(seconds=1)))
    assert accepts(RELIABLE, BEST_EFFORT) and not accepts(BEST_EFFORT, RELIABLE)
    assert not accepts(RELIABLE, LATCHED)
    assert not accepts(RELIABLE, QoSProfile(depth=1, deadline=Duration(seconds=1)))
    assert IntraSampleInfo(5, b"g").publication_handle is None


def test_samples_queued_with_one_executor_follow_the_node_to_the_next(intra) -> None:
    node = Node("moved")
    got: list[int] = []
    node.create_subscription(Int, "/moved", lambda m: got.append(m.data), 10)
    pub = node.create_publisher(Int, "/moved", 10)
    first, second = SingleThreadedExecutor(), SingleThreadedExecutor()
    first.add_node(node)
    pub.publish(Int(data=1))  # queued with the first executor, which never runs it
    second.add_node(node)  # moves the node: its sample goes with it
    pub.publish(Int(data=2))
    assert _spin_until(second, lambda: len(got) >= 2)
    assert got == [1, 2]
    first.spin_once(timeout_sec=0.1)
    assert got == [1, 2]  # nothing left behind in the first
    first.shutdown()
    second.shutdown()


def test_wait_for_message_hears_a_publisher_of_its_own_process(intra) -> None:
    from nh_dds_runtime.wait_for_message import wait_for_message

    node = Node("waiter")
    pub = node.create_publisher(String, "/somebody", 10)
    threading.Timer(0.3, lambda: pub.publish(String(data="hi"))).start()
    ok, msg = wait_for_message(String, node, "/somebody", time_to_wait=10.0)
    assert ok and msg.data == "hi"
