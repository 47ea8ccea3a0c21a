"""The run's summary: the nodes' own summaries, the distance to the goal, the recording check.

:func:`collect_summary` gathers every node's summary file (``summary.json`` is written
from it by the supervisor), :func:`recording_check` compares what each node says it
published with what the recorder recorded (per topic and per publisher),
:func:`recording_problem` says in one line what is wrong with that, and
:func:`format_summary` is the text the runner prints at the end.
"""

from __future__ import annotations

import numpy as np
from nh_node_tools.files import read_summary

from nh_bringup.graph_config import GraphRun
from nh_bringup.graph_processes import Child


def collect_summary(run: GraphRun, children: list[Child], wall: float) -> dict:
    out: dict = {"system": run.system, "run_dir": str(run.run_dir), "wall_time_s": wall,
                 "nodes": {}}
    for c in children:
        for node, path in c.summary_paths.items():
            entry: dict = {"exit_code": c.exit_code, "process": c.name}
            # Written atomically (temp + rename) by the node: present means complete.
            found = read_summary(path, wait=2.0, running=lambda c=c: c.proc.poll() is None)
            if found is None:
                entry["summary_error"] = f"no summary written ({path})"
            else:
                entry.update(found)
            out["nodes"][node] = entry
    plant = out["nodes"].get("plant", {})
    if "x_final" in plant:
        from nh_kinematics import make_system

        # Headings wrapped to (-pi, pi], as the experiments' distance to the goal.
        err = make_system(run.system, goal=plant["goal"]).goal_offset(np.array(plant["x_final"]))
        out["final_error"] = err.tolist()
        out["final_distance"] = float(np.linalg.norm(err))
    if run.record and run.bag_dir.is_dir():
        out["bag"] = str(run.bag_dir)
    rec = out["nodes"].get("recorder", {})
    if "per_topic" in rec:
        out["recording"] = recording_check(out["nodes"], rec["per_topic"], run.namespace)
    return out


#: The node whose own counter says how many messages it published on each topic.
_OWNERS = {"/clock": "plant", "/joint_states": "plant", "/odom": "plant",
           "/desired_velocity": "kinematic_stabilizer",
           "/effort_controller/commands": "adaptive_tracker",
           "/adaptive_tracker/diagnostics": "adaptive_tracker"}


def recording_check(nodes: dict, recorded: dict[str, int], namespace: str = "") -> dict:
    """Published (from the nodes' own counters) vs recorded, per topic (the bag's names:
    ``/robot1/odom`` in a namespaced run) and per publisher.

    When the recorder knows each message's writer (``per_publisher``, the runtime) and the
    publishing node its writers' GUIDs (``publisher_gids``), a topic's ``dropped`` counts
    only that node's messages, and any other writer's are listed under ``foreign``:
    another process publishing on the topic can no longer hide a drop (it used to make
    ``dropped`` negative). Without that (a node on real rclpy, whose MessageInfo and
    Publisher carry no GUID) a topic with more publishers than its node is marked
    ``unattributed`` instead. ``ok`` is False on a drop, a foreign or unattributed
    publisher."""
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    plant = nodes.get("plant", {})
    stab = nodes.get("kinematic_stabilizer", {})
    trk = nodes.get("adaptive_tracker", {})
    rec = nodes.get("recorder", {})
    states = plant.get("states_published")
    published = {
        # (a summary from before clocks_published: a clock every step)
        "/clock": plant.get("clocks_published", states) if plant.get("mode") == "lockstep" else 0,
        "/joint_states": states,
        "/odom": states,
        "/desired_velocity": stab.get("published_total"),
        "/effort_controller/commands": trk.get("commands"),
        "/adaptive_tracker/diagnostics": trk.get("diagnostics_published"),
    }
    per_publisher = rec.get("per_publisher", {})
    seen = rec.get("publishers_seen", {})
    table, foreign_all, unattributed = {}, {}, []
    for topic, n in published.items():
        owner = nodes.get(_OWNERS[topic], {})
        topic = ns + topic
        got = recorded.get(topic, 0)
        row: dict = {"published": n, "recorded": got}
        own_gids = set(owner.get("publisher_gids", {}).get(topic, []))
        by_gid = per_publisher.get(topic)
        if by_gid is not None and own_gids and "unknown" not in by_gid:
            own = sum(c for g, c in by_gid.items() if g in own_gids)
            foreign = {g: c for g, c in by_gid.items() if g not in own_gids}
            row["recorded_from_node"] = own
            if foreign:
                row["foreign"] = foreign
                foreign_all[topic] = foreign
        else:
            own = got
            if seen.get(topic, 0) > 1:
                row["unattributed"] = seen[topic]
                unattributed.append(topic)
        row["dropped"] = None if n is None else n - own
        table[topic] = row
    dropped = [t["dropped"] for t in table.values() if t["dropped"] is not None]
    total = sum(dropped) if dropped else None
    out = {"per_topic": table, "dropped": total,
           "ok": not any(dropped) and not foreign_all and not unattributed}
    if foreign_all:
        out["foreign_publishers"] = foreign_all
    if unattributed:
        out["unattributed"] = unattributed
    if rec.get("undecodable"):
        out["undecodable"] = rec["undecodable"]
    return out


def recording_problem(check: dict, allow_drops: bool = False) -> str | None:
    """One line naming what the recording check found, or None when all is well
    (``allow_drops``: messages lost by a best_effort graph are not a problem)."""
    parts = []
    drops = {t: r["dropped"] for t, r in check.get("per_topic", {}).items() if r.get("dropped")}
    if drops and not (allow_drops and all(d > 0 for d in drops.values())):
        parts.append(f"published but not recorded: {drops}")
    for topic, gids in check.get("foreign_publishers", {}).items():
        parts.append(f"{sum(gids.values())} messages on {topic} from {len(gids)} publisher(s) "
                     f"not in the graph ({', '.join(sorted(gids))})")
    if check.get("unattributed"):
        parts.append(f"more publishers than the graph's on {check['unattributed']} (not "
                     "attributable per publisher on this backend)")
    if check.get("undecodable"):
        parts.append(f"undecodable messages recorded: {check['undecodable']}")
    return "; ".join(parts) or None


def _gc_pauses_line(nodes: dict) -> str | None:
    """The garbage collector's pauses, one figure per process (composed nodes share one
    collector and report the same figures): a pause delays whichever callback ran."""
    per_process = {n.get("process", name): n for name, n in nodes.items()
                   if "gc_longest_pause_ms" in n}
    if not per_process:
        return None
    worst = max(per_process, key=lambda k: per_process[k]["gc_longest_pause_ms"])
    total = sum(n["gc_collections"] for n in per_process.values())
    return (f"gc pauses         longest {per_process[worst]['gc_longest_pause_ms']:.2f} ms "
            f"({worst}), {total} collections in {len(per_process)} process(es); start-up "
            "objects frozen")


def format_summary(summary: dict) -> str:
    p = summary["nodes"].get("plant", {})
    lines = [f"system            {summary['system']}"]
    if p:
        lines += [
            f"mode              {p.get('mode')}",
            f"sim time          {p.get('t_sim', 0):.3f} s in {p.get('steps', 0)} steps",
            f"wall time         {p.get('wall_time_s', 0):.2f} s "
            f"({p.get('real_time_factor', 0):.2f}x real time, {p.get('steps_per_s', 0):.0f} "
            "steps/s)",
            f"final state       {np.round(p.get('x_final', []), 6).tolist()}",
            f"goal              {p.get('goal')}",
        ]
    if "final_distance" in summary:
        lines.append(f"distance to goal  {summary['final_distance']:.3e} "
                     f"(per coordinate {np.round(summary['final_error'], 6).tolist()})")
    s = summary["nodes"].get("kinematic_stabilizer", {})
    if s:
        lines.append(f"final rho         {s.get('last_rho')}")
    t = summary["nodes"].get("adaptive_tracker", {})
    if t:
        lines.append(f"peak effort       {t.get('peak_effort', 0):.3f}  (saturation events "
                     f"{t.get('saturation_events', 0)}, stale events {t.get('stale_events', 0)})")
    if p:
        lines.append(f"commands          {p.get('commands_received', 0)} received, "
                     f"{p.get('rejected_commands', 0)} rejected, {p.get('late_commands', 0)} late, "
                     f"{p.get('command_timeouts', 0)} timeouts, "
                     f"{p.get('out_of_limit_commands', 0)} beyond effort_limit"
                     + (f", longest gap {p['longest_command_gap_ms']:.1f} ms"
                        if "longest_command_gap_ms" in p else ""))
        if "latency_ms" in p:
            lat = p["latency_ms"]
            lines.append(f"state->command    p50 {lat['p50']:.3f} ms, p99 {lat['p99']:.3f} ms")
        if "period_ms" in p:
            lines.append(f"plant period      mean {p['period_ms']['mean']:.3f} ms, jitter p99 "
                         f"{p['period_ms']['jitter_p99']:.3f} ms, missed deadlines "
                         f"{p.get('missed_deadlines', 0)}"
                         + (f" ({p['missed_deadline_events']} events, longest "
                            f"{p['longest_missed_periods']} periods)"
                            if p.get("missed_deadline_events") else ""))
    gc_line = _gc_pauses_line(summary["nodes"])
    if gc_line:
        lines.append(gc_line)
    rec = summary["nodes"].get("recorder", {})
    if rec.get("recorded") is not None:
        dropped = summary.get("recording", {}).get("dropped")
        lines.append(f"recorded          {rec['recorded']} messages, dropped "
                     f"{'n/a' if dropped is None else dropped} -> {summary.get('bag')}")
        problem = recording_problem(summary.get("recording", {}))
        if problem:
            lines.append(f"recording check   {problem}")
    for name, n in summary["nodes"].items():
        if n.get("extra_publisher_events"):
            extra = {t: e["seen"] for t, e in n.get("publishers", {}).items()
                     if e["max_publishers"] > e["expected"]}
            lines.append(f"node {name:<13} more publishers than expected on its inputs: {extra}")
        if n.get("exit_code") not in (0, None):
            lines.append(f"node {name:<13} exit code {n.get('exit_code')}")
        if n.get("summary_error"):
            lines.append(f"node {name:<13} {n['summary_error']}")
    return "\n".join(lines)
