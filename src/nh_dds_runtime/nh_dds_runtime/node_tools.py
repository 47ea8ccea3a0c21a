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

import contextlib
import cProfile
import math
import os
import resource
import signal
import sys
import time
from collections.abc import Callable, Iterator, Sequence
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


@contextlib.contextmanager
def _profiled(name: str) -> Iterator[None]:
    """Profile the spin loop into ``$NH_PROFILE_DIR/<name>.prof`` when that is set
    (a developer's tool: ``python -m pstats`` or snakeviz read the file)."""
    directory = os.environ.get("NH_PROFILE_DIR", "").strip()
    if not directory:
        yield
        return
    profile = cProfile.Profile()
    profile.enable()
    try:
        yield
    finally:
        profile.disable()
        os.makedirs(directory, exist_ok=True)
        profile.dump_stats(os.path.join(directory, f"{name}.prof"))
        with open(os.path.join(directory, f"{name}.threads.txt"), "w") as out:
            out.write(_thread_cpu_table())


def _thread_cpu_table() -> str:
    """CPU seconds and context switches of each thread of this process (Linux /proc):
    shows how much of a node's CPU is Python and how much DDS's receive threads."""
    task_dir = "/proc/self/task"
    if not os.path.isdir(task_dir):
        return "no /proc on this system\n"
    tick = os.sysconf("SC_CLK_TCK")
    rows = []
    for tid in sorted(os.listdir(task_dir)):
        try:
            with open(f"{task_dir}/{tid}/stat") as f:
                stat = f.read()
            with open(f"{task_dir}/{tid}/status") as f:
                status = dict(line.split(":", 1) for line in f if ":" in line)
        except OSError:
            continue
        thread = stat[stat.index("(") + 1:stat.rindex(")")]
        fields = stat[stat.rindex(")") + 2:].split()
        rows.append(f"{thread:16s} user {int(fields[11]) / tick:7.2f} s  sys "
                    f"{int(fields[12]) / tick:7.2f} s  switches voluntary "
                    f"{status.get('voluntary_ctxt_switches', '?').strip()} involuntary "
                    f"{status.get('nonvoluntary_ctxt_switches', '?').strip()}")
    return "\n".join(rows) + "\n"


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
        with _profiled(name):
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


def declare_scheduling(node: Any, mode: str) -> tuple[int, list[int]]:
    """Declare ``thread_priority`` and ``cpu_affinity`` (ros2_control's names) and apply them.

    ``thread_priority``: 0 keeps normal scheduling; 1..99 runs every thread of
    this process (the DDS receive threads too: they deliver the data) under
    SCHED_FIFO at that priority, as ros2_control's control node does for its
    loop -- in ``realtime`` mode only: a lockstep graph runs flat out, and FIFO
    threads that never sleep would starve the rest of the machine.
    ``cpu_affinity``: CPUs every thread may run on ([-1] = any; as ros2_control,
    -1 means "not set": an empty list would not be an integer array in ROS).
    Without the privilege (CAP_SYS_NICE / an rtprio limit) or with CPUs the
    machine lacks, the node warns and runs unpinned at normal priority.
    """
    priority = declare(node, "thread_priority", 0, lambda a: 0 <= a <= 99, "in 0..99")
    pinned = declare(node, "cpu_affinity", [-1], lambda a: a == [-1] or (
        len(a) > 0 and all(c >= 0 for c in a)), "[-1] (any CPU) or a list of CPU numbers >= 0")
    cpus = [] if pinned == [-1] else sorted(set(pinned))
    log = node.get_logger()
    if cpus:
        problem = _for_every_thread(lambda tid: os.sched_setaffinity(tid, cpus))
        if problem:
            log.warn(f"cpu_affinity {cpus} not applied: {problem}")
        else:
            log.info(f"all threads pinned to CPUs {cpus}")
    if priority and mode != "realtime":
        log.info(f"thread_priority {priority} not applied: it is for realtime mode only")
    elif priority:
        param = os.sched_param(priority) if hasattr(os, "sched_param") else None
        problem = _for_every_thread(
            lambda tid: os.sched_setscheduler(tid, os.SCHED_FIFO, param))
        if problem:
            log.warn(f"thread_priority {priority} not applied: {problem}")
        else:
            log.info(f"SCHED_FIFO priority {priority} on all threads")
    return priority, cpus


def _for_every_thread(apply: Callable[[int], Any]) -> str | None:
    """Apply a per-thread scheduling call to every thread of this process (Linux);
    None, or why it could not be done. Threads started later inherit the setting."""
    if not hasattr(os, "sched_setscheduler") or not os.path.isdir("/proc/self/task"):
        return "needs Linux"
    try:
        for tid in os.listdir("/proc/self/task"):
            try:
                apply(int(tid))
            except ProcessLookupError:
                continue  # the thread ended meanwhile
    except PermissionError:
        return "not permitted (needs CAP_SYS_NICE or an rtprio limit, see `ulimit -r`)"
    except OSError as exc:
        return str(exc)
    return None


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


class ActiveCpu:
    """CPU use of a node while it works: from ``mark()`` (its first step or message)
    on, so start-up (imports, discovery) does not dilute a steady-state figure."""

    def __init__(self) -> None:
        self._start: tuple[float, float] | None = None

    def mark(self) -> None:
        """Start measuring (only the first call counts)."""
        if self._start is None:
            self._start = (time.process_time(), time.monotonic())

    def fraction(self) -> float | None:
        """CPU seconds per wall second since ``mark()``; None before it or at once after."""
        if self._start is None:
            return None
        wall = time.monotonic() - self._start[1]
        return (time.process_time() - self._start[0]) / wall if wall > 0 else None


def process_stats(active: ActiveCpu | None = None) -> dict[str, float | None]:
    """CPU seconds, wall seconds and peak RSS of this process, for node summaries
    (and the steady-state ``active_cpu_fraction`` when an :class:`ActiveCpu` is given)."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    wall = time.monotonic() - _PROCESS_START
    cpu = usage.ru_utime + usage.ru_stime
    out: dict[str, float | None] = {
        "cpu_s": cpu, "process_wall_s": wall, "cpu_fraction": cpu / wall if wall else 0.0,
        "max_rss_mb": usage.ru_maxrss / 1024.0}
    if active is not None:
        out["active_cpu_fraction"] = active.fraction()
    return out
