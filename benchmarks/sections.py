"""The ``./nh bench`` framework: sections, the context they get, and the run that
writes ``results/``.

A section is ``(name, title, run)`` with ``run(ctx: BenchContext) -> SectionOutput``;
benchmarks/bench.py registers the experiment sections and imports the modules
listed in its ``EXTRA_SECTION_MODULES`` (perf_bench, graph_bench), whose
``bench_sections()`` return theirs.  Runs shared by several sections (the method
batch of a system, its baselines) are computed once per invocation
(:meth:`BenchContext.memo`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from nh_experiments.batch import fastest_engine
from nh_experiments.report import machine_info, write_json
from nh_experiments.starts import DEFAULT_SEED, sample_starts

from nh_experiments import baselines as bl
from nh_experiments import protocol
from nh_experiments import reproduction as rp

#: The repository checkout this tree belongs to.
REPO_ROOT = Path(__file__).resolve().parents[1]


# ----------------------------------------------------------------- framework
@dataclass
class BenchContext:
    """What a section gets: mode, output directory, seed, logging, shared runs."""

    quick: bool
    out: Path
    seed: int = DEFAULT_SEED
    log: Callable[[str], None] = print
    cache: dict[Any, Any] = field(default_factory=dict)
    #: the batch engine of the method and sweep runs (``ClosedLoopConfig.engine``; the
    #: baselines' other trackers always run on numpy)
    engine: str = "numpy"

    def memo(self, key: Any, fn: Callable[[], Any]) -> Any:
        """``fn()`` computed once per invocation under ``key``."""
        if key not in self.cache:
            t0 = time.perf_counter()
            self.cache[key] = fn()
            self.log(f"  computed {key} in {time.perf_counter() - t0:.1f} s")
        return self.cache[key]

    # sizes of the experiments (reduced with --quick)
    @property
    def n_starts(self) -> int:
        return 2 if self.quick else 20

    @property
    def n_sweep_starts(self) -> int:
        return 2 if self.quick else 5

    def horizon(self, system: str) -> float:
        return 2.0 if self.quick else protocol.HORIZON[system]

    @property
    def sweep_horizon(self) -> float:
        return 3.0 if self.quick else 60.0

    @property
    def sweep_window(self) -> float:
        return 1.0 if self.quick else 10.0

    def starts(self, system: str, n: int | None = None) -> np.ndarray:
        return sample_starts(system, self.n_starts if n is None else n, self.seed)

    # shared runs
    def method(self, system: str, disturbed: bool = False) -> rp.MethodRuns:
        def run() -> rp.MethodRuns:
            clean = self.method(system) if disturbed else None
            return rp.run_method(system, self.starts(system), self.horizon(system), clean,
                                 engine=self.engine)

        return self.memo(("method", system, disturbed), run)

    def baselines(self, system: str, disturbed: bool = False) -> bl.BaselineRuns:
        return self.memo(("baselines", system, disturbed), lambda: bl.run_baselines(
            self.method(system, disturbed), self.starts(system), self.horizon(system),
            engine=self.engine))

    def heavy(self, system: str) -> bl.BaselineRuns:
        """The heavy + bias condition of ``system`` (baselines module docstring)."""
        return self.memo(("heavy", system), lambda: bl.run_heavy(
            self.method(system), self.starts(system), self.horizon(system),
            engine=self.engine))


@dataclass
class SectionOutput:
    """A section's result: markdown body, JSON-ready data, files it wrote."""

    markdown: str
    data: dict[str, Any]
    files: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class Section:
    """One benchmark section of :data:`SECTIONS`."""

    name: str
    title: str
    run: Callable[[BenchContext], SectionOutput]


SECTIONS: dict[str, Section] = {}


def register(section: Section) -> Section:
    """Add (or replace) a section; sections run and print in registration order."""
    SECTIONS[section.name] = section
    return section




# ----------------------------------------------------------------- driver
def _header(info: dict[str, Any], quick: bool) -> str:
    load = info["load_average_1_5_15"]
    return "\n".join([
        "# nh-stabilization benchmarks" + (" (quick)" if quick else ""), "",
        f"- machine: {info['cpu_model']}, {info['logical_cores']} logical cores, load average "
        f"{'/'.join(f'{x:.2f}' for x in load) if load else 'n/a'} at start",
        f"- python {info['python']}, numpy {info['numpy']}, {info['platform']}",
        f"- git commit {info['git_commit']}{' (dirty tree)' if info['git_dirty'] else ''}, "
        f"{info['utc']}",
        "- gains: paper k=10, sigma=0.1, beta=10, eps=1e-3; reference k=100 (rest unchanged); "
        "shipped: " + ", ".join(f"{s} {g}" for s, g in protocol.SHIPPED.items())
        + "; 2 ms sampling, RK4 x4 plant substeps",
        f"- experiments' batch engine: {info.get('batch_engine', 'numpy')} (the baselines' "
        "other trackers: numpy)", "",
    ])


def run(sections: list[str], quick: bool, out: Path, seed: int = DEFAULT_SEED,
        log: Callable[[str], None] = print, engine: str | None = None
        ) -> dict[str, SectionOutput]:
    """Run the named sections into ``out``; returns their outputs. ``engine``: that of
    the experiments' batches (None: the compiled one where numba is installed, which
    ``./nh bench`` installs)."""
    ctx = BenchContext(quick=quick, out=out, seed=seed, log=log,
                       engine=engine or fastest_engine())
    log(f"[bench] experiments' batch engine: {ctx.engine}")
    out.mkdir(parents=True, exist_ok=True)
    info = {**machine_info(), "batch_engine": ctx.engine}
    done: dict[str, SectionOutput] = {}
    for name in sections:
        sec = SECTIONS[name]
        log(f"[bench] {name}: {sec.title}")
        t0 = time.perf_counter()
        res = sec.run(ctx)
        seconds = time.perf_counter() - t0
        log(f"[bench] {name} done in {seconds:.1f} s")
        write_json(out / f"{name}.json", {"section": name, "title": sec.title, "quick": quick,
                                          "seed": seed, "seconds": seconds, "machine": info,
                                          "data": res.data, "files": res.files})
        (out / f"{name}.md").write_text(
            f"## {sec.title}\n\n_section `{name}`, {seconds:.0f} s_\n\n{res.markdown}\n",
            encoding="utf-8")
        done[name] = res
    body = [_header(info, quick)]
    body += [(out / f"{n}.md").read_text(encoding="utf-8") for n in SECTIONS
             if (out / f"{n}.md").exists()]
    (out / "bench.md").write_text("\n".join(body), encoding="utf-8")
    return done


def default_results_dir() -> Path:
    """``results/`` of the repository checkout (or of the working directory elsewhere)."""
    root = REPO_ROOT
    return (root if (root / "nh").is_file() else Path.cwd()) / "results"

