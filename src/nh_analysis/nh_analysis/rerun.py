"""Offline re-run: a bag's recorded states through the controller cores, no middleware.

    python -m nh_analysis.rerun BAG [--law NAME] [-p NAME=VALUE ...]
                                        [--json FILE] [--check TOL]

The stabilizer and tracker are built from the parameters stored in the bag
(``nh_run`` record), changed by ``--law`` (a stabilizer law such as
``smooth_time_varying`` or a tracker law such as ``proportional``) and
``-p NAME=VALUE`` (also ``NAME:=VALUE``; ``kinematic_stabilizer.eps=0.01``,
``tracker.k=20`` or ``adaptive_tracker:k=20`` for one node, a bare name for
every controller node that declares it; a bare ``law`` goes to the node whose
laws it names).
Each recorded state (decoded and ordered as the nodes saw it) goes through
the nodes' own per-sample logic, without middleware:
:class:`~nh_kinematic_stabilizer.sampled.SampledStabilizer` then
:class:`~nh_adaptive_tracker.sampled.SampledTracker` (the law's time origin is
the first state's stamp, restarted after a stamp jump, as in the node).  The new v_d / vdot_d /
rho / z are compared with ``/desired_velocity`` by stamp, the efforts, forces,
tracking errors and adaptive norms with ``/adaptive_tracker/diagnostics`` by
stamp, and the efforts with ``/effort_controller/commands`` in order.  With no
change, a lockstep bag is reproduced exactly (max |diff| = 0).

This is an open-loop what-if: the states are the recorded ones, so a changed
controller's commands are those it would have sent *at the recorded states*.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections import defaultdict
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from nh_adaptive_tracker.sampled import CommandSample, SampledTracker
from nh_bag.reader import BagError
from nh_kinematic_stabilizer.laws import LAW_NAMES
from nh_kinematic_stabilizer.sampled import DesiredSample, SampledStabilizer
from nh_kinematics.ros_interface import LAYOUTS

from .node_config import (
    TRACKER_NODE_LAWS,
    ConfigError,
    declares,
    stabilizer_config,
    tracker_config,
)
from .run_data import STATUS_OK, RunData, load_run
from .run_params import NODE_ALIASES, NODE_NAMES, RunParameters, canonical_node, parse_assignment

CONTROLLERS = ("kinematic_stabilizer", "adaptive_tracker")


@dataclass(frozen=True)
class Comparison:
    """One recomputed quantity against the recording."""

    quantity: str
    against: str  # topic compared with
    matched: int
    unmatched: int
    max_abs_diff: float
    rms_diff: float
    max_abs_recorded: float


@dataclass
class RerunResult:
    """The re-run's outputs and their comparison with the bag."""

    label: str
    system: str
    states: int
    changes: list[str]
    desired: list[DesiredSample] = field(repr=False)
    commands: list[CommandSample] = field(repr=False)
    comparisons: list[Comparison]
    status_mismatches: int
    notes: list[str]

    @property
    def max_abs_diff(self) -> float:
        return max((c.max_abs_diff for c in self.comparisons), default=0.0)

    def to_dict(self) -> dict[str, Any]:
        return {"label": self.label, "system": self.system, "states": self.states,
                "changes": self.changes, "status_mismatches": self.status_mismatches,
                "notes": self.notes, "comparisons": [asdict(c) for c in self.comparisons]}


# ------------------------------------------------------------------ parameter changes
def _split_scope(name: str) -> tuple[str | None, str]:
    """``tracker.k``, ``adaptive_tracker:k`` -> ("adaptive_tracker", "k"); ``k`` -> (None, "k")."""
    for sep in (":", "."):
        head, found, rest = name.partition(sep)
        if found and (head in NODE_NAMES or head in NODE_ALIASES
                      or head.lstrip("/") in NODE_NAMES):
            return canonical_node(head), rest
    return None, name


def _law_node(value: Any) -> str:
    if value in LAW_NAMES:
        return "kinematic_stabilizer"
    if value in TRACKER_NODE_LAWS:
        return "adaptive_tracker"
    raise ConfigError(f"law {value!r} is neither a stabilizer law {list(LAW_NAMES)} nor a "
                      f"tracker node law {list(TRACKER_NODE_LAWS)}")


def apply_changes(params: RunParameters, law: str | None,
                  assignments: list[str]) -> tuple[RunParameters, list[str]]:
    """Parameters with ``--law`` and ``-p`` applied, and one line per effective change."""
    wanted: list[tuple[str, str, Any]] = []
    if law:
        wanted.append((_law_node(law), "law", law))
    for text in assignments:
        try:
            full, value = parse_assignment(text)
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
        node, name = _split_scope(full)
        if name == "system":
            raise ConfigError("the system cannot be changed in a re-run (the states are "
                              "those of the recorded system)")
        if node is None and name == "law":
            node = _law_node(value)
        system = params.system
        targets = [node] if node else [n for n in CONTROLLERS if declares(n, name, system)]
        if not targets or any(t not in CONTROLLERS or not declares(t, name, system)
                              for t in targets):
            who = targets[0] if targets else "neither controller node"
            raise ConfigError(f"parameter {full!r}: not declared by {who} "
                              f"(stabilizer or tracker parameters only)")
        wanted += [(t, name, value) for t in targets]
    changes = []
    for node, name, value in wanted:
        before = params.node(node).get(name, "(default)")
        params = params.with_node_values(node, {name: value})
        changes.append(f"{node}.{name}: {before} -> {value}")
    return params, changes


# ------------------------------------------------------------------ re-run
def rerun_outputs(run: RunData, params: RunParameters
                  ) -> tuple[list[DesiredSample], list[CommandSample]]:
    """Feed the recorded states through stabilizer + tracker built from ``params``."""
    stab = SampledStabilizer(stabilizer_config(params.node("kinematic_stabilizer")).build())
    tcfg = tracker_config(params.node("adaptive_tracker"))
    trk = SampledTracker(tcfg.system, tcfg.build(), tcfg.effort_limit, tcfg.anti_windup)
    s = run.states
    desired: list[DesiredSample] = []
    commands: list[CommandSample] = []
    for k in range(s.stamp_ns.size):
        if s.restart[k]:
            stab.restart()
            trk.reset()
        stamp, x, v = int(s.stamp_ns[k]), s.x[k], s.v[k]
        d = stab.step(stamp, x, v)
        desired.append(d)
        if trk.accept(stamp):  # the node drops a pair whose stamp is not after the last
            commands.append(trk.step(stamp, x, v, d.v_d, d.vdot_d))
    return desired, commands


def _by_stamp(stamps: np.ndarray) -> dict[int, list[int]]:
    index: dict[int, list[int]] = defaultdict(list)
    for i, st in enumerate(stamps.tolist()):
        index[st].append(i)
    return index


def _match(recorded_stamps: np.ndarray, computed_stamps: list[int]) -> list[tuple[int, int]]:
    """(computed index, recorded index) pairs with equal stamps, in order of occurrence."""
    index = _by_stamp(recorded_stamps)
    used: dict[int, int] = defaultdict(int)
    pairs = []
    for i, st in enumerate(computed_stamps):
        slots = index.get(st)
        if slots and used[st] < len(slots):
            pairs.append((i, slots[used[st]]))
            used[st] += 1
    return pairs


def _stats(name: str, against: str, new: np.ndarray, old: np.ndarray,
           unmatched: int) -> Comparison:
    ok = np.isfinite(new) & np.isfinite(old)
    diff = np.abs(new[ok] - old[ok])
    return Comparison(name, against, int(ok.sum()), unmatched,
                      float(diff.max()) if diff.size else 0.0,
                      float(math.sqrt(np.mean(diff**2))) if diff.size else 0.0,
                      float(np.abs(old[ok]).max()) if diff.size else 0.0)


def compare(run: RunData, desired: list[DesiredSample],
            commands: list[CommandSample]) -> tuple[list[Comparison], int, list[str]]:
    """Comparisons, number of status mismatches, and notes."""
    system = run.system
    assert system is not None
    vel = system.velocity_names
    joints = LAYOUTS[system.name].effort_joints
    out: list[Comparison] = []
    notes: list[str] = []
    rec = run.desired
    pairs = _match(rec.stamp_ns, [d.stamp_ns for d in desired])
    missing = len(desired) - len(pairs)
    status_mismatch = sum(1 for i, j in pairs if desired[i].status != int(rec.status[j]))
    ok_pairs = [(i, j) for i, j in pairs
                if desired[i].status == STATUS_OK and int(rec.status[j]) == STATUS_OK]
    if pairs:
        ci = [i for i, _ in pairs]
        ri = [j for _, j in pairs]
        new_vd = np.array([desired[i].v_d for i in ci])
        new_vdd = np.array([desired[i].vdot_d for i in ci])
        for c, name in enumerate(vel):
            out.append(_stats(f"v_d[{name}]", "/desired_velocity", new_vd[:, c],
                              rec.v_d[ri, c], missing))
        for c, name in enumerate(vel):
            out.append(_stats(f"vdot_d[{name}]", "/desired_velocity", new_vdd[:, c],
                              rec.vdot_d[ri, c], missing))
        new_rho = np.array([desired[i].rho for i in ci])
        out.append(_stats("rho", "/desired_velocity", new_rho, rec.rho[ri], missing))
    if ok_pairs:
        new_z = np.array([desired[i].z for i, _ in ok_pairs])
        old_z = rec.z[[j for _, j in ok_pairs]]
        for c in range(new_z.shape[1]):
            out.append(_stats(f"z{c + 1}", "/desired_velocity", new_z[:, c], old_z[:, c],
                              missing))
    if not rec.stamp_ns.size:
        notes.append("no /desired_velocity recorded: v_d not compared")
    diag = run.diagnostics
    dpairs = _match(diag.stamp_ns, [c.stamp_ns for c in commands])
    dmissing = len(commands) - len(dpairs)
    if dpairs:
        ci = [i for i, _ in dpairs]
        ri = [j for _, j in dpairs]
        topic = "/adaptive_tracker/diagnostics"
        T = np.array([commands[i].effort for i in ci])
        F = np.array([commands[i].force for i in ci])
        E = np.array([commands[i].tracking_error for i in ci])
        N = np.array([commands[i].norms for i in ci])
        for c, name in enumerate(joints):
            out.append(_stats(f"effort[{name}]", topic, T[:, c], diag.effort[ri, c], dmissing))
        for c, name in enumerate(vel):
            out.append(_stats(f"force[{name}]", topic, F[:, c], diag.force[ri, c], dmissing))
        for c, name in enumerate(vel):
            out.append(_stats(f"tracking_error[{name}]", topic, E[:, c],
                              diag.tracking_error[ri, c], dmissing))
        for c, name in enumerate(("|f|", "|A|", "|B|")):
            out.append(_stats(f"norm {name}", topic, N[:, c], diag.norms[ri, c], dmissing))
    else:
        notes.append("no /adaptive_tracker/diagnostics matched: efforts compared by order only")
    cmd = run.commands
    if cmd.log_ns.size == len(commands) and commands:
        T = np.array([c.effort for c in commands])
        for c, name in enumerate(joints):
            out.append(_stats(f"command[{name}]", "/effort_controller/commands (in order)",
                              T[:, c], cmd.effort[:, c], 0))
    elif cmd.log_ns.size:
        notes.append(f"/effort_controller/commands not compared in order: {cmd.log_ns.size} "
                     f"recorded, {len(commands)} recomputed")
    return out, status_mismatch, notes


def rerun(run: RunData, params: RunParameters | None = None,
          changes: list[str] | None = None) -> RerunResult:
    """Re-run one loaded bag (``params`` default: the bag's own) and compare."""
    if run.system is None:
        raise ConfigError(f"{run.path}: {run.config_problem or 'no system'}")
    params = params or run.params
    desired, commands = rerun_outputs(run, params)
    comparisons, mismatches, notes = compare(run, desired, commands)
    return RerunResult(run.label, run.system.name, int(run.states.stamp_ns.size),
                       list(changes or []), desired, commands, comparisons, mismatches, notes)


def format_result(result: RerunResult) -> str:
    """The comparison table."""
    head = (f"rerun {result.label} ({result.system}, {result.states} states); changes: "
            + ("; ".join(result.changes) if result.changes else "none"))
    lines = [head, f"{'quantity':<28} {'vs':<30} {'matched':>8} {'unmatched':>9} "
             f"{'max |diff|':>11} {'rms diff':>11} {'max |rec|':>11}"]
    for c in result.comparisons:
        lines.append(f"{c.quantity:<28} {c.against[:30]:<30} {c.matched:>8} {c.unmatched:>9} "
                     f"{c.max_abs_diff:>11.3e} {c.rms_diff:>11.3e} {c.max_abs_recorded:>11.3e}")
    lines.append(f"status mismatches: {result.status_mismatches}; overall max |diff| "
                 f"{result.max_abs_diff:.3e}")
    lines += [f"note: {n}" for n in result.notes]
    return "\n".join(lines)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="rerun", description=__doc__.split("\n\n")[0])
    ap.add_argument("bag", type=Path)
    ap.add_argument("--law", default=None,
                    help=f"stabilizer law {list(LAW_NAMES)} or tracker law "
                         f"{list(TRACKER_NODE_LAWS)}")
    ap.add_argument("-p", dest="params", action="append", default=[], metavar="NAME=VALUE",
                    help="parameter change ([node.]name=value), repeatable")
    ap.add_argument("--json", type=Path, default=None, help="write the comparison as JSON")
    ap.add_argument("--check", type=float, default=None, metavar="TOL",
                    help="exit 1 unless every max |diff| <= TOL and nothing is unmatched")
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> None:
    ns = parse_args(argv)
    try:
        run = load_run(ns.bag)
    except (BagError, OSError) as exc:
        print(f"rerun: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    if run.damage:
        print(f"rerun: {ns.bag} is damaged; re-running what was recovered:", file=sys.stderr)
        for d in run.damage:
            print(f"  [{d.kind}] {d.detail}", file=sys.stderr)
    try:
        params, changes = apply_changes(run.params, ns.law, ns.params)
        result = rerun(run, params, changes)
    except ConfigError as exc:
        print(f"rerun: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    print(format_result(result))
    if ns.json:
        ns.json.write_text(json.dumps(result.to_dict(), indent=2))
    if ns.check is not None:
        bad = [c for c in result.comparisons if c.max_abs_diff > ns.check or c.unmatched]
        if bad or result.status_mismatches or not result.comparisons:
            print(f"rerun: check failed (tolerance {ns.check:g})", file=sys.stderr)
            raise SystemExit(1)


if __name__ == "__main__":
    main()
