"""``Node``: the rclpy.node.Node subset the project's nodes use, on Cyclone DDS.

Names are validated, expanded and remapped like rcl, endpoints carry Jazzy's
``typehash=RIHS01_...;`` USER_DATA, and each create/destroy re-announces the node on
``ros_discovery_info`` so ``ros2 node list`` / ``ros2 node info`` on a ROS machine
show it. Like an rclpy node, every node also has what ``ros2`` tools expect of one:
``/rosout`` (``rosout``), ``/parameter_events`` and the parameter services
(``parameter_service``), ``~/get_type_description`` (``type_description_service``).

Size: one module because it is one class, ``Node``, with rclpy.node.Node's API surface
(create and destroy for six entity kinds, graph queries, some twenty parameter methods
delegating to ``ParameterStore``); what a node carries is already apart
(``parameter_service``, ``type_description_service``, ``rosout``, ``graph_info``).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from typing import Any

from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader

from . import rosout
from .arguments import RosArgs, parse_ros_args
from .callback_groups import (
    CallbackGroup,
    MutuallyExclusiveCallbackGroup,
    ReentrantCallbackGroup,
)
from .clock import Clock, ROSClock
from .context import Context, NotInitializedException, get_default_context
from .entities import GuardCondition, Publisher, Subscription, Timer
from .graph_info import NodeEntities
from .interfaces import Message, import_message, import_service, type_hash
from .intra_process import IntraProcess, offers_intra_process
from .logger import RcutilsLogger, get_logger
from .names import (
    dds_topic_name,
    expand_topic_name,
    remap_name,
    remap_node,
    validate_namespace,
    validate_node_name,
)
from .parameter_service import ParameterEventPublisher, ParameterService
from .parameters import Parameter, ParameterDescriptor, ParameterStore, SetParametersResult
from .qos import QoSProfile, as_profile, dds_qos, qos_profile_services_default
from .services import Client, Service
from .time_source import TimeSource
from .type_description_service import TypeDescriptionService

__all__ = ["Node"]


class Node:
    """A ROS node: publishers, subscriptions, timers, parameters, clock and logger."""

    def __init__(
        self,
        node_name: str,
        *,
        context: Context | None = None,
        cli_args: Sequence[str] | None = None,
        namespace: str | None = None,
        use_global_arguments: bool = True,
        enable_rosout: bool = True,
        start_parameter_services: bool = True,
        parameter_overrides: Sequence[Parameter] | None = None,
        allow_undeclared_parameters: bool = False,
        automatically_declare_parameters_from_overrides: bool = False,
        enable_logger_service: bool = False,
    ) -> None:
        self._context = get_default_context() if context is None else context
        if not self._context.ok():
            raise NotInitializedException("cannot create node")
        validate_node_name(node_name)
        namespace = validate_namespace(namespace)
        self._local_args = (
            parse_ros_args(["--ros-args", *cli_args]) if cli_args else RosArgs()
        )
        self._use_global = use_global_arguments
        self._name, self._namespace = remap_node(node_name, namespace, self._rule_sets())
        self._lock = threading.RLock()
        self._publishers: list[Publisher] = []
        self._subscriptions: list[Subscription] = []
        self._timers: list[Timer] = []
        self._guards: list[GuardCondition] = []
        self._services: list[Service] = []
        self._clients: list[Client] = []
        self._executors: set = set()
        self._destroyed = False
        self._default_callback_group = MutuallyExclusiveCallbackGroup()
        self._callback_groups: list[CallbackGroup] = [self._default_callback_group]

        overrides = {}
        if use_global_arguments:
            overrides.update(self._context.ros_args.params.for_node(self.get_fully_qualified_name()))
        overrides.update(self._local_args.params.for_node(self.get_fully_qualified_name()))
        self._params = ParameterStore(
            self.get_fully_qualified_name(), overrides, allow_undeclared=allow_undeclared_parameters
        )
        if parameter_overrides:
            self._params.add_overrides(parameter_overrides)
        ns_dots = self._namespace.strip("/").replace("/", ".")
        self._logger = get_logger(f"{ns_dots}.{self._name}" if ns_dots else self._name)
        if self._local_args.log_level is not None or self._local_args.logger_levels:
            from . import logger as _logger_mod

            _logger_mod.configure(self._local_args.log_level, self._local_args.logger_levels)
        self._clock = ROSClock()
        self._context.session  # noqa: B018 - create the participant before any endpoint
        # rclpy's order: rosout (rcl_node_init), parameter events, sim time, services
        with self._context.graph_batch():
            self._context._add_node(self)
            self._rosout = rosout.attach(self) if enable_rosout else None
            self._params.on_change = ParameterEventPublisher(self)
            if automatically_declare_parameters_from_overrides:
                self.declare_parameters(
                    "",
                    [(n, o.value, ParameterDescriptor())
                     for n, o in self._params.overrides.items()],
                    ignore_override=True,
                )
            self._time_source = TimeSource(self)
            self._time_source.attach_clock(self._clock)
            if start_parameter_services:
                ParameterService(self)
            TypeDescriptionService(self)

    # ------------------------------------------------------------------ identity
    def _rule_sets(self) -> list:
        sets = [self._local_args.remaps]
        if self._use_global:
            sets.append(self._context.ros_args.remaps)
        return sets

    def get_name(self) -> str:
        return self._name

    def get_namespace(self) -> str:
        return self._namespace

    def get_fully_qualified_name(self) -> str:
        return f"/{self._name}" if self._namespace == "/" else f"{self._namespace}/{self._name}"

    @property
    def context(self) -> Context:
        return self._context

    @property
    def executor(self) -> Any:
        return next(iter(self._executors), None)

    @executor.setter
    def executor(self, new_executor: Any) -> None:
        current = self.executor
        if current is new_executor:
            return
        if current is not None:
            current.remove_node(self)
        if new_executor is not None:
            new_executor.add_node(self)

    @property
    def default_callback_group(self) -> CallbackGroup:
        """The group of every entity created without ``callback_group=`` (mutually
        exclusive, as in rclpy)."""
        return self._default_callback_group

    @property
    def callback_groups(self) -> list[CallbackGroup]:
        return list(self._callback_groups)

    def _join_group(self, entity: Any, group: CallbackGroup | None) -> Any:
        """Put ``entity`` in ``group`` (the default group if None), before any executor
        sees the entity."""
        group = self._default_callback_group if group is None else group
        with self._lock:
            if all(g is not group for g in self._callback_groups):
                self._callback_groups.append(group)
        group.add_entity(entity)
        entity.callback_group = group
        return entity

    def get_logger(self) -> RcutilsLogger:
        return self._logger

    def get_clock(self) -> ROSClock:
        return self._clock

    @property
    def publishers(self) -> list[Publisher]:
        return list(self._publishers)

    @property
    def subscriptions(self) -> list[Subscription]:
        return list(self._subscriptions)

    @property
    def timers(self) -> list[Timer]:
        return list(self._timers)

    @property
    def guards(self) -> list[GuardCondition]:
        return list(self._guards)

    @property
    def services(self) -> list[Service]:
        return list(self._services)

    @property
    def clients(self) -> list[Client]:
        return list(self._clients)

    def resolve_topic_name(self, topic: str, *, only_expand: bool = False) -> str:
        """Expanded (and unless ``only_expand``, remapped) fully qualified topic name."""
        fqn = expand_topic_name(topic, self._name, self._namespace)
        if only_expand:
            return fqn
        return remap_name(fqn, self._name, self._namespace, self._rule_sets())

    # ------------------------------------------------------------------ endpoints
    def _check_alive(self) -> None:
        if self._destroyed:
            raise RuntimeError(f"node {self.get_fully_qualified_name()} has been destroyed")
        if not self._context.ok():
            raise NotInitializedException("context has been shut down")

    def _msg_class(self, msg_type: Any) -> type:
        if isinstance(msg_type, type) and issubclass(msg_type, Message):
            return msg_type
        if isinstance(msg_type, str):
            return import_message(msg_type)
        raise TypeError(
            f"{msg_type!r} is not a message class of this runtime; get it from "
            "nh_dds_runtime.seam.import_message('pkg/msg/Type')"
        )

    def _endpoint(
        self, msg_type: Any, topic: str, qos_profile: QoSProfile | int, writer: bool
    ) -> tuple[Any, QoSProfile, str, Any, Any, IntraProcess | None]:
        """What a publisher or subscription needs: message class, QoS profile, resolved
        name, DDS topic (``rt/...``), DDS QoS with ``typehash=...;`` in USER_DATA, and the
        context's intra-process registry if this endpoint takes part (``intra_process``:
        every subscription, the publishers that offer it)."""
        self._check_alive()
        cls = self._msg_class(msg_type)
        profile = as_profile(qos_profile)
        fqn = self.resolve_topic_name(topic)
        session = self._context.session
        dds_topic = session.topic(
            dds_topic_name(fqn, profile.avoid_ros_namespace_conventions), cls
        )
        intra = session.intra if self._context.use_intra_process_comms and (
            not writer or offers_intra_process(profile)) else None
        user_data = f"typehash={type_hash(cls)};".encode()
        qos = dds_qos(profile, user_data=user_data, writer=writer,
                      ignore_local=writer and intra is not None)
        return cls, profile, fqn, dds_topic, qos, intra

    def create_publisher(
        self,
        msg_type: Any,
        topic: str,
        qos_profile: QoSProfile | int,
        *,
        callback_group: Any = None,
        event_callbacks: Any = None,
        qos_overriding_options: Any = None,
        publisher_class: Any = None,
    ) -> Publisher:
        cls, profile, fqn, dds_topic, qos, intra = self._endpoint(
            msg_type, topic, qos_profile, True)
        writer = DataWriter(self._context.session.publisher, dds_topic, qos=qos)
        pub = Publisher(self, cls, fqn, profile, writer, intra)
        with self._lock:
            self._publishers.append(pub)
        self._context.graph_changed()
        return pub

    def create_subscription(
        self,
        msg_type: Any,
        topic: str,
        callback: Callable[..., Any],
        qos_profile: QoSProfile | int,
        *,
        callback_group: Any = None,
        event_callbacks: Any = None,
        qos_overriding_options: Any = None,
        raw: bool = False,
    ) -> Subscription:
        cls, profile, fqn, dds_topic, qos, intra = self._endpoint(
            msg_type, topic, qos_profile, False)
        reader = DataReader(self._context.session.subscriber, dds_topic, qos=qos)
        sub = self._join_group(
            Subscription(self, cls, fqn, callback, profile, reader, raw, intra),
            callback_group)
        with self._lock:
            self._subscriptions.append(sub)
        self._entities_changed()
        self._context.graph_changed()
        return sub

    def create_timer(
        self,
        timer_period_sec: float,
        callback: Callable[[], Any],
        callback_group: Any = None,
        clock: Clock | None = None,
        autostart: bool = True,
    ) -> Timer:
        self._check_alive()
        timer = self._join_group(Timer(self, callback, int(float(timer_period_sec) * 1e9),
                                       clock or self._clock, autostart), callback_group)
        with self._lock:
            self._timers.append(timer)
        self._entities_changed()
        return timer

    def create_service(
        self,
        srv_type: Any,
        srv_name: str,
        callback: Callable[[Any, Any], Any],
        *,
        qos_profile: QoSProfile = qos_profile_services_default,
        callback_group: Any = None,
    ) -> Service:
        """A service answering ``callback(request, response) -> response``."""
        self._check_alive()
        service = self._join_group(
            Service(self, import_service(srv_type), srv_name, callback, qos_profile),
            callback_group)
        with self._lock:
            self._services.append(service)
        self._entities_changed()
        self._context.graph_changed()
        return service

    def create_client(
        self,
        srv_type: Any,
        srv_name: str,
        *,
        qos_profile: QoSProfile = qos_profile_services_default,
        callback_group: Any = None,
    ) -> Client:
        self._check_alive()
        client = self._join_group(Client(self, import_service(srv_type), srv_name, qos_profile),
                                  callback_group)
        with self._lock:
            self._clients.append(client)
        self._entities_changed()
        self._context.graph_changed()
        return client

    def create_rate(self, frequency: float, clock: Clock | None = None) -> Any:
        """rclpy's Rate: ``sleep()`` blocks until its timer fires (spin in another thread)."""
        from .rate import Rate

        if frequency <= 0:
            raise ValueError("frequency must be > 0")
        with self._lock:
            group = getattr(self, "_rate_group", None)
            if group is None:  # rates get their own group, as in rclpy
                group = self._rate_group = ReentrantCallbackGroup()
        timer = self.create_timer(1.0 / frequency, None, group, clock)
        return Rate(timer, context=self._context)

    def create_guard_condition(
        self, callback: Callable[[], Any] | None, callback_group: Any = None
    ) -> GuardCondition:
        self._check_alive()
        guard = self._join_group(GuardCondition(self, callback), callback_group)
        with self._lock:
            self._guards.append(guard)
        self._entities_changed()
        return guard

    def _entities_changed(self) -> None:
        for executor in list(self._executors):
            executor._entities_changed()

    def _remove(self, items: list, item: Any) -> bool:
        with self._lock:
            if item not in items:
                return False
            items.remove(item)
        self._entities_changed()
        return True

    def destroy_publisher(self, publisher: Publisher) -> bool:
        if not self._remove(self._publishers, publisher):
            return False
        publisher._delete()
        self._context.graph_changed()
        return True

    def destroy_subscription(self, subscription: Subscription) -> bool:
        if not self._remove(self._subscriptions, subscription):
            return False
        for executor in list(self._executors):
            executor._detach(subscription)
        subscription._delete()
        self._context.graph_changed()
        return True

    def destroy_service(self, service: Service) -> bool:
        return self._destroy_reader_entity(self._services, service)

    def destroy_client(self, client: Client) -> bool:
        return self._destroy_reader_entity(self._clients, client)

    def _destroy_reader_entity(self, items: list, item: Any) -> bool:
        """Detach from every executor before the reader goes, then re-announce."""
        if not self._remove(items, item):
            return False
        for executor in list(self._executors):
            executor._detach(item)
        item._delete()
        self._context.graph_changed()
        return True

    def destroy_timer(self, timer: Timer) -> bool:
        if not self._remove(self._timers, timer):
            return False
        timer._delete()
        return True

    def destroy_guard_condition(self, guard: GuardCondition) -> bool:
        if not self._remove(self._guards, guard):
            return False
        guard._delete()
        return True

    def destroy_node(self) -> None:
        if self._destroyed:
            return
        for executor in list(self._executors):
            executor.remove_node(self)
        if self._rosout is not None:
            rosout.detach(self, self._rosout)
        for service in list(self._services):
            self.destroy_service(service)
        for client in list(self._clients):
            self.destroy_client(client)
        for sub in list(self._subscriptions):
            self.destroy_subscription(sub)
        for pub in list(self._publishers):
            self.destroy_publisher(pub)
        for timer in list(self._timers):
            self.destroy_timer(timer)
        for guard in list(self._guards):
            self.destroy_guard_condition(guard)
        self._destroyed = True
        self._context._remove_node(self)

    def _graph_entities(self) -> NodeEntities:
        """What rmw announces for this node: a service's request reader and response
        writer, a client's response reader and request writer, as rmw_dds_common's
        add_service_graph / add_client_graph."""
        with self._lock:
            both = [*self._services, *self._clients]
            return NodeEntities(
                namespace=self._namespace,
                name=self._name,
                reader_gids=[s._gid for s in self._subscriptions] + [e._reader_gid for e in both],
                writer_gids=[p._gid for p in self._publishers] + [e._writer_gid for e in both],
            )

    def _types_in_use(self) -> list[str]:
        """The message and service types of this node's endpoints (rcl's node type cache)."""
        with self._lock:
            endpoints = [*self._publishers, *self._subscriptions]
            types = [e.msg_type._TYPE_NAME for e in endpoints]
            types += [e.srv_type._TYPE_NAME for e in (*self._services, *self._clients)]
        return list(dict.fromkeys(types))

    # ------------------------------------------------------------------ graph
    def count_publishers(self, topic_name: str) -> int:
        fqn = self.resolve_topic_name(topic_name)
        return self._context.session.graph.count(dds_topic_name(fqn), "pub")

    def count_subscribers(self, topic_name: str) -> int:
        fqn = self.resolve_topic_name(topic_name)
        return self._context.session.graph.count(dds_topic_name(fqn), "sub")

    def get_publishers_info_by_topic(self, topic_name: str, no_mangle: bool = False) -> list:
        """rclpy's: each publisher on the topic with its type, type hash and offered QoS."""
        fqn = topic_name if no_mangle else self.resolve_topic_name(topic_name)
        dds = fqn if no_mangle else dds_topic_name(fqn)
        return self._context.session.graph.endpoints_info(dds, "pub")

    def get_subscriptions_info_by_topic(self, topic_name: str, no_mangle: bool = False) -> list:
        """rclpy's: each subscription on the topic with its type, type hash and QoS."""
        fqn = topic_name if no_mangle else self.resolve_topic_name(topic_name)
        dds = fqn if no_mangle else dds_topic_name(fqn)
        return self._context.session.graph.endpoints_info(dds, "sub")

    def get_topic_names_and_types(self) -> list[tuple[str, list[str]]]:
        """ROS topics seen on the domain with their ROS type names (``rt/`` topics only)."""
        out = []
        for dds_name, types in sorted(self._context.session.graph.topic_names_and_types().items()):
            if dds_name.startswith("rt/"):
                names = sorted(t.replace("::msg::dds_::", "/msg/").rstrip("_") for t in types)
                out.append((dds_name[2:], names))
        return out

    # ------------------------------------------------------------------ parameters
    def declare_parameter(self, name: str, value: Any = None,
                          descriptor: ParameterDescriptor | None = None,
                          ignore_override: bool = False) -> Parameter:
        return self._params.declare_parameter(name, value, descriptor, ignore_override)

    def declare_parameters(self, namespace: str, parameters: Sequence[tuple],
                           ignore_override: bool = False) -> list[Parameter]:
        return self._params.declare_parameters(namespace, parameters, ignore_override)

    def undeclare_parameter(self, name: str) -> None:
        self._params.undeclare_parameter(name)

    def has_parameter(self, name: str) -> bool:
        return self._params.has_parameter(name)

    def get_parameter(self, name: str) -> Parameter:
        return self._params.get_parameter(name)

    def get_parameters(self, names: Sequence[str]) -> list[Parameter]:
        return self._params.get_parameters(names)

    def get_parameter_or(self, name: str, alternative_value: Parameter | None = None) -> Parameter:
        return self._params.get_parameter_or(name, alternative_value)

    def get_parameters_by_prefix(self, prefix: str) -> dict[str, Parameter]:
        return self._params.get_parameters_by_prefix(prefix)

    def describe_parameter(self, name: str) -> ParameterDescriptor:
        return self._params.describe_parameter(name)

    def describe_parameters(self, names: Sequence[str]) -> list[ParameterDescriptor]:
        return [self._params.describe_parameter(n) for n in names]

    def get_parameter_type(self, name: str) -> Parameter.Type:
        return self._params.get_parameter_type(name)

    def get_parameter_types(self, names: Sequence[str]) -> list[Parameter.Type]:
        return [self._params.get_parameter_type(n) for n in names]

    def list_parameters(self, prefixes: Sequence[str], depth: int) -> Any:
        """rcl_interfaces/msg/ListParametersResult of the parameters under ``prefixes``."""
        names, found = self._params.list_parameters(prefixes, depth)
        return import_message("rcl_interfaces/msg/ListParametersResult")(
            names=names, prefixes=found)

    def set_parameters(self, parameter_list: Sequence[Parameter]) -> list[SetParametersResult]:
        return self._params.set_parameters(parameter_list)

    def set_parameters_atomically(self, parameter_list: Sequence[Parameter]) -> SetParametersResult:
        return self._params.set_parameters_atomically(parameter_list)

    def add_on_set_parameters_callback(self, callback: Callable) -> None:
        self._params.add_on_set_parameters_callback(callback)

    def remove_on_set_parameters_callback(self, callback: Callable) -> None:
        self._params.remove_on_set_parameters_callback(callback)

    def add_pre_set_parameters_callback(self, callback: Callable) -> None:
        self._params.add_pre_set_parameters_callback(callback)

    def add_post_set_parameters_callback(self, callback: Callable) -> None:
        self._params.add_post_set_parameters_callback(callback)

    @property
    def parameter_overrides(self) -> dict[str, Any]:
        return {n: o.value for n, o in self._params.overrides.items()}

    def __repr__(self) -> str:
        return f"<Node {self.get_fully_qualified_name()} (nh_dds_runtime)>"
