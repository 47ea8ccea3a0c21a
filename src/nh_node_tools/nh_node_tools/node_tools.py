"""Small helpers every project node uses, identical on both backends.

- :func:`run_node` / :func:`run_nodes`: the ``main()`` body of a node (or of several
  composed in one process): reads the command line with the project's params reader
  (``nh_dds_runtime.params_yaml``, rcl's rules) so that a bad argument or params
  file is one line on stderr and exit code 2 on both backends, init, build (bad
  parameters -> one line, exit code 2), warn about overrides a node ignores, spin
  until a node says it is done or the process is interrupted, then write the
  summaries and shut down cleanly.
- :func:`declare_from_schema`: declare every parameter of the node's schema
  (``nh_node_tools.schema``) with a ``ParameterDescriptor`` (description, range,
  additional constraints, read-only) and validate it, so every invalid parameter
  is refused at start-up with its name in the message.
- scheduling (:func:`apply_scheduling`), topic QoS (:func:`qos_profile`) and
  :func:`write_node_summary` (the process's CPU, memory and collector figures are
  :mod:`nh_node_tools.process_stats`). The watch on the inputs' publishers is
  :mod:`nh_node_tools.publisher_watch` (``PublisherWatch``).
"""

from __future__ import annotations

import contextlib
import cProfile
import faulthandler
import operator
import os
import signal
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any

from nh_dds_runtime.arguments import RosArgs, parse_ros_args
from nh_dds_runtime.seam import (
    BACKEND,
    ExternalShutdownException,
    ParameterDescriptor,
    QoSProfile,
    ReliabilityPolicy,
    rclpy,
)
from nh_dds_runtime.signals import deferrable

from nh_node_tools import dds_log, files
from nh_node_tools.endpoints import publisher_gids, samples_in_process
from nh_node_tools.process_stats import GC_PAUSES
from nh_node_tools.schema import ParamSpec, load_schema, override_warnings

EXIT_BAD_PARAMETER = 2
EXIT_RUNTIME_FAILURE = 3
EXIT_DISK_FULL = files.EXIT_DISK_FULL  # 4: could not write (no space left), named by the runner
#: Seconds a container keeps spinning after one of its nodes is done.
DRAIN_S = 0.5


class ParameterError(ValueError):
    """An invalid node parameter (named in the message)."""


def _ranges() -> tuple[type, type]:
    if BACKEND == "rclpy":
        from rcl_interfaces.msg import FloatingPointRange, IntegerRange
    else:
        from nh_dds_runtime.parameters import FloatingPointRange, IntegerRange
    return FloatingPointRange, IntegerRange


def descriptor(spec: ParamSpec) -> Any:
    """The ``ParameterDescriptor`` of a schema entry (``ros2 param describe`` shows it):
    description, the closed range where rcl can express it, the other checks in words."""
    desc = ParameterDescriptor(description=spec.description,
                               additional_constraints=spec.requirement(),
                               read_only=spec.read_only)
    if spec.bounds is not None and spec.type in ("int", "double"):
        floating, integer = _ranges()
        lo, hi = spec.bounds
        if spec.type == "double":
            desc.floating_point_range = [floating(from_value=float(lo), to_value=float(hi),
                                                  step=0.0)]
        else:
            desc.integer_range = [integer(from_value=int(lo), to_value=int(hi), step=1)]
    return desc


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _plain(value: Any) -> Any:
    """rclpy may return arrays as ``array.array``: plain lists, as the schema checks them."""
    if value is not None and not isinstance(value, (str, bytes, bool, int, float, list)):
        return list(value)
    return value


def declare_from_schema(node: Any, schema_name: str) -> dict[str, Any]:
    """Declare every parameter the schema of ``schema_name`` gives for the node's system
    and return the validated values (``{"dt": 0.002, "dynamics.m": 10.0, ...}``).

    ``system`` (when the node has it) is declared first: the other parameters' defaults
    and, for groups such as ``dynamics.*``, their existence depend on it. An invalid
    value raises :class:`ParameterError` naming the parameter (one line)."""
    schema = load_schema(schema_name)
    system = None
    values: dict[str, Any] = {}
    if "system" in schema:
        system = values["system"] = _declare(node, schema["system"], None)
    for spec in schema.for_system(system):
        if spec.name not in values:
            values[spec.name] = _declare(node, spec, system)
    node._nh_schema = (schema_name, system)  # for the override check of run_nodes
    return values


def _declare(node: Any, spec: ParamSpec, system: str | None) -> Any:
    try:
        param = node.declare_parameter(spec.name, spec.default(system), descriptor(spec))
    except Exception as exc:  # noqa: BLE001 - rclpy raises several types (type, range)
        raise ParameterError(f"parameter {spec.name!r} must be {spec.requirement() or spec.type}"
                             f" ({_one_line(exc)})") from None
    try:
        return spec.check(_plain(param.value), system, machine=True)
    except ValueError as exc:
        raise ParameterError(str(exc)) from None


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
    return run_nodes([factory], name, args)


def run_nodes(factories: Sequence[Callable[[], Any]], name: str,
              args: list[str] | None = None, intra_process: bool = False) -> int:
    """Run several nodes in this process on one executor (composition) until one is done.

    As in a ROS 2 component container the nodes share one context and one
    single-threaded executor, and still talk to each other over their topics.
    ``intra_process`` (this runtime only; rclpy has no such path): their samples to
    each other skip DDS, as rclcpp's ``use_intra_process_comms`` (nh_dds_runtime's
    ``intra_process``); other processes still get every sample over DDS.
    The first node whose ``done`` turns true ends the process (the plant, when it
    reaches ``t_final``); the exit code is the largest of the nodes' ``exit_code``.
    """
    argv = list(args if args is not None else sys.argv)
    dds_log.install()  # Cyclone DDS's own log lines: at most one of a kind per second
    # A crash in C code (SIGSEGV, SIGABRT) prints every thread's Python stack into the
    # node's log (the real stderr: descriptor 2 is the DDS log pipe now), so a rare
    # crash says where it happened; `kill -USR1 <pid>` prints them from a live node (what
    # a stuck node is doing; the ros2cli tests ask for it when a command times out).
    faulthandler.enable(file=sys.stderr, all_threads=True)
    faulthandler.register(signal.SIGUSR1, file=sys.stderr, all_threads=True)
    try:
        # The project's reader first (rcl's rules, one-line errors, duplicate keys refused)
        # on both backends; rclpy's own parse then sees only what this one accepted.
        ros_args = parse_ros_args(argv, strict=False)
        rclpy.init(args=argv)
    except Exception as exc:  # noqa: BLE001 - bad --ros-args / params file / ROS_DOMAIN_ID
        print(f"[{name}] invalid arguments or parameters file: {_one_line(exc)}",
              file=sys.stderr, flush=True)
        return EXIT_BAD_PARAMETER
    if intra_process and BACKEND == "dds":
        from nh_dds_runtime.context import get_default_context
        get_default_context().use_intra_process_comms = True
    # SIGTERM (the graph runner's stop signal) behaves like Ctrl-C -- once the node is out
    # of a DDS call that calls Python back (nh_dds_runtime.signals: raising there crashed
    # the binding).
    signal.signal(signal.SIGTERM, deferrable(_interrupt))
    nodes: list[Any] = []
    code = 0

    def exit_code() -> int:
        return max((int(getattr(n, "exit_code", 0)) for n in nodes), default=130)

    try:
        try:
            for factory in factories:
                nodes.append(factory())
        except (ParameterError, ValueError) as exc:
            print(f"[{name}] invalid parameters: {_one_line(exc)}", file=sys.stderr, flush=True)
            code = EXIT_BAD_PARAMETER
            return code
        for node in nodes:
            warn_ignored_overrides(node, ros_args)
        executor = single_threaded_executor(nodes[0].get_logger() if nodes else None)
        for node in nodes:
            executor.add_node(node)
        # asked between every two callbacks: C-level map, no generator frame per ask
        watched = [n for n in nodes if hasattr(n, "done")]
        is_done = operator.attrgetter("done")
        GC_PAUSES.start()
        with _profiled(name):
            while rclpy.ok() and not any(map(is_done, watched)):
                executor.spin_once(timeout_sec=0.1)
            finished = [n for n in nodes if getattr(n, "done", False)]
            if len(finished) < len(nodes):
                # Let the other nodes take what the finished one published last (a
                # composed recorder records the final state and command); the
                # finished node no longer runs.
                for node in finished:
                    executor.remove_node(node)
                drain_end = time.monotonic() + DRAIN_S
                while rclpy.ok() and time.monotonic() < drain_end:
                    executor.spin_once(timeout_sec=0.02)
        code = exit_code()
    except (KeyboardInterrupt, ExternalShutdownException):
        code = exit_code()
    except Exception:
        # Ctrl-C under real rclpy: its signal handler shuts the context down while a
        # callback runs, and the callback's publish then fails (RCLError). That is the
        # requested stop, not a failure; an error with the context alive still raises.
        if rclpy.ok():
            raise
        code = exit_code()
    finally:
        for node in nodes:
            shutdown = getattr(node, "on_shutdown", None)
            if shutdown is not None:
                with _signals_held():  # a second SIGINT/SIGTERM must not cut the summary short
                    shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
    return code


def single_threaded_executor(logger: Any = None) -> Any:
    """The runtime's executor, or on real rclpy the lean one (nh_node_tools.rclpy_executor:
    rclpy's own rebuilds its whole wait set before every wait)."""
    if BACKEND == "rclpy":
        from nh_node_tools.rclpy_executor import make_single_threaded_executor

        return make_single_threaded_executor(logger)
    return rclpy.executors.SingleThreadedExecutor()


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """SIGINT and SIGTERM ignored while a node writes its summary (the graph runner
    escalates SIGINT -> SIGTERM -> SIGKILL; only SIGKILL may end a slow shutdown)."""
    try:
        previous = {sig: signal.signal(sig, signal.SIG_IGN)
                    for sig in (signal.SIGINT, signal.SIGTERM)}
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def warn_ignored_overrides(node: Any, ros_args: RosArgs) -> None:
    """Warn (one line each) about overrides the node ignores: a misspelled or unknown name,
    a parameter of another node in this node's own section, an empty or mis-targeted
    params file. Real rclpy ignores undeclared overrides silently; the project warns
    because a misspelled name would otherwise leave a default in force unnoticed."""
    schema_name, system = getattr(node, "_nh_schema", (node.get_name(), None))
    for line in override_warnings(schema_name, node.get_fully_qualified_name(), system,
                                  ros_args.params, node.has_parameter):
        node.get_logger().warn(line)


def apply_scheduling(node: Any, values: Mapping[str, Any]) -> tuple[int, list[int]]:
    """Apply ``thread_priority`` and ``cpu_affinity`` (ros2_control's names).

    ``thread_priority``: 0 keeps normal scheduling; 1..99 runs every thread of
    this process (the DDS receive threads too: they deliver the data) under
    SCHED_FIFO at that priority, as ros2_control's control node does for its
    loop -- in ``realtime`` mode only: a lockstep graph runs flat out, and FIFO
    threads that never sleep would starve the rest of the machine.
    ``cpu_affinity``: CPUs every thread may run on ([-1] = any; as ros2_control,
    -1 means "not set": an empty list would not be an integer array in ROS).
    A CPU the machine lacks is refused by the schema (exit code 2); without the
    privilege (CAP_SYS_NICE / an rtprio limit) or with CPUs this process may not
    use, the node warns and runs unpinned at normal priority.
    """
    priority, pinned, mode = values["thread_priority"], values["cpu_affinity"], values["mode"]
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


QOS_RELIABILITY = {"reliable": ReliabilityPolicy.RELIABLE,
                   "best_effort": ReliabilityPolicy.BEST_EFFORT}


def qos_profile(values: Mapping[str, Any]) -> QoSProfile:
    """The node's topic QoS from ``qos_reliability`` and ``qos_depth`` (keep-last, volatile).

    All nodes of a graph should use the same reliability: a reliable
    subscription does not match a best-effort publisher (DDS rule).
    """
    return QoSProfile(depth=values["qos_depth"],
                      reliability=QOS_RELIABILITY[values["qos_reliability"]])


def decode_errors(node: Any) -> int:
    """Malformed samples the node's subscriptions dropped (0 where the backend does not say)."""
    return sum(int(getattr(s, "decode_errors", 0)) for s in node.subscriptions)


def write_node_summary(node: Any, path: str, summary: Mapping[str, Any]) -> bool:
    """A node's summary, written atomically (:func:`nh_node_tools.files.write_summary`); a
    failure (disk full, ...) is one ERROR line in the node's log, never a traceback."""
    if not path:
        return True
    gids = publisher_gids(node)
    if gids and "publisher_gids" not in summary:
        summary = {**summary, "publisher_gids": gids}
    in_process = samples_in_process(node)
    if in_process is not None:
        summary = {**summary, "samples_in_process": in_process}
    return files.write_summary(path, summary, node.get_logger().error) is None
