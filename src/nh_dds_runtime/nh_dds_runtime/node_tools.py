"""Small helpers every project node uses, identical on both backends.

- :func:`run_node`: the ``main()`` body of a node: init, build (bad
  arguments, a malformed params file or bad parameters -> one clear line on
  stderr and exit code 2), spin until the
  node says it is done or the process is interrupted, then write the node's
  summary and shut down cleanly.
- :func:`declare`: declare one parameter and validate its value, so every
  invalid parameter is refused at start-up with its name in the message.
"""

from __future__ import annotations

import math
import resource
import signal
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

from .seam import ExternalShutdownException, QoSProfile, ReliabilityPolicy, rclpy

EXIT_BAD_PARAMETER = 2
EXIT_RUNTIME_FAILURE = 3


class ParameterError(ValueError):
    """An invalid node parameter (named in the message)."""


def declare(
    node: Any,
    name: str,
    default: Any,
    check: Callable[[Any], bool] | None = None,
    requirement: str = "",
    choices: Sequence[Any] | None = None,
) -> Any:
    """Declare ``name`` with ``default`` and return its (validated) value.

    The parameter's type is the default's type (as in rclpy); floats given
    as ints on the command line are accepted. ``check``/``requirement``
    describe a range ("> 0"); ``choices`` an enumeration.
    """
    try:
        value = node.declare_parameter(name, default).value
    except Exception as exc:  # rclpy raises several exception types for a wrong type
        raise ParameterError(f"parameter {name!r}: {exc}") from None
    if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if isinstance(default, float):
        if not isinstance(value, float) or not math.isfinite(value):
            raise ParameterError(f"parameter {name!r}={value!r} must be a finite number")
    if isinstance(default, list) and default and isinstance(default[0], float):
        value = [float(a) for a in value]
        if not all(math.isfinite(a) for a in value):
            raise ParameterError(f"parameter {name!r}={value!r} must contain finite numbers")
    if choices is not None and value not in choices:
        raise ParameterError(f"parameter {name!r}={value!r} must be one of {list(choices)}")
    if check is not None and not check(value):
        raise ParameterError(f"parameter {name!r}={value!r} must be {requirement}")
    return value


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def run_node(factory: Callable[[], Any], name: str, args: list[str] | None = None) -> int:
    """Run a node built by ``factory`` and return the process exit code.

    The node may define ``done`` (bool: stop spinning), ``exit_code`` (int)
    and ``on_shutdown()`` (called once before the node is destroyed, also on
    Ctrl-C or SIGTERM).
    """
    try:
        rclpy.init(args=args if args is not None else sys.argv)
    except Exception as exc:  # noqa: BLE001 - bad --ros-args / params file / ROS_DOMAIN_ID
        print(f"[{name}] invalid arguments or parameters file: {exc}", file=sys.stderr,
              flush=True)
        return EXIT_BAD_PARAMETER
    # SIGTERM (the graph runner's stop signal) behaves like Ctrl-C.
    signal.signal(signal.SIGTERM, _interrupt)
    node = None
    code = 0
    try:
        try:
            node = factory()
        except (ParameterError, ValueError) as exc:
            print(f"[{name}] invalid parameters: {exc}", file=sys.stderr, flush=True)
            return EXIT_BAD_PARAMETER
        executor = rclpy.executors.SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok() and not getattr(node, "done", False):
            executor.spin_once(timeout_sec=0.1)
        code = int(getattr(node, "exit_code", 0))
    except (KeyboardInterrupt, ExternalShutdownException):
        code = int(getattr(node, "exit_code", 0)) if node is not None else 130
    finally:
        if node is not None:
            shutdown = getattr(node, "on_shutdown", None)
            if shutdown is not None:
                shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
    return code


def declare_positive_group(node: Any, prefix: str, defaults: dict[str, float]) -> dict[str, float]:
    """Declare ``prefix.<key>`` for each default (finite, > 0) and return the values.

    Used for physical parameter sets such as ``kinematics.l`` or ``dynamics.m``,
    which a params file writes as a nested mapping.
    """
    return {
        key: declare(node, f"{prefix}.{key}", float(value), lambda a: a > 0, "> 0")
        for key, value in defaults.items()
    }


QOS_RELIABILITY = {"reliable": ReliabilityPolicy.RELIABLE,
                   "best_effort": ReliabilityPolicy.BEST_EFFORT}


def declare_qos(node: Any, default_depth: int = 100) -> QoSProfile:
    """The node's topic QoS from ``qos_reliability`` and ``qos_depth`` (keep-last, volatile).

    All nodes of a graph should use the same reliability: a reliable
    subscription does not match a best-effort publisher (DDS rule).
    """
    reliability = declare(node, "qos_reliability", "reliable", choices=tuple(QOS_RELIABILITY))
    depth = declare(node, "qos_depth", default_depth, lambda a: 1 <= a <= 10000, "in 1..10000")
    return QoSProfile(depth=depth, reliability=QOS_RELIABILITY[reliability])


def decode_errors(node: Any) -> int:
    """Malformed samples the node's subscriptions dropped (0 where the backend does not say)."""
    return sum(int(getattr(s, "decode_errors", 0)) for s in node.subscriptions)


_PROCESS_START = time.monotonic()


def process_stats() -> dict[str, float]:
    """CPU seconds, wall seconds and peak RSS of this process, for node summaries."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    wall = time.monotonic() - _PROCESS_START
    cpu = usage.ru_utime + usage.ru_stime
    return {"cpu_s": cpu, "process_wall_s": wall, "cpu_fraction": cpu / wall if wall else 0.0,
            "max_rss_mb": usage.ru_maxrss / 1024.0}
