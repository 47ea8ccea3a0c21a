"""Graph runner: starts plant, stabilizer and tracker (and the recorder) as processes.

This replaces a launch file (unavailable here). Each node runs in its own
Python process over DDS, exactly as ``ros2 run`` would start it, with the
system's params YAML and any ``-p name:=value`` overrides (given to every
node; each node applies the ones it declares). The runner

- shows progress (sim time, rho, distance to goal) on long runs,
- stops everything cleanly on completion (the plant reaches t_final),
  Ctrl-C, SIGTERM (exit 130 / 143) or the death of any node: no orphans
  (children also get SIGTERM if the runner itself is killed with SIGKILL),
  and a non-zero exit naming the node or the signal,
- prints and writes a summary (``summary.json`` in the run directory).

Each node (or composed group, ``--compose``) can run on either backend
(``--backend rclpy`` for all, ``--backend plant=dds`` for one): real rclpy needs a
sourced ROS 2 Jazzy; without one the runner sources it through
``scripts/ros2_jazzy.sh`` when the repository has it.

``--namespace /robot1`` runs the robot under a namespace (its topics follow, several
robots share a domain); ``--live`` adds the Foxglove WebSocket bridge (live view). The
run directory holds the rosbag2 bag directory ``bag/`` with summaries and logs beside it.

Usage: ``./nh graph --system car [--mode realtime] [--t-final 30] [-p beta:=30]``.

The runner is this module (command line, parameter checks before anything starts) and
five beside it: ``graph_config`` (the nodes, :class:`GraphRun`, each node's
arguments), ``graph_processes`` (start and stop the processes), ``graph_environment``
(a sourced Jazzy for the rclpy backend), ``graph_supervisor`` (:func:`run_graph`:
supervision, progress, failures) and ``graph_summary`` (the summary and the
recording check).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import NoReturn

from nh_node_tools.schema import load_schema

from nh_bringup.graph_config import (
    BACKENDS,
    CONFIG_DIR,
    DEFAULT_COMPOSE,
    NODE_NAMES,
    NODES,
    RECORDER,
    SYSTEMS,
    GraphRun,
)
from nh_bringup.graph_summary import format_summary
from nh_bringup.graph_supervisor import run_graph


def refuse(message: str) -> NoReturn:
    """A refusal before anything starts: one line on stderr, exit code 2."""
    print(f"graph: {message}", file=sys.stderr, flush=True)
    raise SystemExit(2)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line (no usage block), exit code 2
        refuse(f"{message} (see --help)")


def _domain_id(text: str) -> int:
    from nh_dds_runtime.network import NetworkConfigError, domain_id_from_env

    try:
        return domain_id_from_env(int(text, 10))  # the range rule lives there
    except ValueError as exc:  # NetworkConfigError is one
        why = str(exc) if isinstance(exc, NetworkConfigError) else f"{text!r} is not an integer"
        raise argparse.ArgumentTypeError(why) from None


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"{text} must be a finite number >= 0 (0 = none)")
    return value


def check_overrides(params_file: Path, overrides: list[str], record: bool = True) -> list[str]:
    """The graph's parameters checked with the node schemas before anything starts.

    Refused (``refuse``: one line naming the parameter, exit 2): a params file or an
    override value the nodes' reader rejects, an override for a node the graph does
    not have, and any value a node's schema refuses (for the node's effective
    parameters: params file sections, then the overrides). Returned as warnings:
    overrides no node of the graph uses, a node-scoped override the node does not
    declare, empty or mis-targeted params files (the nodes say the same in their logs).
    """
    from nh_analysis.run_params import RunParameters
    from nh_dds_runtime.params_yaml import ParamsFileError, load_params_file, parse_param_value
    from nh_node_tools.schema import declared_anywhere, override_warnings

    try:
        table = load_params_file(params_file)
    except ParamsFileError as exc:
        refuse(str(exc))
    nodes = [name for name, _ in NODES] + ([RECORDER[0]] if record else [])
    warnings: list[str] = []
    for ov in overrides:
        lhs, _, text = ov.partition(":=")
        target, sep, name = lhs.rpartition(":")
        if sep and target not in NODE_NAMES:
            refuse(f"-p {ov!r}: {target!r} is no node of the graph "
                   f"({', '.join(sorted(NODE_NAMES))})")
        try:
            parse_param_value(text, f"-p {ov!r}")
        except ParamsFileError as exc:
            refuse(str(exc))
        if name not in declared_anywhere():
            warnings.append(f"-p {ov!r}: parameter {name!r} is declared by no node of this "
                            "project: ignored")
    try:
        params = RunParameters.from_params_file(params_file, overrides)
    except (ValueError, ParamsFileError) as exc:
        refuse(str(exc))
    for node in nodes:
        values = params.node(node)
        try:
            resolved = load_schema(node).resolve(values, machine=True)
        except ValueError as exc:
            refuse(f"invalid parameters for node {node!r}: {exc}")
        system = resolved.get("system")
        schema = load_schema(node)
        for ov in overrides:
            lhs = ov.partition(":=")[0]
            target, sep, name = lhs.rpartition(":")
            if sep and target == node and not schema.declares(name, system):
                why = (f"declares {name!r} only for systems {sorted(schema[name].per_system)}"
                       if name in schema else f"does not declare {name!r}")
                warnings.append(f"-p {ov!r}: node {node!r} {why}: ignored")
        for line in override_warnings(node, f"/{node}", system, table,
                                      lambda n, s=schema, y=system: s.declares(n, y)):
            if line not in warnings:
                warnings.append(line)
    return warnings


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = _Parser(prog="graph", description=__doc__.split("\n\n")[0])
    ap.add_argument("--system", choices=SYSTEMS, default="two_wheel")
    ap.add_argument("--mode", choices=("lockstep", "realtime"), default=None)
    ap.add_argument("--t-final", type=float, default=None, help="simulated seconds")
    ap.add_argument("--params-file", type=Path, default=None,
                    help="ros__parameters YAML (default: the system's shipped file)")
    ap.add_argument("-p", dest="overrides", action="append", default=[],
                    metavar="[NODE:]NAME:=VALUE",
                    help="parameter override for every node, or for NODE only")
    ap.add_argument("--run-dir", type=Path, default=None)
    ap.add_argument("--no-record", action="store_true")
    ap.add_argument("--domain-id", type=_domain_id, default=None,
                    help="ROS_DOMAIN_ID of the run (0..232)")
    ap.add_argument("--quiet", action="store_true")
    ap.add_argument("--timeout", type=_seconds, default=0.0,
                    help="wall-clock limit, s (0 = none)")
    ap.add_argument("--compose", action="append", nargs="?", const=DEFAULT_COMPOSE,
                    default=[], metavar="NODE,NODE,...",
                    help="run these nodes in one process on one executor (repeatable; "
                         f"alone: {DEFAULT_COMPOSE})")
    ap.add_argument("--no-intra-process", action="store_true",
                    help="composed nodes talk over DDS, not in-process (the A/B of it)")
    ap.add_argument("--backend", action="append", default=[], metavar="[NODE=]BACKEND",
                    help="rclpy or dds, for every node or for NODE only (repeatable); "
                         "default: NH_ROS_BACKEND, else rclpy if it imports")
    ap.add_argument("--namespace", default="", metavar="NS",
                    help="run the robot under this namespace (e.g. /robot1: topics "
                         "/robot1/joint_states, ...); several robots share one domain")
    ap.add_argument("--live", action="store_true",
                    help="serve every graph topic to Foxglove / Lichtblick over the Foxglove "
                         "WebSocket protocol (ws://127.0.0.1:PORT)")
    ap.add_argument("--live-port", type=int, default=8765, metavar="PORT",
                    help="port of the live view (default 8765, Foxglove's)")
    return ap.parse_args(argv)


def parse_compose(specs: list[str]) -> list[list[str]]:
    """``["plant,kinematic_stabilizer"]`` -> [["plant", "kinematic_stabilizer"]]."""
    groups: list[list[str]] = []
    for spec in specs:
        group = [n.strip() for n in spec.split(",") if n.strip()]
        unknown = [n for n in group if n not in NODE_NAMES]
        if unknown or len(group) < 2 or len(set(group)) != len(group):
            raise SystemExit(f"graph: --compose {spec!r}: give two or more distinct nodes of "
                             f"{', '.join(sorted(NODE_NAMES))}")
        if any(set(group) & set(g) for g in groups):
            raise SystemExit(f"graph: --compose {spec!r}: a node is in two groups")
        groups.append(group)
    return groups


def parse_backends(specs: list[str]) -> dict[str, str]:
    """``["rclpy", "plant=dds"]`` -> {node: backend} (later entries win)."""
    out: dict[str, str] = {}
    for spec in specs:
        node, sep, backend = spec.rpartition("=")
        if backend not in BACKENDS:
            raise SystemExit(f"graph: --backend {spec!r}: backend must be one of {BACKENDS}")
        if sep and node not in NODE_NAMES:
            raise SystemExit(f"graph: --backend {spec!r}: no node {node!r} "
                             f"(nodes: {', '.join(sorted(NODE_NAMES))})")
        for name in ([node] if sep else sorted(NODE_NAMES)):
            out[name] = backend
    return out


def graph_run_from_args(ns: argparse.Namespace) -> GraphRun:
    overrides = list(ns.overrides)
    for ov in overrides:
        if ":=" not in ov:
            refuse(f"malformed override {ov!r}: expected [NODE:]NAME:=VALUE")
    if ns.mode:
        overrides.append(f"mode:={ns.mode}")
    if ns.t_final is not None:
        overrides.append(f"t_final:={ns.t_final}")
    params = ns.params_file or CONFIG_DIR / f"{ns.system}.yaml"
    if not params.exists():
        refuse(f"params file {params} does not exist")
    overrides.insert(0, f"system:={ns.system}")
    for line in check_overrides(params, overrides, record=not ns.no_record):
        print(f"graph: warning: {line}", file=sys.stderr, flush=True)
    run_dir = ns.run_dir or Path("runs") / time.strftime(f"%Y%m%d-%H%M%S-{ns.system}")
    return GraphRun(system=ns.system, run_dir=run_dir, params_file=params, overrides=overrides,
                    record=not ns.no_record, domain_id=ns.domain_id, quiet=ns.quiet,
                    timeout=ns.timeout, backends=parse_backends(ns.backend),
                    compose=parse_compose(ns.compose), intra_process=not ns.no_intra_process,
                    namespace=_namespace(ns.namespace),
                    live=ns.live, live_port=ns.live_port)


def _namespace(text: str) -> str:
    """``robot1`` or ``/robot1`` -> ``/robot1``; "" -> "" (a valid ROS namespace or a refusal)."""
    import re

    text = text.strip()
    if not text or text == "/":
        return ""
    ns = "/" + text.strip("/")
    if not re.fullmatch(r"(/[A-Za-z_][A-Za-z0-9_]*)+", ns):
        refuse(f"--namespace {text!r} is not a ROS namespace (e.g. /robot1)")
    return ns


def main(argv: list[str] | None = None) -> None:
    run = graph_run_from_args(parse_args(argv))
    code, summary = run_graph(run)
    print(format_summary(summary), flush=True)
    raise SystemExit(code)


if __name__ == "__main__":
    main()
