"""A single-threaded executor for real rclpy whose wait costs what a wait costs.

Why not rclpy's own (measured on Jazzy, README Performance): before every wait,
rclpy's ``SingleThreadedExecutor`` gathers every entity of every node, enters each
handle through an ``ExitStack``, builds a new wait set and afterwards scans every
entity against the ready lists. The composed graph has 6 subscriptions, 4 timers,
21 parameter services and 30 QoS event handlers: ``spin_once(timeout_sec=0)`` with
nothing ready costs 350-570 us (this executor: ~150, of which ~90 are rcl's own empty
wait). Each callback then runs as a Task around a coroutine that triggers the
executor's guard condition twice, so the next wait returns at once and builds it all
again. In the composed lockstep graph that was about half of the CPU (py-spy), and
the reason the rclpy graph missed periods at 500 Hz where the runtime's did not.

:class:`LeanExecutor` keeps one wait set and its entity lists until a node or entity
is added or removed (rclpy wakes the executor's guard condition then), and takes the
messages of subscriptions and runs the callbacks of subscriptions and timers itself.
Subscriptions marked ``on_demand`` (``nh_node_tools.on_demand``) stay out of the wait
set, the lean one and rclpy's in the delegated turns (``can_execute``): their node
takes them. What else the wait finds ready -- a service request, a
client response, a user guard condition, a coroutine callback -- it serves through
rclpy's own handler for that entity (the Task rclpy's spin would run); tasks in
progress, and the QoS event handlers (incompatible QoS warnings, not in the lean
wait) every ``EVENTS_PERIOD_S``, go to rclpy's own ``spin_once``. Every callback
still runs in the spinning thread, one at a time, as with rclpy's executor.

It relies on rclpy's wait-set binding (``_rclpy.WaitSet``), the entities' handles and
a few protected members of ``rclpy.executors.Executor`` (Jazzy). Where they differ
(another distribution), :func:`make_single_threaded_executor` falls back to rclpy's
own executor; ``NH_RCLPY_EXECUTOR=stock`` asks for it (an A/B, or a suspected bug).
"""

from __future__ import annotations

import inspect
import os
import time
from collections.abc import Callable
from typing import Any

from rclpy.exceptions import InvalidHandle
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor, TimeoutObject
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription

__all__ = ["EVENTS_PERIOD_S", "LeanExecutor", "make_single_threaded_executor"]

#: how often rclpy's own spin serves the QoS event handlers (not in the lean wait: a turn
#: of rclpy's spin costs 0.35-0.6 ms in the composed graph, a warning may wait a second)
EVENTS_PERIOD_S = 1.0


def make_single_threaded_executor(logger: Any = None) -> SingleThreadedExecutor:
    """:class:`LeanExecutor` where this rclpy has what it needs, else rclpy's own."""
    if os.environ.get("NH_RCLPY_EXECUTOR", "lean").strip().lower() == "stock":
        return SingleThreadedExecutor()
    executor = LeanExecutor()
    needed = ("_guard", "_sigint_gc", "_tasks", "_context", "_cb_iter", "_make_handler",
              "_take_subscription", "_take_timer", "_take_client", "_take_service",
              "_take_guard_condition")
    missing = [name for name in needed if not hasattr(executor, name)]
    missing += [name for owner, name in ((SingleThreadedExecutor, "_spin_once_impl"),
                                         (_rclpy, "WaitSet")) if not hasattr(owner, name)]
    if not missing:
        return executor
    executor.shutdown()
    if logger is not None:
        logger.warn(f"rclpy lacks {missing}: using rclpy's own SingleThreadedExecutor")
    return SingleThreadedExecutor()


class _Plan:
    """The wait set and what its ready pointers mean, for one set of entities."""

    def __init__(self, executor: LeanExecutor) -> None:
        # handle pointer -> entity for what the lean path serves itself (plain callbacks),
        # and -> (entity, node, rclpy's take) for what it hands to rclpy's own handlers
        self.subscriptions: dict[int, Any] = {}
        self.timers: dict[int, Any] = {}
        self.delegated: dict[int, tuple[Any, Any, Any]] = {}
        subs, timers, clients, services, guards = [], [], [], [], []
        kinds = (("subscriptions", subs, self.subscriptions, executor._take_subscription),
                 ("timers", timers, self.timers, executor._take_timer),
                 ("clients", clients, None, executor._take_client),
                 ("services", services, None, executor._take_service),
                 ("guards", guards, None, executor._take_guard_condition))
        for node in executor.get_nodes():
            for attribute, found, direct, take in kinds:
                for entity in getattr(node, attribute):
                    if getattr(entity, "on_demand", False):
                        continue  # the node takes it itself (nh_node_tools.on_demand)
                    found.append(entity)
                    if direct is not None and not inspect.iscoroutinefunction(entity.callback):
                        direct[entity.handle.pointer] = entity
                    else:
                        self.delegated[entity.handle.pointer] = (entity, node, take)
        self.wake_pointer = executor._guard.handle.pointer
        guards += [executor._guard, executor._sigint_gc]
        self.entities = (subs, timers, clients, services, guards)
        self.handles = [e.handle for group in self.entities for e in group]
        self.handles.append(executor._context.handle)
        self.wait_set = _rclpy.WaitSet(len(subs), len(guards), len(timers), len(clients),
                                       len(services), 0, executor._context.handle)

    def fill(self) -> None:
        ws = self.wait_set
        subs, timers, clients, services, guards = self.entities
        ws.clear_entities()
        for sub in subs:
            ws.add_subscription(sub.handle)
        for cli in clients:
            ws.add_client(cli.handle)
        for srv in services:
            ws.add_service(srv.handle)
        for tmr in timers:
            ws.add_timer(tmr.handle)
        for gc in guards:
            ws.add_guard_condition(gc.handle)


class LeanExecutor(SingleThreadedExecutor):
    """rclpy's ``SingleThreadedExecutor`` with a cached wait set and direct callbacks
    for subscriptions and timers (module docstring)."""

    def __init__(self, *, context: Any = None) -> None:
        super().__init__(context=context)
        self._plan: _Plan | None = None
        self._events_due = 0.0
        self.delegated_turns = 0  # what rclpy's own spin or handlers served (the rest: lean)

    def can_execute(self, entity: Any) -> bool:
        """rclpy's rule, and never an on-demand subscription: rclpy's own spin (the
        delegated turns) puts in its wait set only what this allows."""
        return not getattr(entity, "on_demand", False) and super().can_execute(entity)

    def _delegate(self) -> None:
        """One turn of rclpy's own spin, without waiting (what the lean path leaves)."""
        self._cb_iter = None  # its generator would resume on an old wait's ready lists
        self.delegated_turns += 1
        super()._spin_once_impl(timeout_sec=0)

    def _run_rclpy_handler(self, entity: Any, node: Any, take: Any) -> None:
        """Serve one ready entity exactly as rclpy's spin would: its own handler (a Task
        around the take and the callback; a coroutine that awaits stays a task)."""
        if entity._executor_event or not entity.callback_group.can_execute(entity):
            return
        if take == self._take_timer and not entity.handle.is_timer_ready():
            return
        self.delegated_turns += 1
        handler = self._make_handler(entity, node, take)
        handler()
        if handler.exception() is not None:
            raise handler.exception()

    def _spin_once_impl(self, timeout_sec: float | TimeoutObject | None = None,
                        wait_condition: Callable[[], bool] = lambda: False) -> None:
        """One wait and what it found ready. rclpy's ``spin``, ``spin_once`` and
        ``spin_until_future_complete`` all come here (a future's completion wakes the
        wait through the executor's guard condition, as in rclpy)."""
        if self._is_shutdown or not self._context.ok():
            return super()._spin_once_impl(timeout_sec=0)
        if wait_condition():
            return None
        if isinstance(timeout_sec, TimeoutObject):
            timeout_sec = timeout_sec.timeout
        now = time.monotonic()
        if now >= self._events_due or any(not task.done() for task, _, _ in self._tasks):
            self._events_due = now + EVENTS_PERIOD_S
            self._plan = None  # (it also picks up what rclpy's own spin changed)
            return self._delegate()
        if self._plan is None:
            self._plan = _Plan(self)
        plan = self._plan
        # never past the next events turn: an idle spin() still reports QoS events
        wait_s = self._events_due - now
        if timeout_sec is not None and 0 <= timeout_sec < wait_s:
            wait_s = timeout_sec
        timeout_ns = int(wait_s * 1e9)
        entered = []
        try:
            for handle in plan.handles:  # kept alive (not destroyed) during the wait
                handle.__enter__()
                entered.append(handle)
            plan.fill()
            plan.wait_set.wait(timeout_ns)
            guards_ready = plan.wait_set.get_ready_entities("guard_condition")
            subs_ready = plan.wait_set.get_ready_entities("subscription")
            timers_ready = plan.wait_set.get_ready_entities("timer")
            other_ready = (plan.wait_set.get_ready_entities("service")
                           + plan.wait_set.get_ready_entities("client"))
        except InvalidHandle:  # an entity destroyed meanwhile: plan again
            self._plan = None
            return None
        finally:
            for handle in entered:
                handle.__exit__(None, None, None)
        if not self._context.ok():
            raise ExternalShutdownException()
        if self._is_shutdown:
            return None
        if plan.wake_pointer in guards_ready:
            self._plan = None  # nodes or entities changed, or a task was created
        delegated = [p for p in guards_ready if p in plan.delegated] + other_ready
        for pointer in timers_ready:
            tmr = plan.timers.get(pointer)
            if tmr is None:
                delegated.append(pointer)
                continue
            with tmr.handle:
                if not tmr.handle.is_timer_ready():  # (a cancelled timer: rcl reports it)
                    continue
                tmr.handle.call_timer()
            tmr.callback()
        for pointer in subs_ready:
            sub = plan.subscriptions.get(pointer)
            if sub is None:
                delegated.append(pointer)
                continue
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is None:
                continue
            if sub._callback_type is Subscription.CallbackType.MessageOnly:
                sub.callback(taken[0])
            else:
                sub.callback(*taken)
        for pointer in delegated:
            self._run_rclpy_handler(*plan.delegated[pointer])
        return None
