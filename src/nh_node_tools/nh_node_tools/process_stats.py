"""CPU, memory and garbage-collector figures of a node's process, for its summary.

- :class:`ActiveCpu`: CPU per wall second while the node works (first to last mark).
- :class:`GcPauses` (:data:`GC_PAUSES`): the cyclic collector's collections and pauses.
- :func:`peak_rss_mb`: the process's own peak resident memory.
- :func:`process_stats`: all of them, with the backend, for a node summary.
"""

from __future__ import annotations

import gc
import resource
import time
from collections.abc import Mapping

from nh_dds_runtime.seam import BACKEND

from nh_node_tools import dds_log


class GcPauses:
    """Python's cyclic garbage collector while the nodes spin: collections and pauses.

    A collection runs inside whichever callback allocated last, so its pause is that
    callback's latency. Start-up leaves ~65k tracked objects (modules, message classes,
    parameter trees); :meth:`start` freezes them (``gc.freeze``) before the first spin,
    so a collection in the loop walks only what the loop allocated. Measured (composed
    realtime, 20 s, 3 runs each): without the freeze one gen-1 collection of 2.1-2.8 ms
    per run, a missed 500 Hz period; with it no collection above 0.4 ms.
    """

    def __init__(self) -> None:
        self.collections = 0
        self.longest_s = 0.0
        self.total_s = 0.0
        self._began = 0.0

    def start(self) -> None:
        """Collect and freeze what start-up left, then time every later collection."""
        gc.collect()
        gc.freeze()
        if self not in gc.callbacks:
            gc.callbacks.append(self)

    def __call__(self, phase: str, info: Mapping[str, int]) -> None:
        if phase == "start":
            self._began = time.perf_counter()
            return
        pause = time.perf_counter() - self._began
        self.collections += 1
        self.total_s += pause
        self.longest_s = max(self.longest_s, pause)

    def stats(self) -> dict[str, float]:
        return {"gc_collections": self.collections,
                "gc_longest_pause_ms": self.longest_s * 1e3,
                "gc_total_pause_ms": self.total_s * 1e3,
                "gc_frozen_objects": gc.get_freeze_count()}


#: The process's collector watch (run_nodes starts it; node summaries report it).
GC_PAUSES = GcPauses()


_PROCESS_START = time.monotonic()


class ActiveCpu:
    """CPU use of a node while it works: from its first ``mark()`` (first step or
    message) to its last, so neither start-up (imports, discovery) nor the idle tail
    after the work (a controller outliving the plant, a container shutting down)
    dilutes a steady-state figure."""

    def __init__(self) -> None:
        self._start: tuple[float, float] | None = None
        self._last_wall = 0.0

    def mark(self) -> None:
        """The node worked now (call at every step or message: one clock read)."""
        now = time.monotonic()
        if self._start is None:
            self._start = (time.process_time(), now)
        self._last_wall = now

    def fraction(self) -> float | None:
        """CPU seconds per wall second from the first ``mark()`` to the last; None before
        two marks. The CPU is read now (reading it per mark would cost a system call per
        step), so the tail's few milliseconds count: a little high, never diluted."""
        if self._start is None:
            return None
        wall = self._last_wall - self._start[1]
        return (time.process_time() - self._start[0]) / wall if wall > 0 else None


def peak_rss_mb() -> float:
    """Peak resident memory of this process image, MiB: Linux's VmHWM. getrusage's
    ``ru_maxrss`` survives exec, so a node started by a large process (a test worker,
    a bench) would report its parent's size (832 MB for a 52 MB tracker); elsewhere it
    is all there is."""
    try:
        with open("/proc/self/status", "rb") as status:
            for line in status:
                if line.startswith(b"VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except (OSError, ValueError, IndexError):
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def process_stats(active: ActiveCpu | None = None) -> dict[str, float | str | None]:
    """The backend (rclpy or dds), CPU seconds, wall seconds and peak RSS of this process,
    for node summaries (and the steady-state ``active_cpu_fraction`` when an
    :class:`ActiveCpu` is given; the collector's pauses once :data:`GC_PAUSES` runs)."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    wall = time.monotonic() - _PROCESS_START
    cpu = usage.ru_utime + usage.ru_stime
    out: dict[str, float | str | None] = {
        "backend": BACKEND, "cpu_s": cpu, "process_wall_s": wall,
        "cpu_fraction": cpu / wall if wall else 0.0, "max_rss_mb": peak_rss_mb()}
    if active is not None:
        out["active_cpu_fraction"] = active.fraction()
    if GC_PAUSES in gc.callbacks:
        out.update(GC_PAUSES.stats())
    if dds_log.suppressed() is not None:
        out["dds_log_lines_suppressed"] = dds_log.suppressed()
    return out
