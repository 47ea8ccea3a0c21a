"""An ``rclpy``-shaped module object for node code running on this runtime.

``rclpy.init``, ``rclpy.spin``, ``rclpy.executors.SingleThreadedExecutor``,
``rclpy.utilities.remove_ros_args``, ``rclpy.qos.QoSProfile`` ... resolve to the
implementations in this package, so node code written against rclpy runs unchanged.
``nh_dds_runtime.rclpy_shim`` registers these module objects as ``rclpy``,
``rclpy.node``, ``rclpy.executors`` ... so that unmodified programs can ``import rclpy``.
"""

from __future__ import annotations

import types
from collections.abc import Sequence
from typing import Any

from . import callback_groups as _groups
from . import callback_task as _callback_task
from . import clock as _clock
from . import context as _context
from . import entities as _entities
from . import executor as _executor
from . import logger as _logger
from . import names as _names
from . import parameters as _parameters
from . import qos as _qos
from . import rate as _rate
from . import services as _services
from . import task as _task
from .arguments import RosArgsError, remove_ros_args
from .interfaces import import_message
from .node import Node
from .wait_for_message import wait_for_message as _wait_for_message

__all__ = ["rclpy"]


def init(
    *,
    args: Sequence[str] | None = None,
    context: _context.Context | None = None,
    domain_id: int | None = None,
    signal_handler_options: Any = None,
) -> None:
    """Initialize the context: parse ROS args (``sys.argv`` if None), domain, network."""
    (context or _context.get_default_context()).init(args, domain_id=domain_id)


def ok(*, context: _context.Context | None = None) -> bool:
    return (context or _context.get_default_context()).ok()


def shutdown(*, context: _context.Context | None = None, uninstall_handlers: Any = None) -> None:
    # The global executor is shut down by the context's on-shutdown callback (as rclpy).
    (context or _context.get_default_context()).shutdown()


def try_shutdown(
    *, context: _context.Context | None = None, uninstall_handlers: Any = None
) -> None:
    (context or _context.get_default_context()).try_shutdown()


def create_node(node_name: str, **kwargs: Any) -> Node:
    return Node(node_name, **kwargs)


def spin(node: Node, executor: _executor.Executor | None = None) -> None:
    """Run callbacks until the context is shut down (raises ExternalShutdownException)."""
    executor = executor or _executor.get_global_executor()
    executor.add_node(node)
    executor.spin()


def spin_once(
    node: Node, *, executor: _executor.Executor | None = None, timeout_sec: float | None = None
) -> None:
    """Run at most one callback (the node stays attached to the global executor)."""
    executor = executor or _executor.get_global_executor()
    executor.add_node(node)
    executor.spin_once(timeout_sec=timeout_sec)


def spin_until_future_complete(
    node: Node, future: Any, executor: _executor.Executor | None = None,
    timeout_sec: float | None = None,
) -> None:
    executor = executor or _executor.get_global_executor()
    executor.add_node(node)
    executor.spin_until_future_complete(future, timeout_sec)


def get_rmw_implementation_identifier() -> str:
    return "nh_dds_runtime_cyclonedds"


class _CallableModule(types.ModuleType):
    """``rclpy.wait_for_message``: the module, and callable like its function."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return self.wait_for_message(*args, **kwargs)


def _module(name: str, doc: str, *, cls: type = types.ModuleType, **attrs: Any) -> Any:
    mod = cls(f"nh_dds_runtime.rclpy.{name}", doc)
    for key, value in attrs.items():
        setattr(mod, key, value)
    return mod


_exceptions = _module(
    "exceptions",
    "rclpy.exceptions equivalents.",
    NotInitializedException=_context.NotInitializedException,
    InvalidNodeNameException=_names.InvalidNameError,
    InvalidNamespaceException=_names.InvalidNameError,
    InvalidTopicNameException=_names.InvalidNameError,
    InvalidROSArgumentsError=RosArgsError,
    ParameterException=_parameters.ParameterException,
    ParameterNotDeclaredException=_parameters.ParameterNotDeclaredException,
    ParameterAlreadyDeclaredException=_parameters.ParameterAlreadyDeclaredException,
    InvalidParameterException=_parameters.InvalidParameterException,
    InvalidParameterTypeException=_parameters.InvalidParameterTypeException,
    InvalidParameterValueException=_parameters.InvalidParameterValueException,
    ParameterImmutableException=_parameters.ParameterImmutableException,
    ParameterUninitializedException=_parameters.ParameterUninitializedException,
    ROSInterruptException=_rate.ROSInterruptException,
)

_callback_groups = _module(
    "callback_groups", "rclpy.callback_groups",
    CallbackGroup=_groups.CallbackGroup,
    MutuallyExclusiveCallbackGroup=_groups.MutuallyExclusiveCallbackGroup,
    ReentrantCallbackGroup=_groups.ReentrantCallbackGroup,
)

# rclpy has these at the top level and again in rclpy.utilities.
_context_functions = dict(
    ok=ok,
    shutdown=shutdown,
    try_shutdown=try_shutdown,
    get_default_context=_context.get_default_context,
    get_rmw_implementation_identifier=get_rmw_implementation_identifier,
)

rclpy = _module(
    "__init__",
    "rclpy subset implemented on Cyclone DDS by nh_dds_runtime.",
    init=init,
    **_context_functions,
    create_node=create_node,
    spin=spin,
    spin_once=spin_once,
    spin_until_future_complete=spin_until_future_complete,
    get_global_executor=_executor.get_global_executor,
    import_message=import_message,
    node=_module("node", "rclpy.node", Node=Node),
    executors=_module(
        "executors",
        "rclpy.executors",
        Executor=_executor.Executor,
        SingleThreadedExecutor=_executor.SingleThreadedExecutor,
        MultiThreadedExecutor=_executor.MultiThreadedExecutor,
        ExternalShutdownException=_executor.ExternalShutdownException,
        ShutdownException=_executor.ShutdownException,
        TimeoutException=_executor.TimeoutException,
        ConditionReachedException=_executor.ConditionReachedException,
        Task=_callback_task.Task,
    ),
    callback_groups=_callback_groups,
    wait_for_message=_module(
        "wait_for_message", "rclpy.wait_for_message", cls=_CallableModule,
        wait_for_message=_wait_for_message,
    ),
    timer=_module("timer", "rclpy.timer", Timer=_entities.Timer, Rate=_rate.Rate),
    guard_condition=_module("guard_condition", "rclpy.guard_condition",
                            GuardCondition=_entities.GuardCondition),
    subscription=_module("subscription", "rclpy.subscription",
                         Subscription=_entities.Subscription),
    publisher=_module("publisher", "rclpy.publisher", Publisher=_entities.Publisher),
    Parameter=_parameters.Parameter,
    Future=_task.Future,
    utilities=_module(
        "utilities",
        "rclpy.utilities",
        remove_ros_args=remove_ros_args,
        **_context_functions,
    ),
    context=_module("context", "rclpy.context", Context=_context.Context),
    qos=_module(
        "qos",
        "rclpy.qos",
        **{name: getattr(_qos, name) for name in _qos.__all__ if name != "dds_qos"},
        QoSHistoryPolicy=_qos.HistoryPolicy,
        QoSReliabilityPolicy=_qos.ReliabilityPolicy,
        QoSDurabilityPolicy=_qos.DurabilityPolicy,
        QoSLivelinessPolicy=_qos.LivelinessPolicy,
    ),
    time=_module("time", "rclpy.time", Time=_clock.Time),
    duration=_module("duration", "rclpy.duration", Duration=_clock.Duration,
                     Infinite=_clock.Infinite),
    clock=_module(
        "clock", "rclpy.clock", Clock=_clock.Clock, ROSClock=_clock.ROSClock,
        ClockType=_clock.ClockType,
    ),
    clock_type=_module("clock_type", "rclpy.clock_type", ClockType=_clock.ClockType),
    parameter=_module(
        "parameter", "rclpy.parameter", Parameter=_parameters.Parameter,
        PARAMETER_SEPARATOR_STRING=_parameters.PARAMETER_SEPARATOR_STRING,
        parameter_value_to_python=_parameters.parameter_value_to_python,
    ),
    task=_module("task", "rclpy.task", Future=_task.Future, Task=_callback_task.Task),
    service=_module("service", "rclpy.service", Service=_services.Service),
    client=_module("client", "rclpy.client", Client=_services.Client),
    logging=_module(
        "logging",
        "rclpy.logging",
        get_logger=_logger.get_logger,
        LoggingSeverity=_logger.LoggingSeverity,
        set_logger_level=_logger.set_logger_level,
        get_logger_effective_level=_logger.get_logger_effective_level,
    ),
    exceptions=_exceptions,
)
