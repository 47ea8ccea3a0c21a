"""Executor behaviour: one wait per burst, rclpy's spin/spin_once contract, shutdown."""

from __future__ import annotations

import signal
import threading
import time

import pytest
from nh_dds_runtime.seam import (
    ExternalShutdownException,
    Node,
    SingleThreadedExecutor,
    import_message,
)
from runtime_helpers import child_env, spin_until, start_helper

Int = import_message("std_msgs/msg/Int64")


def test_burst_taken_in_one_wakeup_but_spin_once_runs_one_callback(ros) -> None:
    node = Node("burst")
    got: list[int] = []
    node.create_subscription(Int, "/burst", lambda m: got.append(m.data), 100)
    pub = node.create_publisher(Int, "/burst", 100)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    for i in range(20):
        pub.publish(Int(data=i))
    time.sleep(0.2)
    executor.spin_once(timeout_sec=1.0)
    assert got == [0]
    assert len(executor._ready) == 19  # the whole burst was taken in that one wake-up
    assert node.subscriptions[0].take_all() == []
    for _ in range(19):
        executor.spin_once(timeout_sec=0)
    assert got == list(range(20))
    executor.shutdown()


def test_guard_condition_wakes_a_blocked_spin(ros) -> None:
    node = Node("guarded")
    fired: list[float] = []
    guard = node.create_guard_condition(lambda: fired.append(time.monotonic()))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    t0 = time.monotonic()
    threading.Timer(0.2, guard.trigger).start()
    executor.spin_once(timeout_sec=5.0)
    assert fired and 0.15 <= fired[0] - t0 < 2.0
    executor.shutdown()


def test_shutdown_from_another_thread_ends_spin(ros) -> None:
    node = Node("spinner")
    node.create_timer(10.0, lambda: None)
    stopper = threading.Timer(0.2, ros.shutdown)
    stopper.start()
    t0 = time.monotonic()
    try:  # like rclpy: the global executor is shut down with the context -> spin returns
        ros.spin(node)
    except ExternalShutdownException:
        pass
    assert time.monotonic() - t0 < 3.0
    assert not ros.ok()
    stopper.join()


def test_custom_executor_raises_external_shutdown(ros) -> None:
    node = Node("custom")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    executor.spin_once(timeout_sec=0)
    stopper = threading.Timer(0.2, ros.try_shutdown)
    stopper.start()
    t0 = time.monotonic()
    with pytest.raises(ExternalShutdownException):
        executor.spin_once(timeout_sec=10.0)
    assert time.monotonic() - t0 < 3.0
    stopper.join()


def test_callback_exception_propagates(ros) -> None:
    node = Node("raiser")

    def boom() -> None:
        raise RuntimeError("boom in timer")

    node.create_timer(0.01, boom)
    with pytest.raises(RuntimeError, match="boom in timer"):
        ros.spin(node)


def test_timer_cancel_reset_and_destroy(ros) -> None:
    node = Node("timers")
    ticks: list[int] = []
    timer = node.create_timer(0.01, lambda: ticks.append(1))
    assert spin_until(ros, node, lambda: len(ticks) >= 3, 5)
    timer.cancel()
    n = len(ticks)
    spin_until(ros, node, lambda: False, 0.1)
    assert len(ticks) == n and timer.is_canceled()
    timer.reset()
    assert spin_until(ros, node, lambda: len(ticks) > n, 5)
    assert node.destroy_timer(timer)
    n = len(ticks)
    spin_until(ros, node, lambda: False, 0.1)
    assert len(ticks) == n


def test_coarse_timers_may_wait_a_tenth_of_their_period(ros) -> None:
    """The wait before a 20 ms timer may last its hint plus 2 ms (shared wake-ups); a
    2 ms timer (a control loop) gets none; the schedule itself does not move."""
    node = Node("slack")
    coarse = node.create_timer(0.02, lambda: None)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    executor.spin_once(timeout_sec=0)  # builds the wait set
    assert coarse.slack_ns == 2_000_000
    before = coarse.wait_hint_ns()
    timeout = executor._timeout_ns(None)
    after = coarse.wait_hint_ns()
    assert after + coarse.slack_ns <= timeout <= before + coarse.slack_ns
    fine = node.create_timer(0.002, lambda: None)
    assert fine.slack_ns == 0
    executor.spin_once(timeout_sec=0)
    before = fine.wait_hint_ns()
    timeout = executor._timeout_ns(None)
    assert timeout <= max(before, 0)  # the fine timer bounds the wait, without slack
    executor.shutdown()
    node.destroy_node()


def test_destroy_subscription_while_attached(ros) -> None:
    node = Node("destroyer")
    got: list[int] = []
    sub = node.create_subscription(Int, "/d", lambda m: got.append(m.data), 10)
    pub = node.create_publisher(Int, "/d", 10)
    pub.publish(Int(data=1))
    assert spin_until(ros, node, lambda: got == [1], 5)
    assert node.destroy_subscription(sub)
    pub.publish(Int(data=2))
    spin_until(ros, node, lambda: False, 0.2)
    assert got == [1] and pub.get_subscription_count() == 0
    node.destroy_node()


def test_sigterm_ends_spin_cleanly(domain_id) -> None:
    talker = start_helper("talker_node.py", ["--ros-args", "-p", "rate_hz:=50"],
                          child_env(domain_id))
    try:
        deadline = time.monotonic() + 20
        line = ""
        while time.monotonic() < deadline and "talking on" not in line:
            line = talker.stderr.readline()
        assert "talking on /chatter" in line
        talker.send_signal(signal.SIGTERM)
        out, err = talker.communicate(timeout=10)
    finally:
        talker.kill()
    assert talker.returncode == 0, err
    assert "talker: clean shutdown" in out


@pytest.mark.parametrize("hook", ["_update_gated", "_timeout_ns"])
def test_shutdown_from_a_signal_handler_inside_the_wait_preparation_is_clean(ros, hook) -> None:
    """A SIGTERM handler runs in the spinning thread between any two lines: a shutdown
    while the executor attaches conditions (CI saw AttributeError there) or computes
    its timeout must end the spin, not raise."""
    node = Node("interrupted")
    node.create_subscription(Int, "/interrupted", lambda m: None, 10)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    original = getattr(executor, hook)

    def shut_down_midway(*args):
        executor.shutdown()  # what the signal handler does
        return original(*args)

    setattr(executor, hook, shut_down_midway)
    executor.spin_once(timeout_sec=1.0)  # returns: no AttributeError, no DDSException
    assert executor._waitset is None
    node.destroy_node()
