"""One graph run from start to end: :func:`run_graph`.

Prepares the run directory (run parameters for the bag, an old bag replaced), starts
every process, shows progress (:class:`ProgressMonitor`: sim time, rho, distance to the
goal), stops everything on completion (the plant reaches ``t_final``), Ctrl-C, SIGTERM
(``kill``, a CI job's or a service manager's stop: the same clean stop, exit code 143),
the wall-clock timeout or the death of a node (producers first, the recorder once it
has written its backlog), and writes the summary with the failure, if any, named.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from nh_dds_runtime.signals import deferrable
from nh_node_tools.files import EXIT_DISK_FULL, describe_os_error, write_summary

from nh_bringup.graph_config import RECORDER, GraphRun
from nh_bringup.graph_environment import jazzy_environment
from nh_bringup.graph_processes import Child, start_child, stop_children, wait_until_idle
from nh_bringup.graph_summary import collect_summary, recording_problem


class ProgressMonitor:
    """Listens to /desired_velocity (best effort, depth 1) for progress lines."""

    def __init__(self, run: GraphRun) -> None:
        from nh_dds_runtime.seam import (
            ExternalShutdownException,
            Node,
            QoSProfile,
            ReliabilityPolicy,
            import_message,
            rclpy,
        )

        self.rclpy = rclpy
        self._shut_down = ExternalShutdownException
        rclpy.init(args=[])
        msg_type = import_message("nh_msgs/msg/ReducedVelocityStamped")
        self.node = Node("graph_monitor")
        qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
        ns = "/" + run.namespace.strip("/") if run.namespace.strip("/") else ""
        self.node.create_subscription(msg_type, f"{ns}/desired_velocity", self.on_msg, qos)
        self.last: tuple[float, float, list[float]] | None = None
        self.t0: int | None = None

    def on_msg(self, msg) -> None:
        ns = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
        if self.t0 is None:
            self.t0 = ns
        self.last = ((ns - self.t0) * 1e-9, float(msg.rho), list(msg.z))

    def spin(self, seconds: float) -> None:
        """Sleep, then take the latest sample: the reader keeps only one (keep-last 1),
        so the monitor wakes twice a second instead of once per message."""
        time.sleep(seconds)
        try:
            self.rclpy.spin_once(self.node, timeout_sec=0.0)
        except self._shut_down:  # a signal shut the context down before its handler ran
            raise Terminated() from None

    def close(self) -> None:
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def write_run_metadata(run: GraphRun) -> Path:
    """The run's parameters (params file + overrides) as YAML, stored in the bag."""
    import yaml
    from nh_dds_runtime.params_yaml import read_params_document

    params = read_params_document(run.params_file)  # the nodes' reader: rcl typing
    meta = {"system": run.system, "params_file": str(run.params_file),
            "parameters": params, "overrides": list(run.overrides)}
    path = run.run_dir / "run_params.yaml"
    path.write_text(yaml.safe_dump(meta, sort_keys=False))
    return path


def replace_old_bag(bag_dir: Path) -> None:
    """A run directory used again: its previous bag goes (the recorder, like ``ros2 bag
    record``, refuses to write into an existing bag directory); anything else is kept."""
    import shutil

    if bag_dir.is_dir():
        names = {p.name for p in bag_dir.iterdir()}
        if names <= {"metadata.yaml", ".metadata.yaml.tmp", f"{bag_dir.name}_0.mcap"}:
            shutil.rmtree(bag_dir)


class Terminated(Exception):
    """SIGTERM reached the runner: stop the graph as Ctrl-C does."""


@contextlib.contextmanager
def _sigterm_stops_the_graph() -> Iterator[None]:
    """SIGTERM raises :class:`Terminated` once (a second one during the stop does not cut
    the children's clean shutdown short). The monitor's rclpy context chains to this
    handler after shutting itself down, as it chains SIGINT to KeyboardInterrupt."""
    if threading.current_thread() is not threading.main_thread():
        yield  # signals reach the main thread only
        return
    raised = []

    def handler(signum: int, frame: object) -> None:
        if not raised:
            raised.append(signum)
            raise Terminated()

    # deferrable: the monitor takes samples through the runtime (nh_dds_runtime.signals)
    previous = signal.signal(signal.SIGTERM, deferrable(handler))
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def run_graph(run: GraphRun) -> tuple[int, dict]:
    """Start the graph, supervise it and return (exit code, summary)."""
    with _sigterm_stops_the_graph():
        return _run_graph(run)


def _run_graph(run: GraphRun) -> tuple[int, dict]:
    run.run_dir.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    if "rclpy" in run.backends.values():
        env = jazzy_environment(env)
    if run.domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(run.domain_id)
    os.environ.update({k: env[k] for k in ("ROS_DOMAIN_ID",) if k in env})
    children: list[Child] = []
    say = (lambda *a: None) if run.quiet else (lambda *a: print(*a, flush=True))
    monitor = None
    code = 0
    failure = ""
    started = time.monotonic()
    try:
        if run.record:
            write_run_metadata(run)
            replace_old_bag(run.bag_dir)
        for nodes in run.processes():
            children.append(start_child(run, nodes, env))
        say(f"[graph] {run.system}: started {', '.join(c.name for c in children)} "
            f"(logs in {run.run_dir})")
        monitor = ProgressMonitor(run) if not run.quiet else None
        last_print = time.monotonic()
        plant = next(c for c in children if "plant" in c.nodes)
        while True:
            if monitor is not None:
                monitor.spin(0.25)
            else:
                time.sleep(0.05)
            dead = [c for c in children if c.proc.poll() is not None]
            if plant in dead and plant.proc.returncode == 0:
                break  # completion: the plant reached t_final
            bad = [c for c in dead if c is not plant or c.proc.returncode != 0]
            if bad:
                c = bad[0]
                failure = (disk_full_failure(run, c) if c.proc.returncode == EXIT_DISK_FULL
                           else f"node '{c.name}' died (exit code {c.proc.returncode})")
                code = 1
                break
            if run.timeout and time.monotonic() - started > run.timeout:
                failure = f"run exceeded the wall-clock timeout of {run.timeout} s"
                code = 1
                break
            if monitor is not None and time.monotonic() - last_print >= run.progress_period:
                last_print = time.monotonic()
                if monitor.last is not None:
                    t, rho, z = monitor.last
                    say(f"[graph] t={t:8.2f} s  rho={rho:.3e}  |z|={np.linalg.norm(z):.3e}")
    except KeyboardInterrupt:
        failure = "interrupted (Ctrl-C)"
        code = 130
    except Terminated:
        failure = "terminated (SIGTERM)"
        code = 143
    except OSError as exc:  # e.g. the run directory full before the start
        failure = f"{describe_os_error(exc)}: {exc.filename or run.run_dir}"
        code = 1
    finally:
        # Producers first; the recorder last, once it has written its backlog, so
        # that it records everything that was published.
        stop_children([c for c in children if c.nodes != [RECORDER[0]]])
        recorder = [c for c in children if c.nodes == [RECORDER[0]]]
        if recorder:
            wait_until_idle(recorder[0].proc.pid)
            stop_children(recorder)
        if monitor is not None:
            monitor.close()
    summary = collect_summary(run, children, time.monotonic() - started)
    if not failure and "recording" in summary:
        rec = summary["nodes"].get("recorder", {})
        # A best_effort graph may lose messages (reported, not a failure); nothing else.
        lossy = any("best_effort" in q for q in rec.get("requested_qos", {}).values())
        problem = recording_problem(summary["recording"], allow_drops=lossy)
        if problem:
            failure = f"recording check: {problem}"
            code = 1
    if failure:
        summary["failure"] = failure
        print(f"[graph] FAILED: {failure}", file=sys.stderr, flush=True)
        for c in children:
            if c.exit_code not in (0, None, -2):
                print(f"--- last lines of {c.name}.log ---\n{_tail(c.log_path)}", file=sys.stderr)
    write_summary(run.run_dir / "summary.json", summary,
                  lambda line: print(f"[graph] {line}", file=sys.stderr, flush=True))
    return code, summary


def disk_full_failure(run: GraphRun, child: Child) -> str:
    """The one line for a node that stopped because it could not write (EXIT_DISK_FULL)."""
    where = run.bag_dir if RECORDER[0] in child.nodes else run.run_dir
    try:
        st = os.statvfs(where if where.exists() else run.run_dir)
        free = f"{st.f_bavail * st.f_frsize} bytes free"
    except OSError:
        free = "free space unknown"
    return (f"disk full: node '{child.name}' could not write {where} ({free}; exit code "
            f"{EXIT_DISK_FULL}); graph stopped")


def _tail(path: Path, lines: int = 15) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return ""
