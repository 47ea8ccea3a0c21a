"""The process-wide ROS context: parsed arguments, domain and one DDS participant.

Like rmw_cyclonedds since Galactic, all nodes of a context share one participant
(created with the first node) whose USER_DATA is ``enclave=/;``; the nodes are
announced together on ``ros_discovery_info``.
"""

from __future__ import annotations

import contextlib
import itertools
import sys
import threading
import weakref
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from cyclonedds.core import DDSException
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.pub import Publisher as DdsPublisher
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import Subscriber as DdsSubscriber
from cyclonedds.topic import Topic

from . import logger, signals
from .arguments import RosArgs, parse_ros_args
from .graph_info import DISCOVERY_TOPIC, DISCOVERY_TYPE, GraphInfo, NodeEntities
from .interfaces import import_message
from .intra_process import IntraProcess
from .network import (
    NetworkPlan,
    domain_id_from_env,
    pin_sockets_to_loopback,
    plan_network,
    udp_socket_fds,
)

__all__ = ["Context", "NotInitializedException", "delete_entity", "get_default_context"]


class NotInitializedException(Exception):
    """Raised when the runtime is used before ``rclpy.init()``."""

    def __init__(self, message: str | None = None) -> None:
        text = "rclpy.init() has not been called."
        super().__init__(f"{text} msg:{message}" if message else text)


def delete_entity(entity: Any) -> None:
    """Delete a Cyclone entity now instead of at garbage collection (its own __del__ path)."""
    if entity is None:
        return
    try:
        entity.__del__()
    except DDSException:
        pass


_domains_lock = threading.Lock()
_domains: dict[int, list] = {}  # domain id -> [Domain entity, users]


def _acquire_domain(domain_id: int, config_xml: str | None, loopback_only: bool = False) -> None:
    """Create the configured Cyclone domain once per process (shared by contexts); with
    ``loopback_only`` its wildcard-bound receive sockets are pinned to ``lo``."""
    with _domains_lock:
        entry = _domains.get(domain_id)
        if entry is not None:
            entry[1] += 1
            return
        domain = None
        if config_xml is not None:
            before = udp_socket_fds() if loopback_only else set()
            try:
                domain = Domain(domain_id, config_xml)
            except DDSException:
                domain = None  # a participant already created it with another config
            if loopback_only and domain is not None:
                _, errors = pin_sockets_to_loopback(udp_socket_fds() - before)
                if errors:
                    print(f"nh_dds_runtime: could not restrict DDS receive sockets to lo "
                          f"({'; '.join(errors)}): they accept packets from every interface",
                          file=sys.stderr, flush=True)
        _domains[domain_id] = [domain, 1]


def _release_domain(domain_id: int) -> None:
    with _domains_lock:
        entry = _domains.get(domain_id)
        if entry is None:
            return
        entry[1] -= 1
        if entry[1] <= 0:
            del _domains[domain_id]
            delete_entity(entry[0])


class DdsSession:
    """Domain + participant + publisher/subscriber + topic cache of one context."""

    def __init__(self, domain_id: int, plan: NetworkPlan, enclave: str) -> None:
        self.domain_id = domain_id
        _acquire_domain(domain_id, plan.config_xml, plan.loopback_only)
        try:
            self.participant = DomainParticipant(
                domain_id, qos=Qos(Policy.Userdata(data=f"enclave={enclave};".encode()))
            )
            self.publisher = DdsPublisher(self.participant)
            self.subscriber = DdsSubscriber(self.participant)
            self._topics: dict[str, tuple[Topic, type]] = {}
            self._lock = threading.Lock()
            self._endpoint_ids = itertools.count(1)
            self.intra = IntraProcess()  # used when the context enables it
            pei = import_message(DISCOVERY_TYPE)
            self.graph = GraphInfo(
                self.participant, self.publisher, self.topic(DISCOVERY_TOPIC, pei)
            )
        except Exception:
            _release_domain(domain_id)
            raise

    def topic(self, dds_name: str, msg_type: type) -> Topic:
        with self._lock:
            entry = self._topics.get(dds_name)
            if entry is not None:
                if entry[1] is not msg_type:
                    raise TypeError(
                        f"topic '{dds_name}' is already used with type {entry[1]._TYPE_NAME}, "
                        f"cannot also use it with {msg_type._TYPE_NAME}"
                    )
                return entry[0]
            topic = Topic(self.participant, dds_name, msg_type)
            self._topics[dds_name] = (topic, msg_type)
            return topic

    def next_endpoint_id(self) -> bytes:
        """A new client/service id, as rmw_cyclonedds makes them: the participant's GUID
        prefix (12 bytes) and a per-participant counter (big-endian)."""
        with self._lock:
            count = next(self._endpoint_ids)
        return self.participant.guid.bytes[:12] + count.to_bytes(4, "big")

    def close(self) -> None:
        self._topics.clear()
        delete_entity(self.participant)
        _release_domain(self.domain_id)


class Context:
    """rclpy.context.Context: init/ok/shutdown plus the shared DDS session."""

    def __init__(self) -> None:
        self._lock = threading.RLock()
        self._ok = False
        self._args = RosArgs()
        self._domain_id = 0
        self._plan: NetworkPlan | None = None
        self._session: DdsSession | None = None
        self._nodes: list[weakref.ref] = []
        self._callbacks: list[Callable[[], None]] = []
        self._generation = 0  # bumped by init: a late shutdown never tears down a new session
        self._graph_hold = 0  # > 0: announcements deferred (graph_batch)
        self._graph_pending = False
        # Samples between this context's nodes skip DDS (``intra_process``): rclcpp's
        # use_intra_process_comms, for the whole context. Set after init, before the
        # nodes exist (a component container does); endpoints made earlier keep DDS.
        self.use_intra_process_comms = False

    def init(self, args: Sequence[str] | None = None, *, domain_id: int | None = None) -> None:
        """Parse ``args`` (``sys.argv`` if None), pick the domain and network."""
        with self._lock:
            if self._ok:
                raise RuntimeError("Context.init() must only be called once")
            parsed = parse_ros_args(sys.argv if args is None else args)
            did = domain_id_from_env(domain_id)
            plan = plan_network()
            self._args, self._domain_id, self._plan = parsed, did, plan
            logger.configure(parsed.log_level, parsed.logger_levels)
            self._nodes = []
            self._generation += 1
            self.use_intra_process_comms = False  # each init starts over, as rcl's options
            self._ok = True
        signals.register(self)

    @property
    def ros_args(self) -> RosArgs:
        return self._args

    def get_domain_id(self) -> int:
        return self._domain_id

    @property
    def network(self) -> NetworkPlan | None:
        return self._plan

    def ok(self) -> bool:
        return self._ok

    @property
    def session(self) -> DdsSession:
        """The DDS session, created on first use (first node)."""
        with self._lock:
            if not self._ok:
                raise NotInitializedException("context is not initialized or already shut down")
            if self._session is None:
                enclave = self._args.enclave or "/"
                self._session = DdsSession(self._domain_id, self._plan or plan_network(), enclave)
            return self._session

    def on_shutdown(self, callback: Callable[[], None]) -> None:
        self._callbacks.append(callback)

    def remove_on_shutdown(self, callback: Callable[[], None]) -> None:
        if callback in self._callbacks:
            self._callbacks.remove(callback)

    # ------------------------------------------------------------------ nodes / graph
    def _add_node(self, node: Any) -> None:
        with self._lock:
            self._nodes.append(weakref.ref(node))
        self.graph_changed()

    def _remove_node(self, node: Any) -> None:
        with self._lock:
            self._nodes = [r for r in self._nodes if r() is not None and r() is not node]
        self.graph_changed()

    @contextlib.contextmanager
    def graph_batch(self) -> Iterator[None]:
        """Announce the changes made inside the block once, at its end (a node's start-up
        creates some twenty endpoints)."""
        with self._lock:
            self._graph_hold += 1
        try:
            yield
        finally:
            with self._lock:
                self._graph_hold -= 1
                due = self._graph_hold == 0 and self._graph_pending
            if due:
                self.graph_changed()

    def graph_changed(self) -> None:
        """Re-announce all nodes of this participant on ros_discovery_info."""
        with self._lock:
            if not self._ok or self._session is None:
                return
            self._graph_pending = self._graph_hold > 0
            if self._graph_pending:
                return
            entries: list[NodeEntities] = []
            for ref in self._nodes:
                node = ref()
                if node is not None:
                    entries.append(node._graph_entities())
            self._session.graph.publish(entries)

    # ------------------------------------------------------------------ shutdown
    def _stop(self) -> bool:
        with self._lock:
            if not self._ok:
                return False
            self._ok = False
            callbacks, self._callbacks = self._callbacks, []  # called once, as in rclpy
        for cb in callbacks:
            cb()
        return True

    def _cleanup(self, generation: int) -> None:
        with self._lock:
            if generation != self._generation or self._ok:
                return  # re-initialized meanwhile: that session is not ours to close
            session, self._session = self._session, None
            self._nodes = []
        if session is not None:
            session.close()

    def _signal_shutdown(self) -> None:
        """From a signal: stop and wake everything; DDS teardown happens later."""
        self._stop()

    def shutdown(self) -> None:
        generation = self._generation
        if not self._stop() and self._session is None:
            raise RuntimeError("Context must be initialized before it can be shutdown")
        self._cleanup(generation)

    def try_shutdown(self) -> None:
        generation = self._generation
        self._stop()
        self._cleanup(generation)


_default_context = Context()


def get_default_context() -> Context:
    return _default_context
