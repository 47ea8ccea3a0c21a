"""The performance targets of issue #12, declared once.

The graph and perf benches print each figure next to its target (``results/graph.md``,
``results/perf.md``) and ``performance_table.py`` judges the README's table against the
same objects, so a target changes in one place.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Target", "GRAPH", "RELAY_RATIO", "LIVE_VIEW", "PERF", "PER_CALL", "COMPILED_PER_CALL"]


@dataclass(frozen=True)
class Target:
    """``value <op> bound`` for one figure: ``at_least`` is >=, otherwise < (or <= with
    ``inclusive``); ``scale`` turns the stored value into the unit the text names."""

    figure: str
    bound: float
    unit: str
    at_least: bool = False
    inclusive: bool = False
    scale: float = 1.0
    note: str = ""

    def met(self, value: float | None) -> bool | None:
        """Whether a stored value meets the target; None where nothing was measured."""
        if value is None:
            return None
        v = value * self.scale
        if self.at_least:
            return v >= self.bound
        return v <= self.bound if self.inclusive else v < self.bound

    @property
    def text(self) -> str:
        op = ">=" if self.at_least else ("<=" if self.inclusive else "<")
        bound = f"{self.bound:g}" if self.bound < 1e5 else f"{self.bound:.0e}".replace("+0", "")
        unit = self.unit if self.unit in ("%", "") else f" {self.unit}"
        return f"{op} {bound}{unit}" + (f" ({self.note})" if self.note else "")


#: ``benchmarks/graph_bench.py``'s figures, by (configuration label, key).
GRAPH: dict[tuple[str, str], Target] = {
    ("lockstep, dds, composed", "steps_per_s"):
        Target("lockstep, composed", 3000, "", at_least=True, note="6x real time"),
    ("realtime, dds, composed, SCHED_FIFO 50", "missed_fraction"):
        Target("realtime, composed, SCHED_FIFO: missed deadlines", 0.1, "%", scale=100),
    ("realtime, dds, composed, SCHED_FIFO 50", "latency_p99_ms"):
        Target("realtime, composed, SCHED_FIFO: state -> command p99", 1, "ms"),
    ("realtime, dds, composed, SCHED_FIFO 50", "cpu_total"):
        Target("realtime, composed, SCHED_FIFO: whole graph CPU", 0.3, "cores"),
    ("realtime, dds, 3 processes", "cpu_total"):
        Target("realtime, 3 processes, no privileges: whole graph CPU", 0.5, "cores"),
}

#: Three-process lockstep steps/s over the ring relay's loops/s of the same repeat.
RELAY_RATIO = Target("lockstep, 3 processes, against the ring relay", 70, "%", at_least=True,
                     scale=100)

#: The live view's CPU (issue #8's target, judged in the same bench).
LIVE_VIEW = Target("live view (Foxglove bridge, one viewer on every topic)", 0.10, "cores")

#: ``benchmarks/perf_bench.py``'s figures, by name.
PERF: dict[str, Target] = {
    "stabilizer.compute": Target("core per call, one state: stabilizer", 10, "us",
                                 inclusive=True),
    "tracker.update": Target("core per call, one state: tracker law (12)", 10, "us",
                             inclusive=True),
    "plant.step": Target("core per call, one state: plant step (RK4 x4)", 20, "us",
                         inclusive=True),
    "batch_1000": Target("batched closed loop, batch 1000", 2e6, "system-steps/s",
                         at_least=True),
    "encode": Target("per-message path: encode/fill, per node and step", 25, "us",
                     inclusive=True),
    "executor": Target("per-message path: executor dispatch, per node and step", 25, "us",
                       inclusive=True),
}

#: the compiled cores' per-call figures (``core: compiled``; the perf bench times them only
#: where numba is installed), each held to its Python core's target
_COMPILED_CORE_OF = {"CompiledStabilizer.compute": "stabilizer.compute",
                     "CompiledPlant.step": "plant.step"}

#: the per-call figures (``perf_bench.per_call_times`` keys) a target judges: the Python
#: cores, then the compiled ones
PER_CALL: dict[str, Target] = {
    **{key: PERF[key] for key in ("stabilizer.compute", "tracker.update", "plant.step")},
    **{key: PERF[python] for key, python in _COMPILED_CORE_OF.items()},
}

#: the keys of :data:`PER_CALL` that time a compiled core
COMPILED_PER_CALL: tuple[str, ...] = tuple(_COMPILED_CORE_OF)
