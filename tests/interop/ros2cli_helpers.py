"""Project nodes as real processes on a private domain, and real ``ros2`` commands
against them (several at once: each command costs a second of start-up).

Used by ``test_ros2cli.py``: a :class:`Graph` is one set of nodes on one backend
(``dds`` = this runtime, ``rclpy`` = real rclpy) on its own DDS domain, so a runtime
graph and an rclpy graph can run side by side and every command is run against both.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import tempfile
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from dds_domains import claim_domain

NODE_MODULES = {"plant": "nh_plant.plant_node",
                "kinematic_stabilizer": "nh_kinematic_stabilizer.stabilizer_node",
                "adaptive_tracker": "nh_adaptive_tracker.tracker_node"}
CLI_TIMEOUT = 60.0


@dataclass
class Graph:
    """Nodes of one backend on one private domain, plus ``ros2`` commands against them."""

    ros2: Any  # conftest.Ros2 on this graph's domain
    backend: str
    lock_fd: int
    logs: Path
    nodes: dict[str, subprocess.Popen] = field(default_factory=dict)
    _outputs: list[IO[str]] = field(default_factory=list)

    @classmethod
    def start(cls, session: Any, backend: str, nodes: dict[str, list[str]],
              salt: int) -> Graph:
        """Start ``nodes`` (name -> ROS arguments) on a domain of their own."""
        did, fd = claim_domain(os.getpid() * 11 + salt * 17)
        graph = cls(type(session)(base_env=session.base_env, domain=did), backend, fd,
                    Path(tempfile.mkdtemp(prefix=f"nh_ros2cli_{backend}_")))
        for name, args in nodes.items():
            out = open(graph.logs / f"{name}.log", "w")  # noqa: SIM115 - closed in stop()
            graph._outputs.append(out)
            graph.nodes[name] = subprocess.Popen(
                [session.python, "-m", NODE_MODULES[name], "--ros-args", *args],
                env=graph.ros2.env(backend), stdout=out, stderr=subprocess.STDOUT)
        return graph

    def log(self, name: str) -> str:
        return (self.logs / f"{name}.log").read_text(errors="replace")

    def diagnosis(self, tail: int = 60) -> str:
        """What each node is doing: alive or its exit code, every thread's Python stack
        (SIGUSR1 makes a node print them, see nh_node_tools) and its log's last lines."""
        parts = []
        for name, proc in self.nodes.items():
            running = proc.poll() is None
            state = "running" if running else f"exited {proc.returncode}"
            if running:
                before = len(self.log(name))
                proc.send_signal(signal.SIGUSR1)
                end = time.monotonic() + 5.0
                while time.monotonic() < end and "most recent call first" not in self.log(
                        name)[before:]:
                    time.sleep(0.1)
            lines = self.log(name).splitlines()[-tail:]
            parts.append(f"--- {name} ({self.backend}, {state}), last lines of its log:\n"
                         + "\n".join(lines))
        return "\n".join(parts)

    def cli(self, line: str, **extra: str) -> subprocess.Popen:
        """Start ``ros2 ...`` (a bash line) in this graph's domain."""
        return subprocess.Popen(["bash", "-c", line], env=self.ros2.env(**extra),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def wait_for_nodes(self, timeout: float = 60.0) -> None:
        """Until ``ros2 node list`` shows every node (its parameter services up too)."""
        want = {f"/{n}" for n in self.nodes}
        end, seen = time.monotonic() + timeout, ""
        while time.monotonic() < end:
            for name, proc in self.nodes.items():
                assert proc.poll() is None, f"{name} ({self.backend}) exited:\n{self.log(name)}"
            seen = finish(self.cli("ros2 node list --no-daemon"), check=False).stdout
            if want <= set(seen.split()):
                return
        raise AssertionError(f"{self.backend}: nodes {sorted(want)} not all listed; saw {seen!r}")

    def stop(self) -> None:
        for proc in self.nodes.values():
            if proc.poll() is None:
                proc.terminate()
        for proc in self.nodes.values():
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        for out in self._outputs:
            out.close()
        shutil.rmtree(self.logs, ignore_errors=True)
        os.close(self.lock_fd)


def finish(proc: subprocess.Popen, timeout: float = CLI_TIMEOUT,
           check: bool = True) -> subprocess.CompletedProcess:
    """Wait for a started command; its output, or an assertion naming what it printed."""
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        raise AssertionError(f"{proc.args!r} timed out\nstdout:\n{out}\nstderr:\n{err}") from None
    done = subprocess.CompletedProcess(proc.args, proc.returncode, out, err)
    if check and proc.returncode != 0:
        raise AssertionError(f"{proc.args!r} exited {proc.returncode}\nstdout:\n{out}\n"
                             f"stderr:\n{err}")
    return done


def run_on(graphs: Iterable[Graph], line: str, **extra: str) -> dict[str, str]:
    """The same command against each graph at once: backend -> stdout."""
    started = {g.backend: g.cli(line, **extra) for g in graphs}
    return {backend: finish(proc).stdout for backend, proc in started.items()}


def run_batch(jobs: list[tuple[Graph, str]], parallel: int = 6,
              check: bool = True) -> list[subprocess.CompletedProcess]:
    """Many commands, ``parallel`` at a time (each is mostly a Python start-up and a
    wait for discovery), results in the order given."""
    results: list[subprocess.CompletedProcess | None] = [None] * len(jobs)
    running: list[tuple[int, subprocess.Popen]] = []
    for index, (graph, line) in enumerate(jobs):
        running.append((index, graph.cli(line)))
        if len(running) >= parallel:
            i, proc = running.pop(0)
            results[i] = _finish_on(jobs[i][0], proc, check)
    for i, proc in running:
        results[i] = _finish_on(jobs[i][0], proc, check)
    return results  # type: ignore[return-value]


def _finish_on(graph: Graph, proc: subprocess.Popen, check: bool) -> subprocess.CompletedProcess:
    """:func:`finish`, and on failure what the graph's nodes were doing."""
    try:
        return finish(proc, check=check)
    except AssertionError as failure:
        raise AssertionError(f"{failure}\n{graph.diagnosis()}") from None


def poll(what: str, probe: Callable[[], tuple[bool, str]], timeout: float = 60.0,
         explain: Callable[[], str] | None = None) -> str:
    """Repeat ``probe`` (-> (done, what it saw)) until done; fail with the last sight
    and, if given, ``explain()`` (e.g. :meth:`Graph.diagnosis`)."""
    end, seen = time.monotonic() + timeout, ""
    while time.monotonic() < end:
        done, seen = probe()
        if done:
            return seen
    more = f"\n{explain()}" if explain is not None else ""
    raise AssertionError(f"{what}: not seen within {timeout} s; last saw:\n{seen}{more}")


def without_gids(text: str) -> str:
    """``ros2 topic info -v`` output with the endpoints' GIDs (different in every run)
    blanked."""
    return re.sub(r"^GID: .*$", "GID: <gid>", text, flags=re.MULTILINE)
