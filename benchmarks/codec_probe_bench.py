"""The compiled-codec probe: what a compiled XCDR1 decoder would give the composed graph.

Issue #12's composed targets are held by Python per message; the generated codec
(``nh_dds_runtime.codec``) is ~23 % of a composed lockstep step
(``benchmarks/message_path.py``: decode ~59, encode ~35 of ~410 us). This probe
measures the lever before anyone builds it into the product: a small C interpreter
(``probes/ccodec/ccodec_probe.c``) of an op program built here from the same field
definitions the generated codec walks, compiled with the machine's C compiler into a
cache directory. It prints

- per type, one sample decoded by the generated Python codec and by the probe (best of
  7 x 20000 calls, microseconds), after checking that both give equal messages;
- with ``--pairs N``, N interleaved pairs of 20 s composed lockstep runs (the shipped
  container, two-wheel robot) with the graph's four hot types decoded by the generated
  codec and by the probe (``--mode realtime``: CPU of the whole graph instead), and the
  final states of both (they must be equal: the decode is the same function).

    python benchmarks/codec_probe_bench.py [--pairs 5] [--mode lockstep|realtime]

Not the product: the nodes keep the generated codec; nothing imports this.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import sysconfig
import tempfile
import timeit
from functools import partial
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
SOURCE = Path(__file__).with_name("probes") / "ccodec" / "ccodec_probe.c"
#: the graph's messages on the composed step's path (state pair, v_d, command)
HOT_TYPES = ("sensor_msgs/msg/JointState", "nav_msgs/msg/Odometry",
             "nh_msgs/msg/ReducedVelocityStamped", "std_msgs/msg/Float64MultiArray")
# op codes of ccodec_probe.c, in its enum's order
NEW, POP, I32, U32, F64, U8, BOOL, STR, SEQ_F64, SEQ_STR, ARR_F64, SEQ_STRUCT = range(12)
_BASE = {"int32": I32, "uint32": U32, "float64": F64, "uint8": U8, "bool": BOOL,
         "string": STR}


def build_probe(cache: Path | None = None) -> Any:
    """Compile the probe (once per source change) and import it."""
    import hashlib
    import importlib.util

    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    digest = hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:12]
    cache = cache or Path(tempfile.gettempdir()) / f"nh_ccodec_probe_{digest}"
    cache.mkdir(parents=True, exist_ok=True)
    lib = cache / f"ccodec_probe{suffix}"
    if not lib.exists():
        cc = os.environ.get("CC", "cc")
        cmd = [cc, "-O2", "-shared", "-fPIC", f"-I{sysconfig.get_paths()['include']}",
               str(SOURCE), "-o", str(lib)]
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode:
            raise RuntimeError(f"{' '.join(cmd)} failed: {done.stderr[-800:]}")
    spec = importlib.util.spec_from_file_location("ccodec_probe", lib)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def program(typename: str) -> tuple:
    """The probe's op program for one message type (NotImplementedError for a field
    kind the probe does not read)."""
    from nh_dds_runtime.definitions import Nodetype, fielddefs
    from nh_dds_runtime.interfaces import _class_for

    ops: list[tuple] = [(NEW, None, _class_for(typename))]
    for name, (kind, spec) in fielddefs(typename)[1]:
        if kind == Nodetype.BASE and spec[0] in _BASE:
            ops.append((_BASE[spec[0]], name, None))
        elif kind == Nodetype.NAME:
            ops += [*program(spec), (POP, name, None)]
        elif kind in (Nodetype.SEQUENCE, Nodetype.ARRAY) and spec[0] == (Nodetype.BASE,
                                                                         ("float64", 0)):
            ops.append((SEQ_F64, name, None) if kind == Nodetype.SEQUENCE
                       else (ARR_F64, name, spec[1]))
        elif kind == Nodetype.SEQUENCE and spec[0] == (Nodetype.BASE, ("string", 0)):
            ops.append((SEQ_STR, name, None))
        elif kind == Nodetype.SEQUENCE and spec[0][0] == Nodetype.NAME:
            ops.append((SEQ_STRUCT, name, program(spec[0][1])))
        else:
            raise NotImplementedError(f"{typename}.{name}: {kind} {spec}")
    return tuple(ops)


def sample(typename: str) -> Any:
    """A message of the type as the graph fills it (names, frames, short vectors)."""
    from nh_dds_runtime.interfaces import import_message

    msg = import_message(typename)()
    if typename.endswith("/JointState"):
        msg.header.frame_id = "base_link"
        msg.name = ["right_wheel_joint", "left_wheel_joint"]
        msg.position, msg.velocity = [0.1, -0.2], [1.5, 2.5]
    elif typename.endswith("/Odometry"):
        msg.header.frame_id, msg.child_frame_id = "odom", "base_link"
        msg.pose.pose.position.x, msg.pose.pose.orientation.w = 1.0, 1.0
        msg.twist.twist.linear.x, msg.twist.twist.angular.z = 0.5, -0.3
    elif typename.endswith("/ReducedVelocityStamped"):
        msg.system, msg.law = "two_wheel", "rho_exponential"
        msg.v_d, msg.vdot_d, msg.z, msg.rho = [0.5, -0.1], [0.01, 0.02], [1.0, 0.5, 1.0], 1.4
    elif typename.endswith("/Float64MultiArray"):
        msg.data = [12.5, -3.0]
    return msg


def decode_times(probe: Any) -> list[dict[str, Any]]:
    rows = []
    for typename in HOT_TYPES:
        msg = sample(typename)
        data = msg.serialize()
        ops = program(typename)
        if probe.decode(ops, data) != msg:
            raise AssertionError(f"{typename}: the probe decodes a different message")
        n = 20000
        py = min(timeit.repeat(partial(type(msg).deserialize, data), number=n, repeat=7)) / n
        c = min(timeit.repeat(partial(probe.decode, ops, data), number=n, repeat=7)) / n
        rows.append({"type": typename, "bytes": len(data), "python_us": round(py * 1e6, 2),
                     "compiled_us": round(c * 1e6, 2), "ratio": round(py / c, 1)})
    return rows


def install(probe: Any) -> None:
    """Decode the hot types with the probe in this process (the A/B's B side)."""
    from nh_dds_runtime.interfaces import import_message

    for typename in HOT_TYPES:
        ops, decode = program(typename), probe.decode
        import_message(typename).deserialize = classmethod(
            lambda _cls, data, ops=ops, decode=decode: decode(ops, data))


def graph_run(compiled: bool, mode: str, seconds: float, domain: int) -> dict[str, Any]:
    """One composed run of the shipped container in a new process; its plant summary."""
    with tempfile.TemporaryDirectory() as tmp:
        summary = Path(tmp) / "plant.json"
        args = []
        for node in ("plant", "kinematic_stabilizer", "adaptive_tracker"):
            args += ["-p", f"{node}:system:=two_wheel", "-p", f"{node}:mode:={mode}"]
        cmd = [sys.executable, __file__, "--run-container", "1" if compiled else "0",
               "plant", "kinematic_stabilizer", "adaptive_tracker", "--ros-args",
               "--params-file", str(ROOT / "src/nh_bringup/config/two_wheel.yaml"), *args,
               "-p", f"plant:t_final:={seconds}", "-p", f"plant:summary_file:={summary}"]
        env = dict(os.environ, NH_ROS_BACKEND="dds", ROS_DOMAIN_ID=str(domain))
        done = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
        if done.returncode or not summary.exists():
            raise RuntimeError(f"container run failed ({done.returncode}): {done.stderr[-800:]}")
        s = json.loads(summary.read_text())
    return {"compiled": compiled, "steps_per_s": round(s["steps_per_s"], 1),
            "cpu": round(s.get("active_cpu_fraction", 0.0), 4),
            "p99_ms": (s.get("latency_ms") or {}).get("p99"), "x_final": s["x_final"]}


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--run-container"]:  # the child of graph_run
        if argv[1] == "1":
            install(build_probe())
        from nh_bringup import container

        container.main(["container", *argv[2:]])
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=0)
    ap.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per run")
    ap.add_argument("--domain-id", type=int, default=196)
    a = ap.parse_args(argv)
    probe = build_probe()
    out: dict[str, Any] = {"decode": decode_times(probe)}
    for row in out["decode"]:
        print(f"{row['type']:38s} {row['bytes']:4d} B  python {row['python_us']:5.2f} us  "
              f"compiled {row['compiled_us']:5.2f} us  ({row['ratio']}x)", file=sys.stderr)
    pairs = []
    for _ in range(a.pairs):
        pair = [graph_run(c, a.mode, a.seconds, a.domain_id) for c in (False, True)]
        key = "steps_per_s" if a.mode == "lockstep" else "cpu"
        pairs.append({"python": pair[0], "compiled": pair[1],
                      "ratio": round(pair[1][key] / pair[0][key], 3)})
        same = ""
        if a.mode == "lockstep":  # realtime runs differ by their timing anyway
            pairs[-1]["same_final_state"] = pair[0]["x_final"] == pair[1]["x_final"]
            same = f", same final state: {pairs[-1]['same_final_state']}"
        print(f"pair: {key} {pair[0][key]} python, {pair[1][key]} compiled decode "
              f"({pairs[-1]['ratio']}x){same}", file=sys.stderr)
    out["pairs"], out["mode"] = pairs, a.mode
    json.dump(out, sys.stdout)
    print()


if __name__ == "__main__":
    main()
