"""The graph's processes: start one (a node alone or a container), stop them all.

Each process is started as ``ros2 run`` would start the node (``python -m <module>``,
or ``nh_bringup.container`` for a composed group) with its log file in the run
directory, in its own process group and with SIGTERM on the runner's death (no
orphans). Stopping escalates SIGINT (clean shutdown, summaries written) -> SIGTERM ->
SIGKILL; :func:`wait_until_idle` lets the recorder finish its backlog first.
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from nh_bringup.container import NO_INTRA_PROCESS
from nh_bringup.graph_config import MODULES, GraphRun, namespaced_args, node_extra_args


def _die_with_parent() -> None:
    """Child-side: receive SIGTERM when the runner dies (Linux prctl PR_SET_PDEATHSIG)."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)
    except OSError:
        pass
    os.setsid()  # own process group: a Ctrl-C reaches the runner, which stops the nodes


@dataclass
class Child:
    """One process of the graph: a node, or a container of several (``--compose``)."""

    name: str  # the node's name, or "container_<node>+<node>..."
    proc: subprocess.Popen
    log_path: Path
    summary_paths: dict[str, Path]  # node -> the summary file it writes at the end
    exit_code: int | None = None

    @property
    def nodes(self) -> list[str]:
        return list(self.summary_paths)


def start_child(run: GraphRun, nodes: list[str], env: dict[str, str]) -> Child:
    """Start one process: a node alone (its own module, as ``ros2 run`` does) or a
    container holding several nodes."""
    args: list[str] = []
    summaries = {node: run.run_dir / f"{node}.summary.json" for node in nodes}
    for i, node in enumerate(nodes):
        node_args = run.node_args(node, summaries[node])
        args += (node_args if i == 0 else node_args[3:]) + node_extra_args(run, node)
    name = nodes[0] if len(nodes) == 1 else "container_" + "+".join(nodes)
    if run.namespace:
        args = namespaced_args(run, args, name)
    if len(nodes) == 1:
        cmd = [sys.executable, "-u", "-m", MODULES[name], *args]
    else:
        flags = [] if run.intra_process else [NO_INTRA_PROCESS]
        cmd = [sys.executable, "-u", "-m", "nh_bringup.container", *nodes, *flags, *args]
    backends = {run.backends[n] for n in nodes if n in run.backends}
    if len(backends) > 1:
        raise SystemExit(f"graph: nodes {nodes} share a process but not a backend "
                         f"({sorted(backends)})")
    if backends:
        env = {**env, "NH_ROS_BACKEND": backends.pop()}
    log_path = run.run_dir / f"{name}.log"
    log = open(log_path, "w")  # noqa: SIM115 - closed when the run ends
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                            preexec_fn=_die_with_parent)
    return Child(name, proc, log_path, summaries)


def stop_children(children: list[Child], grace: float = 10.0) -> None:
    """SIGINT (clean shutdown with summaries), then SIGTERM, then SIGKILL."""
    for sig, wait in ((signal.SIGINT, grace), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
        alive = [c for c in children if c.proc.poll() is None]
        if not alive:
            break
        for c in alive:
            try:
                c.proc.send_signal(sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + wait
        for c in alive:
            try:
                c.proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
    for c in children:
        c.exit_code = c.proc.poll()


def cpu_ticks(pid: int) -> int | None:
    """User + system clock ticks of a process so far (Linux /proc), None if it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return int(fields[11]) + int(fields[12])


def wait_until_idle(pid: int, quiet_s: float = 0.5, limit_s: float = 30.0) -> None:
    """Wait until a process has used (almost) no CPU for ``quiet_s``: a recorder that
    has written the backlog its reliable readers still held (on a loaded machine it may
    lag the producers by seconds). At least ``quiet_s``, at most ``limit_s``."""
    tick = 1.0 / os.sysconf("SC_CLK_TCK")
    deadline = time.monotonic() + limit_s
    before = cpu_ticks(pid)
    while before is not None and time.monotonic() < deadline:
        time.sleep(quiet_s)
        now = cpu_ticks(pid)
        if now is None or (now - before) * tick < 0.05 * quiet_s:
            return
        before = now
