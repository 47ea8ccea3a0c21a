"""Publishers, subscriptions, timers and guard conditions of a node.

Each wraps exactly one DDS object (or none, for timers) and knows how to do its part
of the executor's work: a subscription drains its reader in one ``take``, a timer says
when it is due on its clock (monotonic for wall time, the /clock value under sim time).
"""

from __future__ import annotations

import inspect
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any

from cyclonedds.core import ReadCondition
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader

from .clock import Clock, ClockType, ROSClock
from .context import delete_entity
from .intra_process import IntraProcess, IntraSampleInfo
from .qos import HistoryPolicy, QoSProfile
from .raw_io import ANY_STATE, pad, take_all, write

__all__ = ["GuardCondition", "MessageInfo", "Publisher", "Subscription", "Timer"]


class _TopicEndpoint:
    """What a publisher and a subscription share: node, type, topic, profile and the
    handle and GUID of their one DDS writer or reader."""

    def __init__(self, node: Any, msg_type: type, topic_name: str, qos: QoSProfile,
                 entity: DataWriter | DataReader) -> None:
        self._node = node
        self.msg_type = msg_type
        self.topic_name = topic_name
        self.qos_profile = qos
        self._ref = entity._ref
        self._gid = entity.guid.bytes

    @property
    def topic(self) -> str:
        return self.topic_name


class Publisher(_TopicEndpoint):
    """rclpy Publisher: ``publish(msg)`` or ``publish(serialized_bytes)``.

    With ``intra`` (an intra-process publisher, see ``intra_process``) each sample also
    goes straight to the subscriptions of its own context on its topic."""

    def __init__(self, node: Any, msg_type: type, topic_name: str, qos: QoSProfile,
                 writer: DataWriter, intra: IntraProcess | None = None) -> None:
        super().__init__(node, msg_type, topic_name, qos, writer)
        self._writer = writer
        self._intra = intra
        self._dds_topic = writer.topic.name if intra is not None else ""
        self._targets: tuple[Any, ...] = ()  # intra-process subscriptions, as of ...
        self._targets_version = -1  # ... this version of the registry
        if intra is not None:
            intra.add(self._dds_topic, self, publisher=True)

    def publish(self, msg: Any) -> None:
        if type(msg) is self.msg_type:
            data = msg.serialize()
        elif isinstance(msg, (bytes, bytearray, memoryview)):
            data = bytes(msg)
            if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
                raise ValueError(
                    f"publish on {self.topic_name}: serialized data must start with a CDR "
                    "header (00 01 00 00 for little-endian XCDR1)"
                )
        elif isinstance(msg, self.msg_type):
            data = msg.serialize()
        else:
            raise TypeError(f"Expected {self.msg_type._TYPE_NAME}, got {type(msg)}")
        data = pad(data)  # the bytes a reader takes over DDS, padding included
        write(self._ref, data, self.topic_name)
        if self._intra is not None:
            self._deliver_locally(data)

    def _local_targets(self) -> tuple[Any, ...]:
        """The subscriptions of this context this intra-process publisher delivers to."""
        intra = self._intra
        version = intra.version
        if version != self._targets_version:  # a subscription came or went
            self._targets = intra.targets(self._dds_topic, self.qos_profile)
            self._targets_version = version
        return self._targets

    def _deliver_locally(self, data: bytes) -> None:
        targets = self._local_targets()
        if targets:
            info = IntraSampleInfo(time.time_ns(), self._gid)
            for sub in targets:
                sub.push_intra(data, info)

    def get_subscription_count(self) -> int:
        """Matched subscriptions: over DDS, and (intra-process) in this context."""
        count = self._writer.get_publication_matched_status().current_count
        if self._intra is not None:
            count += len(self._local_targets())
        return count

    def wait_for_all_acked(self, timeout: Any = None) -> bool:
        """rclpy's: wait until every reliable subscription acknowledged everything;
        ``timeout`` a Duration as in rclpy (or seconds; None / negative: forever)."""
        if timeout is None:
            ns = -1
        elif hasattr(timeout, "nanoseconds"):
            ns = int(timeout.nanoseconds)
        else:
            ns = int(float(timeout) * 1e9)
        return bool(self._writer.wait_for_acks(ns if ns >= 0 else 2**63 - 1))

    def destroy(self) -> None:
        self._node.destroy_publisher(self)

    def _delete(self) -> None:
        if self._intra is not None:
            self._intra.remove(self._dds_topic, self, publisher=True)
        delete_entity(self._writer)
        self._writer = None


class MessageInfo(dict):
    """What rclpy passes as a second callback argument (source/received timestamps)."""


def _wants_info(callback: Callable) -> bool:
    """rclpy's rule: a callback that binds one argument gets the message only."""
    try:
        signature = inspect.signature(callback)
    except (TypeError, ValueError):
        return False
    try:
        signature.bind(object())
        return False
    except TypeError:
        pass
    try:
        signature.bind(object(), object())
        return True
    except TypeError:
        raise TypeError(
            "subscription callback must take (msg) or (msg, message_info)"
        ) from None


class Subscription(_TopicEndpoint):
    """rclpy Subscription; ``raw=True`` delivers the serialized CDR bytes (with header).

    With ``intra`` its context's intra-process publishers hand it samples directly
    (:meth:`push_intra`): they wait in a queue of the subscription's history depth until
    its executor runs them, one callback each, in the order they came.

    ``on_demand`` (set through :meth:`read_on_demand`): no executor waits on it or runs
    it; its samples wait (DDS and intra-process alike, up to its history depth) until
    the node calls :meth:`take_waiting` -- rclcpp's ``Subscription::take`` idiom, for an
    input only needed when another arrives (nh_node_tools.on_demand)."""

    def __init__(self, node: Any, msg_type: type, topic_name: str, callback: Callable,
                 qos: QoSProfile, reader: DataReader, raw: bool,
                 intra: IntraProcess | None = None) -> None:
        super().__init__(node, msg_type, topic_name, qos, reader)
        self.callback = callback
        self.raw = raw
        self._reader = reader
        self.read_condition = ReadCondition(reader, ANY_STATE)
        self._deserialize = msg_type.deserialize
        self._with_info = _wants_info(callback)
        self._writer_gids: dict[int, bytes | None] = {}  # publication handle -> GUID
        self._destroyed = False
        self.callback_group: Any = None  # set by the node
        # Samples that could not be deserialized (malformed bytes on the wire):
        # dropped, counted and logged (at most once a second per subscription),
        # never raised into spin.
        self.decode_errors = 0
        self._decode_logged = -1e9
        self._decode_suppressed = 0
        self._intra = intra
        self._dds_topic = reader.topic.name if intra is not None else ""
        self._intra_queue: deque[tuple[bytes, IntraSampleInfo]] | None = None
        self._intra_scheduled = False  # its _run_intra is in an executor's ready queue
        self.intra_samples = 0  # taken from intra-process publishers (for the summaries)
        self._intra_lock = threading.Lock()
        self.on_demand = False
        if intra is not None:
            # the depth its DDS reader keeps (dds_qos: KEEP_LAST 0 is 1; KEEP_ALL: all)
            depth = (None if qos.history == HistoryPolicy.KEEP_ALL else max(qos.depth, 1))
            self._intra_queue = deque(maxlen=depth)
            intra.add(self._dds_topic, self, publisher=False)

    # ------------------------------------------------------------------ intra-process
    def push_intra(self, data: bytes, info: IntraSampleInfo) -> None:
        """A sample from an intra-process publisher of this context (any thread)."""
        if self._destroyed:
            return
        with self._intra_lock:
            self._intra_queue.append((data, info))  # the oldest falls out beyond the depth
            if self._intra_scheduled:
                return
        self.schedule_intra(self._node.executor)

    def schedule_intra(self, executor: Any) -> None:
        """Queue this subscription's next intra-process sample with ``executor`` (once:
        each run queues the next), if it has one and is not queued already."""
        if executor is None or self.on_demand:
            return  # not spun yet (the executor that adds the node schedules it), or read
            # by the node itself (take_waiting)
        with self._intra_lock:
            if self._intra_scheduled or not self._intra_queue:
                return
            self._intra_scheduled = True
        executor._feed(self._run_intra)

    def take_intra(self) -> list[tuple[bytes, IntraSampleInfo]]:
        """Every intra-process sample waiting here, for a caller that reads the
        subscription itself instead of an executor (``wait_for_message``)."""
        if self._intra_queue is None:
            return []
        with self._intra_lock:
            samples = list(self._intra_queue)
            self._intra_queue.clear()
        self.intra_samples += len(samples)
        return samples

    def unschedule_intra(self, executor: Any) -> None:
        """Take this subscription's queued run out of ``executor`` (its node was removed
        from it): the samples wait for the executor that adds the node next."""
        with self._intra_lock:
            if not self._intra_scheduled:
                return
            try:
                executor._ready.remove(self._run_intra)
            except ValueError:
                return  # running now; it queues the next with the node's new executor
            self._intra_scheduled = False

    def _run_intra(self) -> Any:
        with self._intra_lock:
            queue = self._intra_queue
            if not queue:
                self._intra_scheduled = False
                return None
            data, info = queue.popleft()
            self._intra_scheduled = False
        self.intra_samples += 1
        if queue:
            self.schedule_intra(self._node.executor)  # the next, behind what is queued
        return self.dispatch(data, info)

    def read_on_demand(self) -> None:
        """From now on only :meth:`take_waiting` runs this subscription's callback (its
        executor leaves it out of its wait set)."""
        self.on_demand = True
        self._node._entities_changed()

    def take_waiting(self) -> int:
        """Run the callback for every sample waiting (intra-process ones first, then
        DDS's, each in the order it came); returns how many. For an on-demand
        subscription, in the node's own thread."""
        samples = self.take_intra() + self.take_all()
        for data, info in samples:
            self.dispatch(data, info)
        return len(samples)

    def take_all(self) -> list[tuple[bytes, Any]]:
        """All valid samples currently in the reader (serialized bytes, sample info)."""
        return take_all(self._ref, self.topic_name, quiet=self._destroyed)

    def dispatch(self, data: bytes, info: Any) -> Any:
        """Run the callback for one sample (deserializing it unless raw); returns what
        the callback returns (a coroutine for an ``async def`` callback)."""
        if self._destroyed:
            return
        if self.raw:
            msg = data
        else:
            try:
                msg = self._deserialize(data)
            except Exception as exc:  # noqa: BLE001 - any malformed sample is dropped
                self._decode_failed(data, exc)
                return
        if self._with_info:
            return self.callback(msg, MessageInfo(source_timestamp=info.source_timestamp,
                                                  received_timestamp=time.time_ns(),
                                                  publisher_gid=self._writer_gid(info)))
        return self.callback(msg)

    def _writer_gid(self, info: Any) -> bytes | None:
        """The 16-byte GUID of the writer of a sample (beyond rclpy's MessageInfo, which
        has no publisher), from its publication handle; None if it is gone already."""
        if type(info) is IntraSampleInfo:
            return info.publisher_gid
        handle = info.publication_handle
        gids = self._writer_gids
        gid = gids.get(handle)
        if gid is None:
            try:
                data = self._reader.get_matched_publication_data(handle)
            except Exception:  # noqa: BLE001 - unmatched meanwhile: unknown
                data = None
            if data is None:
                return None
            gid = gids[handle] = data.key.bytes
        return gid

    def _decode_failed(self, data: bytes, exc: Exception) -> None:
        self.decode_errors += 1
        now = time.monotonic()
        if now - self._decode_logged < 1.0:
            self._decode_suppressed += 1
            return
        more = f" ({self._decode_suppressed} more since the last report)" if (
            self._decode_suppressed) else ""
        self._decode_logged, self._decode_suppressed = now, 0
        self._node.get_logger().warn(
            f"dropped a malformed {self.msg_type.__name__} sample on {self.topic_name} "
            f"({len(data)} bytes): {type(exc).__name__}: {exc}{more}"
        )

    def get_publisher_count(self) -> int:
        """Matched publishers: over DDS, and (intra-process) in this context."""
        count = self._reader.get_subscription_matched_status().current_count
        if self._intra is not None:
            count += self._intra.publisher_count(self._dds_topic, self.qos_profile)
        return count

    def destroy(self) -> None:
        self._node.destroy_subscription(self)

    def _delete(self) -> None:
        self._destroyed = True
        if self._intra is not None:
            self._intra.remove(self._dds_topic, self, publisher=False)
            with self._intra_lock:
                self._intra_queue.clear()
        delete_entity(self.read_condition)
        delete_entity(self._reader)
        self._reader = None


class Timer:
    """rclpy Timer with rcl_timer semantics (catch-up skips missed periods).

    Wall-clock timers are scheduled on the monotonic clock (immune to system time
    jumps); a timer on a ROS clock with simulated time active is due when ``/clock``
    passes its next call time, and is reset to ``now + period`` when sim time is
    switched on/off or jumps backwards, as rcl does.
    """

    def __init__(self, node: Any, callback: Callable[[], Any], period_ns: int, clock: Clock,
                 autostart: bool = True) -> None:
        if period_ns < 0:
            raise ValueError("timer period must not be negative")
        self._node = node
        self.callback = callback
        self.timer_period_ns = int(period_ns)
        # Coarse timers (10 ms or longer: watchdogs, status) may run up to a tenth of their
        # period late so that they share a wake-up with other work (like the kernel's
        # timer slack); the schedule does not drift (the next call is due a period after
        # this one was due). Shorter timers (control loops) run on time.
        self.slack_ns = self.timer_period_ns // 10 if self.timer_period_ns >= 10_000_000 else 0
        self.clock = clock
        # asked at every wake-up of the executor: the clock's kind is fixed, look it up once
        self._ros_clock = isinstance(clock, ROSClock)
        self._wall_ns = time.time_ns if (clock.clock_type == ClockType.SYSTEM_TIME
                                         and not self._ros_clock) else time.monotonic_ns
        self._lock = threading.Lock()
        self._canceled = not autostart
        self._last_call: int | None = None
        self._next = self._now() + self.timer_period_ns
        self._destroyed = False
        self.callback_group: Any = None  # set by the node
        if isinstance(clock, ROSClock):
            clock.add_jump_listener(self._on_jump)

    def _sim(self) -> bool:
        return self._ros_clock and self.clock.ros_time_is_active

    def _now(self) -> int:
        # asked at every wake-up: the ROSClock's fields are read directly (no property and
        # now_ns calls; same package)
        clock = self.clock
        if self._ros_clock and clock._ros_time_active:
            return clock._ros_time_ns
        return self._wall_ns()

    def _on_jump(self, before: int, after: int) -> None:
        with self._lock:
            if after < before or not self._sim():
                self._next = self._now() + self.timer_period_ns
        for executor in list(self._node._executors):
            executor.wake()

    def wait_hint_ns(self) -> int | None:
        """How long an executor may wait for this timer: ns until due on the wall clock,
        0 if due on simulated time (which only ``/clock`` moves), None if no limit."""
        if self._canceled:
            return None
        clock = self.clock
        if self._ros_clock and clock._ros_time_active:
            return 0 if clock._ros_time_ns >= self._next else None
        return self._next - self._wall_ns()

    def take_if_due(self) -> bool:
        """If due, advance the schedule like rcl_timer_call and return True."""
        if self._canceled or self._destroyed:
            return False
        if self._now() < self._next:  # not due (asked at every wake-up): no lock needed, as
            return False              # the schedule only moves under it and is re-read there
        with self._lock:
            now = self._now()
            if now < self._next:
                return False
            period = self.timer_period_ns
            nxt = self._next + period
            if nxt < now:
                nxt = now if period == 0 else nxt + (1 + (now - nxt - 1) // period) * period
            self._next = nxt
            self._last_call = now
        return True

    def execute(self) -> Any:
        if not self._destroyed:
            return self.callback()
        return None

    def cancel(self) -> None:
        self._canceled = True

    def is_canceled(self) -> bool:
        return self._canceled

    def reset(self) -> None:
        with self._lock:
            self._canceled = False
            self._next = self._now() + self.timer_period_ns
        for executor in list(self._node._executors):
            executor.wake()

    def is_ready(self) -> bool:
        return not self._canceled and self._now() >= self._next

    def time_since_last_call(self) -> int:
        return self._now() - (self._last_call if self._last_call is not None else self._now())

    def time_until_next_call(self) -> int | None:
        return None if self._canceled else self._next - self._now()

    @property
    def timer_period_sec(self) -> float:
        return self.timer_period_ns / 1e9

    def destroy(self) -> None:
        self._node.destroy_timer(self)

    def _delete(self) -> None:
        self._destroyed = True
        self._canceled = True
        if isinstance(self.clock, ROSClock):
            self.clock.remove_jump_listener(self._on_jump)


class GuardCondition:
    """rclpy GuardCondition: ``trigger()`` from any thread runs the callback in the executor."""

    def __init__(self, node: Any, callback: Callable[[], Any] | None) -> None:
        self._node = node
        self.callback = callback
        self._triggered = False
        self._destroyed = False
        self.callback_group: Any = None  # set by the node

    def trigger(self) -> None:
        self._triggered = True
        for executor in list(self._node._executors):
            executor.wake(force=True)

    def take(self) -> bool:
        triggered, self._triggered = self._triggered, False
        return triggered and not self._destroyed

    def execute(self) -> Any:
        if self.callback is not None and not self._destroyed:
            return self.callback()
        return None

    def destroy(self) -> None:
        self._node.destroy_guard_condition(self)

    def _delete(self) -> None:
        self._destroyed = True
