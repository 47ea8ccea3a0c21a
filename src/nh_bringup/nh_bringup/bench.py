"""``./nh bench``: experiments and benchmarks, written to ``results/``.

    ./nh bench                      every section (about 15 min on 2 cores)
    ./nh bench --quick              reduced version (a few starts, short horizons)
    ./nh bench --only perf,theorem1 selected sections
    ./nh bench --list               the registered sections

Each section writes ``<out>/<name>.json`` (data + machine info) and
``<out>/<name>.md`` (tables); ``<out>/bench.md`` is then rebuilt from every
section file present, in registry order, so ``--only`` refreshes one section
and keeps the others.  Default ``<out>``: the checkout's ``results/``
(``results/quick/`` with ``--quick``).

Sections are entries of :data:`SECTIONS`; another part of the project adds
its own with :func:`register` (e.g. a node-graph or DDS benchmark section
in its own module, listed in :data:`EXTRA_SECTION_MODULES`, whose
``bench_sections()`` returns ``[(name, title, run), ...]``)::

    # nh_bringup/my_bench.py, listed in EXTRA_SECTION_MODULES
    def _run(ctx) -> SectionOutput:   # ctx: BenchContext
        ...
        return SectionOutput(markdown=table, data={...})

    def bench_sections():
        return [("mine", "My benchmark", _run)]

Runs shared by several sections (the method batch of a system, its
baselines) are computed once per invocation (:meth:`BenchContext.memo`).
"""

from __future__ import annotations

import argparse
import importlib
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from nh_bringup.experiments import baselines as bl
from nh_bringup.experiments import perf, protocol
from nh_bringup.experiments import reproduction as rp
from nh_bringup.experiments.plots import plot_comparison, plot_reproduction
from nh_bringup.experiments.report import machine_info, num, pair, table, write_json
from nh_bringup.experiments.runs import base_config
from nh_bringup.experiments.starts import BOXES, DEFAULT_SEED, sample_starts
from nh_bringup.experiments.sweep import BETAS, theorem1_sweep

SYSTEMS = ("two_wheel", "car", "hopping", "space")
#: Modules imported at start-up that may :func:`register` more sections.
EXTRA_SECTION_MODULES: tuple[str, ...] = ("nh_bringup.graph_bench",)
#: Betas beyond the sweep that show where 2 ms sampling breaks it.
BETAS_EXTENDED: tuple[float, ...] = (3e3, 1e4, 3e4, 1e5)
#: Sample periods and horizon (s) of the "where does the sampling break it" runs.
BREAKDOWN_DTS: tuple[float, ...] = (0.002, 0.001, 0.0005, 0.00025)
BREAKDOWN_HORIZON = 5.0
#: Momentum system of the Theorem 1 sweep.
SWEEP_MOMENTUM_SYSTEM = "hopping"


# ----------------------------------------------------------------- framework
@dataclass
class BenchContext:
    """What a section gets: mode, output directory, seed, logging, shared runs."""

    quick: bool
    out: Path
    seed: int = DEFAULT_SEED
    log: Callable[[str], None] = print
    cache: dict[Any, Any] = field(default_factory=dict)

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
            return rp.run_method(system, self.starts(system), self.horizon(system), clean)

        return self.memo(("method", system, disturbed), run)

    def baselines(self, system: str, disturbed: bool = False) -> bl.BaselineRuns:
        return self.memo(("baselines", system, disturbed), lambda: bl.run_baselines(
            self.method(system, disturbed), self.starts(system), self.horizon(system)))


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


# ----------------------------------------------------------------- formatting
def _coords(system: str, d: dict[str, list[float]]) -> str:
    from nh_kinematics import make_system

    names = make_system(system).config_names
    return ", ".join(f"{n} {num(m, 2)}/{num(w, 2)}"
                     for n, m, w in zip(names, d["median"], d["worst"], strict=True))


def _summary_table(rows: list[dict], nav2: bool = False) -> str:
    headers = ["controller", "dist.", "failed", "t(rho<1e-1) s", "t(rho<1e-2) s",
               "t(rho<1e-3) s", "final rho", "final distance", "final abs(x - goal) per coord",
               "peak abs T", "RMS T"]
    if nav2:
        headers += ["final pos. err. m", "final heading err. rad", "t in Nav2 tol. s"]
    body = []
    for r in rows:
        f = r["failed"] > 0
        cells = [r["controller"], r["disturbance"], f"{r['failed']}/{r['n']}",
                 pair(r["settle_0.1"], 3, f), pair(r["settle_0.01"], 3, f),
                 pair(r["settle_0.001"], 3, f), pair(r["rho_final"], 3, f),
                 pair(r["distance_final"], 3, f), _coords(r["system"], r["offset_final"]),
                 pair(r["effort_peak"]), pair(r["effort_rms"])]
        if nav2:
            cells += [pair(r["position_final"], 3, f), pair(r["heading_final"], 3, f),
                      pair(r["nav2_settle"], 3, f)]
        body.append(cells)
    return table(headers, body)


_LEGEND = ("Cells are `median / worst` over the starts; `never`: not below the threshold "
           "at the end; `fail`: a start left the chart or diverged.  t(rho<c): time after "
           "which rho stays below c.  distance: max-abs per coordinate of x - goal (heading "
           "wrapped).  Efforts over every 2 ms sample, max over actuators.")


# ----------------------------------------------------------------- sections
def _reproduction(ctx: BenchContext) -> SectionOutput:
    parts, data = [_LEGEND, ""], {}
    for system in SYSTEMS:
        rows = rp.reproduction_rows(ctx.method(system))
        if system == "two_wheel":
            rows += rp.reproduction_rows(ctx.method(system, disturbed=True))
        data[system] = {"box": BOXES[system].describe(), "horizon_s": ctx.horizon(system),
                        "starts": ctx.starts(system).tolist(), "rows": rows}
        parts += [f"### {system} ({ctx.n_starts} starts, {ctx.horizon(system):g} s; box: "
                  f"{BOXES[system].describe()})", "", _summary_table(rows), ""]
        if system == "two_wheel":
            fm = [r["f_max"] for r in rows if "f_max" in r]
            parts += ["Disturbed rows: paper's disturbance, F_max = peak |F_1| of the same "
                      "controller's undisturbed run; F_max median/worst "
                      + "; ".join(f"{r['controller']}: {pair(f)} N"
                                  for r, f in zip(rows[2:], fm, strict=True)), ""]
    return SectionOutput("\n".join(parts), data)


def _sweep_block(ctx: BenchContext, system: str, gains_name: str, disturbed: bool,
                 betas: tuple[float, ...], dt: float = protocol.DT,
                 horizon: float | None = None):
    gains = protocol.GAIN_SETS[gains_name]
    horizon = horizon or ctx.sweep_horizon
    cfg = base_config(system, horizon, dt=dt, record_every=int(round(0.1 / dt)))
    starts = ctx.starts(system, ctx.n_sweep_starts)
    return theorem1_sweep(cfg, starts, gains, betas=betas, disturbed=disturbed,
                          window=min(ctx.sweep_window, horizon / 2))


def _bound(x: float) -> str:
    """A final error bound; inf means some start's loop diverged."""
    return "diverged" if math.isinf(x) else num(x)


def _sweep_table(res) -> str:
    rows = []
    for r in res.trend():
        rows.append([num(r["beta"]), num(r["eps"]),
                     f"{_bound(r['rho_median'])} / {_bound(r['rho_worst'])}",
                     f"{_bound(r['distance_median'])} / {_bound(r['distance_worst'])}",
                     f"{r['failed']}/{res.rho_bound.shape[1]}"])
    return table(["beta", "eps", "rho bound (median / worst)", "distance bound (median / worst)",
                  "diverged"], rows)


def _verdict(res, main: tuple[float, ...]) -> dict[str, Any]:
    rows = {r["beta"]: r for r in res.trend()}
    med = [rows[b]["rho_median"] for b in main]
    worst = [rows[b]["rho_worst"] for b in main]
    diverged = [b for b in res.betas if rows[b]["failed"] > 0]
    return {
        "median_decreasing": bool(np.all(np.diff(med) < 0)),
        "worst_decreasing": bool(np.all(np.diff(worst) < 0)),
        "ratio_first_last_median": med[0] / med[-1] if med[-1] > 0 else math.inf,
        "first_beta_with_divergence": diverged[0] if diverged else None,
    }


def _breakdown(ctx: BenchContext, dt: float, betas: tuple[float, ...],
               horizon: float) -> list[int]:
    """Number of starts that diverge per beta at sample period dt (undisturbed)."""
    res = _sweep_block(ctx, "two_wheel", "reference", False, betas, dt=dt, horizon=horizon)
    return [int(c) for c in res.failed.sum(axis=1)]


def _theorem1(ctx: BenchContext) -> SectionOutput:
    main = (10.0, 1000.0) if ctx.quick else BETAS
    ext = () if ctx.quick else BETAS_EXTENDED
    parts = [f"Final error bound = max over the last {ctx.sweep_window:g} s of a "
             f"{ctx.sweep_horizon:g} s run ({ctx.n_sweep_starts} starts per beta), "
             "eps = 1e-3 sqrt(10/beta).  "
             "Disturbance scale F_max per start from the undisturbed beta = 10 run of the same "
             "gains (two-wheel: peak |F_1|, the paper's rule; hopping: peak |T| on the "
             "efforts), held for every beta; bias F_max/2, std F_max/10.", ""]
    data: dict[str, Any] = {"betas": main + ext, "extended": ext}
    cases = [("two_wheel", "reference", True), ("two_wheel", "reference", False),
             ("two_wheel", "paper", True), (SWEEP_MOMENTUM_SYSTEM, "reference", True),
             (SWEEP_MOMENTUM_SYSTEM, "reference", False)]
    for system, gname, dist in cases:
        betas = main + ext if gname == "reference" else main
        res = ctx.memo(("sweep", system, gname, dist),
                       lambda s=system, g=gname, d=dist, b=betas: _sweep_block(ctx, s, g, d, b))
        v = _verdict(res, main)
        key = f"{system}/{gname}/{'disturbed' if dist else 'undisturbed'}"
        data[key] = {"trend": res.trend(), "verdict": v,
                     "f_max": None if res.f_max is None else res.f_max.tolist(),
                     "rho_bound": res.rho_bound.tolist()}
        parts += [f"### {key} (k = {protocol.GAIN_SETS[gname].k:g})", "", _sweep_table(res), "",
                  f"Median bound decreasing over beta {num(main[0])}..{num(main[-1])}: "
                  f"{'yes' if v['median_decreasing'] else 'no'} (ratio "
                  f"{num(v['ratio_first_last_median'])}); worst decreasing: "
                  f"{'yes' if v['worst_decreasing'] else 'no'}; first beta with a diverged "
                  f"start at 2 ms: {num(v['first_beta_with_divergence'] or math.inf)}.", ""]
    # where the sampling breaks it: diverged starts vs (dt, beta), short undisturbed runs
    dts = (0.002, 0.001) if ctx.quick else BREAKDOWN_DTS
    hi = (1e4,) if ctx.quick else BETAS_EXTENDED
    horizon = 1.0 if ctx.quick else BREAKDOWN_HORIZON
    grid = {dt: ctx.memo(("breakdown", dt), lambda dt=dt: _breakdown(ctx, dt, hi, horizon))
            for dt in dts}
    n = ctx.n_sweep_starts
    data["breakdown"] = {"horizon_s": horizon, "betas": hi,
                         "diverged": {str(dt): grid[dt] for dt in dts}}
    parts += [f"### Where the sampling breaks it (two_wheel, reference gains, undisturbed, "
              f"{horizon:g} s runs, {n} starts: number of starts whose loop diverged)", "",
              table(["dt"] + [f"beta {num(b)}" for b in hi],
                    [[f"{dt * 1e3:g} ms"] + [f"{c}/{n}" for c in grid[dt]] for dt in dts]), "",
              "Reading: in continuous time Lemma 3 bounds the loop for every beta; the "
              "divergences are a sampled-data effect.  They happen in the first 0.05 s, "
              "from the start whose initial v_d is largest (theta near the box's 3pi/4 "
              "edge): the adaptation's effective gain is beta times the squared regressor "
              "(vdot_d, [v v_d]), so the sampling limit is reached at a lower beta for "
              "large initial velocities; halving dt moves the limit up (it scales like "
              "1/dt).  Undisturbed, the last-10-s bound does not shrink with beta within "
              "60 s: the rho-exponential law converges at about 0.12/s, so from rho ~ 1 "
              "the smaller balls (eps = 1e-4 at beta = 1000) are reached only after "
              "~75 s and the window still sees the transient; the Theorem 1 trend is the "
              "disturbed case.", ""]
    return SectionOutput("\n".join(parts), data)


def _baselines(ctx: BenchContext) -> SectionOutput:
    parts = [_LEGEND + "  Nav2 tolerance: 0.25 m and 0.25 rad (SimpleGoalChecker defaults); "
             "t in Nav2 tol.: time after which both errors stay inside it.", ""]
    data: dict[str, Any] = {}
    for system in SYSTEMS:
        for dist in ((False, True) if system == "two_wheel" else (False,)):
            rows = bl.baseline_rows(ctx.baselines(system, dist))
            key = f"{system}/{'disturbed' if dist else 'undisturbed'}"
            data[key] = rows
            parts += [f"### {key} ({ctx.n_starts} starts, {ctx.horizon(system):g} s)", "",
                      _summary_table(rows, nav2=system in ("two_wheel", "car")), ""]
    return SectionOutput("\n".join(parts), data)


def _perf(ctx: BenchContext) -> SectionOutput:
    n_calls = 200 if ctx.quick else 3000
    steps = 20 if ctx.quick else 200
    batches = (1, 10, 100) if ctx.quick else perf.BATCH_SIZES
    data: dict[str, Any] = {"calls": {}, "closed_loop": {}, "batch": {}, "memory": {}}
    rows_calls, rows_loop, rows_batch = [], [], []
    for system in SYSTEMS:
        calls = perf.per_call_times(system, n_calls)
        data["calls"][system] = calls
        rows_calls.append([system] + [f"{num(c['median_us'])} / {num(c['p99_us'])}"
                                      for c in calls.values()])
        loop = perf.closed_loop_rate(system, 250 if ctx.quick else 2500)
        data["closed_loop"][system] = loop
        rows_loop.append([system, num(loop["steps_per_s_wall"]), num(loop["steps_per_s_cpu"]),
                          num(loop["us_per_step_wall"])])
        data["batch"][system] = [perf.batch_rate(system, b, steps) for b in batches]
        rows_batch.append([system] + [f"{num(r['system_steps_per_s_wall'])} "
                                      f"({num(r['system_steps_per_s_cpu'])})"
                                      for r in data["batch"][system]])
    big = batches[-1]
    rows_split = []
    data["batch_blocks"] = {}
    for system in SYSTEMS:
        split = perf.batch_block_times(system, big, 20 if ctx.quick else 100)
        data["batch_blocks"][system] = split
        rows_split.append([system] + [f"{num(c['median_us'])} / {num(c['p99_us'])}"
                                      for c in split.values()])
    mem = perf.peak_memory("two_wheel", 100 if ctx.quick else 1000, steps)
    data["memory"] = mem
    md = [f"Per call, single state, microseconds `median / p99` over {n_calls} calls along a "
          "reference-gain trajectory:", "",
          table(["system", "stabilizer.compute", "tracker.update", "plant.step (RK4 x4)"],
                rows_calls), "",
          "In-process closed loop (`simulate`, one start, recording every sample, best of 3):",
          "",
          table(["system", "steps/s (wall)", "steps/s (CPU)", "us/step (wall)"], rows_loop), "",
          f"Batched closed loop (`simulate_batch`, {steps} steps, reference gains, best of 3), "
          "system-steps/s wall (CPU):",
          "", table(["system"] + [f"batch {b}" for b in batches], rows_batch), "",
          f"Where a batched step goes at batch {big} (microseconds per call, median / p99):", "",
          table(["system", "stabilizer.compute", "tracker.update (batch)",
                 "efforts_from_force", "plant.step"], rows_split), "",
          f"Memory: tracemalloc peak {num(mem['tracemalloc_peak_mib'])} MiB for a batch of "
          f"{mem['batch']} two-wheel starts recorded every step over {steps} steps; process "
          f"peak RSS {num(mem['process_peak_rss_mib'])} MiB (whole bench so far).", ""]
    return SectionOutput("\n".join(md), data)


def _plots(ctx: BenchContext) -> SectionOutput:
    files = []
    runs = {s: {"paper gains": ctx.method(s).results[rp.PAPER],
                "reference gains": ctx.method(s).results[rp.REFERENCE]} for s in SYSTEMS}
    files.append(plot_reproduction(runs, ctx.out / "reproduction_rho.png"))
    for dist in (False, True):
        res = ctx.baselines("two_wheel", dist).results
        name = f"comparison_two_wheel{'_disturbed' if dist else ''}.png"
        files.append(plot_comparison(res, ctx.out / name,
                                     "two-wheel" + (", paper's disturbance" if dist else "")))
    md = "\n".join(f"![{f.stem}]({f.name})" for f in files) + "\n"
    return SectionOutput(md, {"files": [f.name for f in files]}, [f.name for f in files])


register(Section("reproduction", "Paper reproduction: paper vs reference gains", _reproduction))
register(Section("theorem1", "Theorem 1 sweep: final error vs beta", _theorem1))
register(Section("baselines", "Baselines on the same starts and plant", _baselines))
register(Section("perf", "Core performance", _perf))
register(Section("plots", "Comparison plots", _plots))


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
        "- gains: paper k=10, sigma=0.1, beta=10, eps=1e-3; reference k=100 (rest unchanged), "
        "the same for all four systems; 2 ms sampling, RK4 x4 plant substeps", "",
    ])


def run(sections: list[str], quick: bool, out: Path, seed: int = DEFAULT_SEED,
        log: Callable[[str], None] = print) -> dict[str, SectionOutput]:
    """Run the named sections into ``out``; returns their outputs."""
    ctx = BenchContext(quick=quick, out=out, seed=seed, log=log)
    out.mkdir(parents=True, exist_ok=True)
    info = machine_info()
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
    root = Path(__file__).resolve().parents[3]
    return (root if (root / "nh").is_file() else Path.cwd()) / "results"


def main(argv: list[str] | None = None) -> int:
    for mod in EXTRA_SECTION_MODULES:
        # The module hands its section over (it must not import this module back:
        # run as ``-m nh_bringup.bench`` this module is ``__main__``).
        for spec in importlib.import_module(mod).bench_sections():
            register(Section(*spec))
    ap = argparse.ArgumentParser(prog="./nh bench", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="reduced version (a few starts)")
    ap.add_argument("--only", default="", help="comma-separated section names")
    ap.add_argument("--out", type=Path, default=None, help="output directory")
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED, help="seed of the starts")
    ap.add_argument("--list", action="store_true", help="list the sections and exit")
    args = ap.parse_args(argv)
    if args.list:
        for s in SECTIONS.values():
            print(f"{s.name:14s} {s.title}")
        return 0
    names = [n.strip() for n in args.only.split(",") if n.strip()] or list(SECTIONS)
    unknown = [n for n in names if n not in SECTIONS]
    if unknown:
        ap.error(f"unknown section(s) {unknown}; known: {list(SECTIONS)}")
    out = args.out or default_results_dir() / ("quick" if args.quick else "")
    t0 = time.perf_counter()
    run(names, args.quick, out, args.seed)
    print(f"[bench] wrote {out}/bench.md in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
