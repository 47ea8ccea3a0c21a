"""Plain-text tables of the metrics: one block per run, and a side-by-side comparison."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any


def fmt(value: Any, spec: str = ".4g") -> str:
    """A metric for a table cell ("-" when missing)."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return format(value, spec)
    return str(value)


def _seconds(value: float | None) -> str:
    return "never" if value is None else f"{value:.3f} s"


def damage_lines(m: dict[str, Any]) -> list[str]:
    """The BagDamage list of a run, one line each."""
    data = m["data"]
    lines = [f"  [{d['kind']}] at byte {d['offset']}: {d['detail']}" for d in data["damage"]]
    for topic, n in sorted(data["undecodable_messages"].items()):
        lines.append(f"  [undecodable] {n} messages on {topic}")
    return lines


def format_run(m: dict[str, Any]) -> str:
    """One run's metrics as an aligned key/value table."""
    run, conv, eff = m["run"], m["convergence"], m["effort"]
    trk, ada, tim, ev = m["tracking"], m["adaptation"], m["timing"], m["events"]
    rows: list[tuple[str, str]] = []
    add = rows.append
    add(("system", f"{run['system']}  ({tim['mode']}, dt {fmt(tim['dt_s'])} s)"))
    if run["stabilizer"]:
        s = run["stabilizer"]
        add(("stabilizer", f"{s['law']}, eps {fmt(s['eps'])}, time scale {fmt(s['time_scale'])}"))
    if run["tracker"]:
        t = run["tracker"]
        add(("tracker", f"{t['law']}, k {fmt(t['k'])}, sigma {fmt(t['sigma'])}, "
                        f"beta {fmt(t['beta'])}, effort limit {fmt(t['effort_limit'])}"))
    if run["initial_state"] is not None:
        add(("initial state", "[" + ", ".join(fmt(v, ".4f") for v in run["initial_state"]) + "]"))
    add(("duration", _seconds(conv["final_time_s"])))
    if conv["final_error"]:
        err = ", ".join(f"{k} {v:+.3e}" for k, v in conv["final_error"].items())
        add(("final error", err))
    add(("final distance", f"{fmt(conv['final_distance'], '.3e')} (max |x_i - goal_i|; "
                           f"initial {fmt(conv['initial_distance'], '.3g')})"))
    add(("final rho", f"{fmt(conv['final_rho'], '.3e')} (initial "
                      f"{fmt(conv['initial_rho'], '.3g')})"))
    for w in conv["within"]:
        add((f"within {w['distance']:g}",
             f"enter {_seconds(w['enter_s'])}, stay {_seconds(w['stay_s'])}   |   rho: enter "
             f"{_seconds(w['rho_enter_s'])}, stay {_seconds(w['rho_stay_s'])}"))
    for name, a in eff["actuators"].items():
        lim = "" if a["at_limit"] is None else f", {a['at_limit']} at the limit"
        add((f"effort {name}", f"peak {fmt(a['peak'], '.4g')}, rms {fmt(a['rms'], '.4g')}{lim}"))
    for name, c in trk["components"].items():
        add((f"tracking e[{name}]", f"rms {fmt(c['rms'], '.3e')}, peak {fmt(c['peak'], '.3e')}, "
                                   f"final {fmt(c['final'], '.3e')}"))
    add(("tracking |e|", f"rms {fmt(trk['rms_norm'], '.3e')}, final "
                         f"{fmt(trk['final_norm'], '.3e')} (from {trk['source']})"))
    add(("adaptive |f|,|A|,|B|",
         "final " + ", ".join(fmt(ada[k]["final"], ".4g") for k in "fAB")
         + "; peak " + ", ".join(fmt(ada[k]["peak"], ".4g") for k in "fAB")))
    add(("messages", f"{tim['states']} states, {tim['desired_velocities']} v_d, "
                     f"{tim['commands']} commands, {tim['diagnostics']} diagnostics, "
                     f"{tim['clock_messages']} clock"))
    add(("unanswered states", f"{tim['unanswered_states']} (by {tim['unanswered_basis']})"))
    add(("late commands", f"{fmt(tim['late_commands'])} ({tim['late_basis']})"))
    add(("missed deadlines", f"{fmt(tim['missed_deadlines'])} ({tim['missed_basis']}; "
                             f"{fmt(tim['gaps_over_2dt'])} gaps > 2 dt)"))
    if tim["latency_ms"]:
        lat = tim["latency_ms"]
        add(("latency", f"p50 {lat['p50']:.3f} ms, p99 {lat['p99']:.3f} ms, max "
                        f"{lat['max']:.3f} ms ({tim['latency_basis']})"))
    tc = ev["tracker_counters"]
    add(("saturation", f"{ev['saturation_events']} events, {ev['saturated_samples']} samples "
                       f"(tracker counter {fmt(tc['saturation_events'])})"))
    add(("stale input", f"{ev['stale_input_samples']} samples (tracker counter "
                        f"{fmt(tc['stale_events'])})"))
    rs = ev["rejected_state_messages"]
    add(("rejected messages", f"tracker {fmt(rs['by_tracker'])}, this analysis "
                              f"{rs['by_this_analysis']} {rs['reasons'] or ''}".rstrip()))
    ds = ev["desired_status"]
    add(("v_d status", f"{ds['ok']} ok, {ds['singular']} singular, "
                       f"{ds['invalid_state']} invalid state; {ev['time_jumps']} time jumps"))
    width = max(len(k) for k, _ in rows)
    head = f"== {run['label']}  ({run['bag']})"
    lines = [head]
    if m["data"]["damaged"] or m["data"]["undecodable_messages"]:
        lines.append("DAMAGED BAG: analysed what could be recovered")
        lines += damage_lines(m)
    if m["data"]["parameter_problem"]:
        lines.append(f"parameters: {m['data']['parameter_problem']}")
    lines += [f"  {k:<{width}}  {v}" for k, v in rows]
    return "\n".join(lines)


def comparison_rows(metrics: Sequence[dict[str, Any]]) -> list[tuple[str, list[str]]]:
    """(metric name, one cell per run) for the comparison table."""
    rows: list[tuple[str, list[str]]] = []

    def row(name: str, cells: list[str]) -> None:
        rows.append((name, cells))

    row("system", [m["run"]["system"] for m in metrics])
    row("damaged", [fmt(m["data"]["damaged"]) for m in metrics])
    row("states", [fmt(m["timing"]["states"]) for m in metrics])
    row("duration [s]", [fmt(m["convergence"]["final_time_s"], ".3f") for m in metrics])
    row("final distance", [fmt(m["convergence"]["final_distance"], ".3e") for m in metrics])
    row("final rho", [fmt(m["convergence"]["final_rho"], ".3e") for m in metrics])
    distances = [w["distance"] for w in metrics[0]["convergence"]["within"]] if metrics else []
    for k, d in enumerate(distances):
        row(f"stay <= {d:g} [s]", [fmt(m["convergence"]["within"][k]["stay_s"], ".3f")
                                   for m in metrics])
        row(f"rho stay <= {d:g} [s]", [fmt(m["convergence"]["within"][k]["rho_stay_s"], ".3f")
                                       for m in metrics])
    row("peak |effort|", [fmt(max((a["peak"] or 0.0 for a in m["effort"]["actuators"].values()),
                                  default=None), ".4g") for m in metrics])
    row("rms |e| tracking", [fmt(m["tracking"]["rms_norm"], ".3e") for m in metrics])
    row("final |e| tracking", [fmt(m["tracking"]["final_norm"], ".3e") for m in metrics])
    for key in "fAB":
        row(f"|{key}| final / peak", [f"{fmt(m['adaptation'][key]['final'], '.3g')} / "
                                      f"{fmt(m['adaptation'][key]['peak'], '.3g')}"
                                      for m in metrics])
    row("unanswered states", [fmt(m["timing"]["unanswered_states"]) for m in metrics])
    row("late commands", [fmt(m["timing"]["late_commands"]) for m in metrics])
    row("missed deadlines", [fmt(m["timing"]["missed_deadlines"]) for m in metrics])
    row("saturation events", [fmt(m["events"]["saturation_events"]) for m in metrics])
    row("rejected (tracker)", [fmt(m["events"]["rejected_state_messages"]["by_tracker"])
                               for m in metrics])
    return rows


def format_comparison(metrics: Sequence[dict[str, Any]]) -> str:
    """Runs side by side, one column each."""
    labels = [m["run"]["label"] for m in metrics]
    rows = comparison_rows(metrics)
    name_w = max([len("metric"), *(len(r[0]) for r in rows)])
    widths = [max(len(lab), *(len(r[1][i]) for r in rows)) for i, lab in enumerate(labels)]
    out = ["== comparison",
           "  " + "metric".ljust(name_w) + "  " + "  ".join(
               lab.rjust(w) for lab, w in zip(labels, widths, strict=True))]
    for name, cells in rows:
        out.append("  " + name.ljust(name_w) + "  " + "  ".join(
            c.rjust(w) for c, w in zip(cells, widths, strict=True)))
    return "\n".join(out)
