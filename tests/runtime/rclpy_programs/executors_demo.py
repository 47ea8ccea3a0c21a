"""Executors and callback groups through the public rclpy API, in one process.

Prints one line per property (the test compares them with rclpy's):
  * MultiThreadedExecutor: two timers in a MutuallyExclusiveCallbackGroup never
    overlap; two in a ReentrantCallbackGroup do (each waits for the other).
  * a guard condition triggered from another thread runs its callback in the executor;
  * timer cancel / reset / is_canceled;
  * Rate.sleep() in a thread while the executor spins;
  * a custom Executor (spin_once on wait_for_ready_callbacks) with a custom group.
"""

import threading
import time

import rclpy
from rclpy.callback_groups import (
    CallbackGroup,
    MutuallyExclusiveCallbackGroup,
    ReentrantCallbackGroup,
)
from rclpy.executors import Executor, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node


class Overlap:
    """Counts how many callbacks run at once (and the most seen)."""

    def __init__(self):
        self.lock = threading.Lock()
        self.now = 0
        self.most = 0
        self.calls = 0

    def run(self, seconds, partner=None):
        with self.lock:
            self.now += 1
            self.calls += 1
            self.most = max(self.most, self.now)
        if partner is not None:
            try:
                partner.wait(timeout=seconds)
            except threading.BrokenBarrierError:
                pass
        else:
            time.sleep(seconds)
        with self.lock:
            self.now -= 1


def groups_on_multithreaded_executor():
    node = Node('program_groups')
    exclusive, reentrant = Overlap(), Overlap()
    meg, reg = MutuallyExclusiveCallbackGroup(), ReentrantCallbackGroup()
    barrier = threading.Barrier(2)
    timers = [
        node.create_timer(0.05, lambda: exclusive.run(0.03), callback_group=meg),
        node.create_timer(0.05, lambda: exclusive.run(0.03), callback_group=meg),
        node.create_timer(0.05, lambda: reentrant.run(1.0, barrier), callback_group=reg),
        node.create_timer(0.05, lambda: reentrant.run(1.0, barrier), callback_group=reg),
    ]
    executor = MultiThreadedExecutor(num_threads=4)
    executor.add_node(node)
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.1)
    for timer in timers:
        timer.cancel()
    executor.shutdown()
    node.destroy_node()
    print('exclusive group overlapped:', exclusive.most > 1, flush=True)
    print('reentrant group overlapped:', reentrant.most > 1, flush=True)


def guard_condition_and_timer_reset():
    node = Node('program_guard')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    fired = []
    guard = node.create_guard_condition(lambda: fired.append(threading.current_thread().name))
    threading.Timer(0.1, guard.trigger).start()
    end = time.monotonic() + 5.0
    while not fired and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.5)
    print('guard callback ran in the spinning thread:',
          fired == [threading.current_thread().name], flush=True)

    ticks = []
    timer = node.create_timer(0.05, lambda: ticks.append(1))
    timer.cancel()
    canceled = timer.is_canceled()
    deadline = time.monotonic() + 0.3
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    quiet = not ticks
    timer.reset()
    deadline = time.monotonic() + 5.0
    while not ticks and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    print('timer cancel/reset:', canceled, quiet, bool(ticks), not timer.is_canceled(),
          flush=True)

    rate = node.create_rate(20)
    slept = []

    def sleeper():
        for _ in range(3):
            rate.sleep()
            slept.append(time.monotonic())

    thread = threading.Thread(target=sleeper)
    thread.start()
    deadline = time.monotonic() + 5.0
    while len(slept) < 3 and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    thread.join(timeout=5.0)
    print('rate slept 3 times:', len(slept) == 3, flush=True)
    executor.shutdown()
    node.destroy_node()


class EveryOther(CallbackGroup):
    """A custom group that lets every other callback run."""

    def __init__(self):
        super().__init__()
        self.asked = 0

    def can_execute(self, entity):
        return True

    def beginning_execution(self, entity):
        self.asked += 1
        return self.asked % 2 == 1

    def ending_execution(self, entity):
        pass


class OneAtATime(Executor):
    """A custom executor in the style of rclpy's examples: only spin_once is defined."""

    def __init__(self):
        super().__init__()
        self.handled = 0

    def spin_once(self, timeout_sec=None):
        try:
            handler, entity, node = self.wait_for_ready_callbacks(timeout_sec=timeout_sec)
        except Exception:
            return
        handler()
        self.handled += 1


def custom_executor_and_group():
    node = Node('program_custom')
    ran = []
    group = EveryOther()
    timer = node.create_timer(0.02, lambda: ran.append(1), callback_group=group)
    executor = OneAtATime()
    executor.add_node(node)
    end = time.monotonic() + 5.0
    while len(ran) < 3 and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.1)
    timer.cancel()
    print('custom executor ran a custom group:', len(ran) >= 3, group.asked > len(ran),
          flush=True)
    executor.shutdown()
    node.destroy_node()


def main(args=None):
    rclpy.init(args=args)
    try:
        groups_on_multithreaded_executor()
        guard_condition_and_timer_reset()
        custom_executor_and_group()
    finally:
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
