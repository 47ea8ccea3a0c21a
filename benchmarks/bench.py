"""``./nh bench``: experiments and benchmarks, written to ``results/``.

    ./nh bench                      every section (about 40 min on 2 cores)
    ./nh bench --quick              reduced version (a few starts, short horizons)
    ./nh bench --only perf,theorem1 selected sections
    ./nh bench --list               the registered sections

Each section writes ``<out>/<name>.json`` (data + machine info) and
``<out>/<name>.md`` (tables); ``<out>/bench.md`` is then rebuilt from every
section file present, in registry order, so ``--only`` refreshes one section
and keeps the others.  Default ``<out>``: the checkout's ``results/``
(``results/quick/`` with ``--quick``).

This module holds the paper's experiments (reproduction, Theorem 1 sweep,
baselines, car law search, plots); the framework is benchmarks/sections.py;
the modules of :data:`EXTRA_SECTION_MODULES` add theirs (``bench_sections()``
returning ``[(name, title, run), ...]``)::

    # benchmarks/my_bench.py, listed in EXTRA_SECTION_MODULES
    def _run(ctx):                  # ctx: sections.BenchContext
        from sections import SectionOutput
        return SectionOutput(markdown=table, data={...})

    def bench_sections():
        return [("mine", "My benchmark", _run)]
"""

from __future__ import annotations

import argparse
import importlib
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import perf_bench
from nh_experiments.closed_loop import ENGINE_CHOICES
from nh_experiments.paper_disturbance import paper_disturbance_per_start
from nh_experiments.plots import plot_comparison, plot_reproduction
from nh_experiments.report import num, pair, table
from nh_experiments.runs import base_config
from nh_experiments.starts import BOXES, DEFAULT_SEED
from nh_experiments.sweep import BETAS, theorem1_sweep
from sections import (
    SECTIONS,
    BenchContext,
    Section,
    SectionOutput,
    default_results_dir,
    register,
    run,
)

from nh_experiments import baselines as bl
from nh_experiments import car_law, protocol
from nh_experiments import reproduction as rp

SYSTEMS = ("two_wheel", "car", "hopping", "space")
#: Modules whose sections are added when run as ``./nh bench`` (perf_bench's are always in).
EXTRA_SECTION_MODULES: tuple[str, ...] = ("graph_bench", "kernel_bench")
#: Betas of the Theorem 1 sweep (eps^2 ~ 1/beta), one sweep per gain set and sample period.
THEOREM1_BETAS: tuple[float, ...] = (*BETAS, 3e3, 1e4)
#: Sample periods of the Theorem 1 sweep.
THEOREM1_DTS: tuple[float, ...] = (0.002, 0.001)
#: System of the Theorem 1 sweep (the paper defines its disturbance for it).
THEOREM1_SYSTEM = "two_wheel"


# ----------------------------------------------------------------- formatting
def _coords(system: str, d: dict[str, list[float]]) -> str:
    from nh_kinematics import make_system

    names = make_system(system).config_names
    return ", ".join(f"{n} {num(m, 2)}/{num(w, 2)}"
                     for n, m, w in zip(names, d["median"], d["worst"], strict=True))


def _summary_table(rows: list[dict], nav2: bool = False) -> str:
    headers = ["controller", "condition", "failed", "converged", "t(rho<1e-1) s",
               "t(rho<1e-2) s", "t(rho<1e-3) s", "final rho", "final distance",
               "final abs(x - goal) per coord", "peak abs T", "RMS T"]
    if nav2:
        headers += ["final pos. err. m", "final heading err. rad", "t in Nav2 tol. s"]
    body = []
    for r in rows:
        f = r["failed"] > 0
        cells = [r["controller"], r["disturbance"], f"{r['failed']}/{r['n']}",
                 f"{r['converged']}/{r['n']}",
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
           "at the end; `fail`: a start failed.  failed: starts that came within 0.05 of "
           "their chart's singular set (car: |theta| or |phi| = pi/2; hopping: r = 0; space: "
           "th2 = 0, pi) or diverged; they are stopped there and count as never settled.  "
           "converged: starts that did not fail and whose rho stays below 1e-2 from some "
           "time before the end.  t(rho<c): time after which rho stays below c.  distance: "
           "max-abs per coordinate of x - goal (heading wrapped).  Efforts over every 2 ms "
           "sample, max over actuators.")


# ----------------------------------------------------------------- sections
def _reproduction(ctx: BenchContext) -> SectionOutput:
    parts, data = [_LEGEND, ""], {}
    names = (rp.PAPER, rp.REFERENCE, rp.PROPORTIONAL_PAPER, rp.PROPORTIONAL)
    for system in SYSTEMS:
        rows = rp.reproduction_rows(ctx.method(system), names)
        if system == "two_wheel":
            rows += rp.reproduction_rows(ctx.method(system, disturbed=True), names)
        data[system] = {"box": BOXES[system].describe(), "horizon_s": ctx.horizon(system),
                        "shipped_gains": protocol.SHIPPED[system],
                        "starts": ctx.starts(system).tolist(), "rows": rows}
        parts += [f"### {system} ({ctx.n_starts} starts, {ctx.horizon(system):g} s; box: "
                  f"{BOXES[system].describe()}; shipped gains: {protocol.SHIPPED[system]})", "",
                  _summary_table(rows), ""]
        if system == "two_wheel":
            fm = [(r["controller"], r["f_max"]) for r in rows if "f_max" in r]
            parts += ["Disturbed rows: the paper's disturbance, F_max = peak |F_i| over both "
                      "force components of the same-k adaptive controller's undisturbed run; "
                      "F_max median/worst " + "; ".join(f"{c}: {pair(f)}" for c, f in fm), ""]
    fig = _reproduction_figure(ctx)
    parts += [f"![{fig.stem}]({fig.name})", ""]
    return SectionOutput("\n".join(parts), data, [fig.name])


def _bound(x: float) -> str:
    """A final error bound; inf means some start's loop diverged."""
    return "diverged" if math.isinf(x) else num(x)


def _break_point(res) -> float | None:
    """The smallest beta at which some start's loop diverged (None: none did)."""
    bad = [b for b, r in zip(res.betas, res.trend(), strict=True) if r["failed"] > 0]
    return bad[0] if bad else None


def _decreasing_below(res, limit: float | None) -> dict[str, Any]:
    """Is the median (worst) bound decreasing over the betas below the break point?"""
    rows = [r for r in res.trend() if limit is None or r["beta"] < limit]
    med = [r["rho_median"] for r in rows]
    worst = [r["rho_worst"] for r in rows]
    return {"betas": [r["beta"] for r in rows],
            "median_decreasing": bool(len(med) > 1 and np.all(np.diff(med) < 0)),
            "worst_decreasing": bool(len(worst) > 1 and np.all(np.diff(worst) < 0)),
            "ratio_first_last_median": med[0] / med[-1] if med and med[-1] > 0 else math.inf}


def _theorem1(ctx: BenchContext) -> SectionOutput:
    betas = (10.0, 1e4) if ctx.quick else THEOREM1_BETAS
    dts = THEOREM1_DTS
    system = THEOREM1_SYSTEM
    starts = ctx.starts(system, ctx.n_sweep_starts)
    horizon, window = ctx.sweep_horizon, ctx.sweep_window
    parts = [f"{system}, the paper's disturbance, {len(starts)} starts (the same for every "
             f"cell), {horizon:g} s runs.  Final error bound = max of rho over the last "
             f"{window:g} s; eps = 1e-3 sqrt(10/beta).  Disturbance scale F_max per start = "
             "the maximum undisturbed control force: the peak of |F_i| over all samples and "
             "all components of the reduced force F = B T of the undisturbed beta = 10 run "
             "with the same gains at 2 ms, held for every beta and both sample periods; "
             "bias F_max/2 and noise std F_max/10 on both world axes, resampled every "
             "control period (the same stream for every cell).  Break point: the smallest "
             "beta at which some start's loop diverged.", ""]
    data: dict[str, Any] = {"system": system, "betas": betas, "dts": dts,
                            "starts": starts.tolist(), "horizon_s": horizon, "window_s": window}
    for gname in ("paper", "reference"):
        gains = protocol.GAIN_SETS[gname]
        base = base_config(system, horizon, gains=gains, engine=ctx.engine)
        _, f_max = ctx.memo(("fmax", system, gname),
                            lambda b=base: paper_disturbance_per_start(b, starts))
        sweeps = {}
        for dt in dts:
            cfg = base_config(system, horizon, dt=dt, record_every=int(round(0.1 / dt)),
                              engine=ctx.engine)
            sweeps[dt] = ctx.memo(("sweep", system, gname, dt), lambda c=cfg, g=gains, f=f_max: (
                theorem1_sweep(c, starts, g, betas=betas, disturbed=True, f_max=f,
                               window=min(window, horizon / 2))))
        head = ["beta", "eps"]
        for dt in dts:
            head += [f"rho bound, {dt * 1e3:g} ms (median / worst)", f"diverged, {dt * 1e3:g} ms"]
        rows = []
        for i, beta in enumerate(betas):
            cells = [num(beta), num(protocol.eps_for_beta(beta))]
            for dt in dts:
                r = sweeps[dt].trend()[i]
                cells += [f"{_bound(r['rho_median'])} / {_bound(r['rho_worst'])}",
                          f"{r['failed']}/{len(starts)}"]
            rows.append(cells)
        verdicts = {}
        lines = []
        for dt in dts:
            bp = _break_point(sweeps[dt])
            trend = _decreasing_below(sweeps[dt], bp)
            verdicts[str(dt)] = {"break_point": bp, **trend}
            lines.append(
                f"{dt * 1e3:g} ms: break point beta = "
                f"{num(bp) if bp is not None else 'none up to ' + num(betas[-1])}; median bound "
                f"{'decreasing' if trend['median_decreasing'] else 'not monotone'} over beta "
                f"{num(trend['betas'][0])}..{num(trend['betas'][-1])} (ratio "
                f"{num(trend['ratio_first_last_median'])}), worst "
                f"{'decreasing' if trend['worst_decreasing'] else 'not monotone'}.")
        data[gname] = {"k": gains.k, "f_max": f_max.tolist(), "verdict": verdicts,
                       "trend": {str(dt): sweeps[dt].trend() for dt in dts},
                       "rho_bound": {str(dt): sweeps[dt].rho_bound.tolist() for dt in dts}}
        parts += [f"### {gname} gains (k = {gains.k:g})", "", "F_max per start: "
                  + ", ".join(num(float(f)) for f in f_max), "", table(head, rows), "",
                  *[f"- {ln}" for ln in lines], ""]
    parts += ["Reading: in continuous time Lemma 3 bounds the loop for every beta; a "
              "divergence is a sampled-data effect (the adaptation's effective gain is beta "
              "times the squared regressor (vdot_d, [v v_d]), so it is reached first from the "
              "start with the largest initial v_d, and halving dt moves it up).", ""]
    return SectionOutput("\n".join(parts), data)


def _baselines(ctx: BenchContext) -> SectionOutput:
    parts = [_LEGEND + "  Nav2 tolerance: 0.25 m and 0.25 rad (SimpleGoalChecker defaults); "
             "t in Nav2 tol.: time after which both errors stay inside it.  Conditions: "
             f"nominal (the paper's parameters, undisturbed); paper's disturbance (two-wheel); "
             f"heavy + bias: true masses and inertias {bl.HEAVY_FACTOR:g}x the nominal ones "
             "(which the computed-torque rows are told) and a constant bias of "
             f"{bl.HEAVY_BIAS:g} F_max on every disturbance component (F_max: the maximum "
             "undisturbed control force of the shipped controller's nominal run of the same "
             "start).", ""]
    data: dict[str, Any] = {}
    for system in SYSTEMS:
        runs = [ctx.baselines(system)]
        if system == "two_wheel":
            runs.append(ctx.baselines(system, True))
        runs.append(ctx.heavy(system))
        for br in runs:
            rows = bl.baseline_rows(br)
            key = f"{system}/{br.condition}"
            data[key] = rows
            parts += [f"### {key} ({ctx.n_starts} starts, {ctx.horizon(system):g} s)", "",
                      _summary_table(rows, nav2=system in ("two_wheel", "car")), ""]
    figs = _comparison_figures(ctx)
    parts += [f"![{f.stem}]({f.name})" for f in figs] + [""]
    return SectionOutput("\n".join(parts), data, [f.name for f in figs])


def _car_law(ctx: BenchContext) -> SectionOutput:
    """The car law search (experiments.car_law): the family at the paper's gains."""
    cands = car_law.family()[:2] if ctx.quick else car_law.family()
    horizon = 2.0 if ctx.quick else car_law.SEARCH_HORIZON
    res = car_law.search(ctx.starts("car"), horizon, cands)
    rows = [r.row() for r in res]
    head = ["law", "inner rate bound 1/s", "failed", "converged", "t(rho<1e-2) s",
            "final rho", "late rate 1/s", "max abs phi", "peak abs T (median / worst)"]
    body = [[r["law"], num(r["inner_rate_bound"]), f"{r['failed']}/{r['n']}",
             f"{r['converged']}/{r['n']}", pair(r["settle_0.01"], 3, r["failed"] > 0),
             pair(r["rho_final"], 3, r["failed"] > 0),
             f"{num(r['late_rate']['median'])} / {num(r['late_rate']['slowest_live'])}",
             num(r["phi_max"]), pair(r["effort_peak"])] for r in rows]
    md = ["Family: w1 = -k1 z1 + alpha rbar sin(omega t), w2 = -k2 |w1|_d z2/rho - k3 w1 z3/rho^2 "
          "- k4 |w1|_d z4/rho^3 (degree one for the dilation (1, 1, 2, 3); "
          "`nh_experiments.car_law`), a grid over the time scale omega, (k1, alpha)/"
          "omega and the inner polynomial s^3 + k2 s^2 + k3 s + k4.  Inner rate bound: "
          "k2 (k1 + alpha), the largest rate of the steering loop k2 |w1|/rho.  late rate: "
          "-d ln(rho)/dt fitted over the last 40 % of the run (median / slowest live start; "
          "<= 0: not converging).  Failed: within 0.05 rad of |theta| or |phi| = pi/2, or "
          "diverged.", "",
          f"{len(cands)} laws x {ctx.n_starts} starts, {horizon:g} s, paper gains (k = 10), "
          "best first (fewest failed, most converged, fastest worst settling).", "",
          table(head, body), ""]
    return SectionOutput("\n".join(md), {"horizon_s": horizon, "rows": rows})



#: Baseline rows drawn in the comparison figures (the others are in the tables).
COMPARISON_ROWS = (rp.PAPER, rp.PROPORTIONAL_PAPER, bl.ct_name(bl.CT_EXACT, 10.0), rp.REFERENCE,
                   bl.SMOOTH, bl.KINEMATIC, bl.POLAR)


def _reproduction_figure(ctx: BenchContext) -> Path:
    runs = {s: {"paper gains (k = 10)": ctx.method(s).results[rp.PAPER],
                "reference gains (k = 100)": ctx.method(s).results[rp.REFERENCE]}
            for s in SYSTEMS}
    return plot_reproduction(runs, ctx.out / "reproduction_rho.png")


def _comparison_figures(ctx: BenchContext) -> list[Path]:
    files = []
    for dist in (False, True):
        res = ctx.baselines("two_wheel", dist).results
        res = {k: res[k] for k in COMPARISON_ROWS if k in res}
        name = f"comparison_two_wheel{'_disturbed' if dist else ''}.png"
        files.append(plot_comparison(res, ctx.out / name,
                                     "two-wheel" + (", paper's disturbance" if dist else "")))
    return files


def _plots(ctx: BenchContext) -> SectionOutput:
    files = [_reproduction_figure(ctx), *_comparison_figures(ctx)]
    md = "\n".join(f"![{f.stem}]({f.name})" for f in files) + "\n"
    return SectionOutput(md, {"files": [f.name for f in files]}, [f.name for f in files])


register(Section("reproduction", "Paper reproduction: paper vs reference gains", _reproduction))
register(Section("theorem1", "Theorem 1 sweep: final error vs beta", _theorem1))
register(Section("baselines", "Baselines on the same starts and plant", _baselines))
register(Section("car_law", "Car law search at the paper's gains", _car_law))
for _spec in perf_bench.bench_sections():
    register(Section(*_spec))
register(Section("plots", "Comparison plots", _plots))



def main(argv: list[str] | None = None) -> int:
    for mod in EXTRA_SECTION_MODULES:
        # The module hands its sections over (it imports sections.py, never this
        # module: run as a script this module is ``__main__``).
        for spec in importlib.import_module(mod).bench_sections():
            register(Section(*spec))
    ap = argparse.ArgumentParser(prog="./nh bench", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="reduced version (a few starts)")
    ap.add_argument("--only", default="", help="comma-separated section names")
    ap.add_argument("--out", type=Path, default=None, help="output directory")
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED, help="seed of the starts")
    ap.add_argument("--list", action="store_true", help="list the sections and exit")
    ap.add_argument("--engine", choices=ENGINE_CHOICES, default=None,
                    help="batch engine of the experiments (default: compiled where numba "
                         "is installed, else numpy; results agree to rounding)")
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
    run(names, args.quick, out, args.seed, engine=args.engine)
    print(f"[bench] wrote {out}/bench.md in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
