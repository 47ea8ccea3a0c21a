"""The compiled codec against the generated one: per sample, and in the composed graph.

``nh_dds_runtime/_cdr.c`` encodes and decodes where it is built (``./nh``'s
bootstrap), the generated Python codec where not or with ``NH_CDR=python``. This prints

- per type, one sample encoded and decoded by each (best of 7 x 20000 calls,
  microseconds), after checking that both give the same bytes and message;
- with ``--pairs N``, N interleaved pairs of composed runs of the shipped container
  (two-wheel robot, 20 s) with ``NH_CDR=python`` and without: lockstep steps/s and the
  final states (which must be equal), or with ``--mode realtime`` the whole graph's CPU.

    python benchmarks/codec_bench.py [--pairs 5] [--mode lockstep|realtime]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import timeit
from functools import partial
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
#: the graph's messages on the composed step's path (state pair, v_d, command)
HOT_TYPES = ("sensor_msgs/msg/JointState", "nav_msgs/msg/Odometry",
             "nh_msgs/msg/ReducedVelocityStamped", "std_msgs/msg/Float64MultiArray")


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


def codec_times() -> list[dict[str, Any]]:
    from nh_dds_runtime.definitions import fielddefs
    from nh_dds_runtime.interfaces import _class_for

    from nh_dds_runtime import codec

    if codec._cdr is None:
        raise SystemExit("the compiled codec is not built (./nh builds it with cc)")
    rows = []
    for typename in HOT_TYPES:
        msg = sample(typename)
        encode, decode, _ = codec.build_codec(typename, fielddefs, _class_for)
        prog = codec.program(typename, fielddefs, _class_for)
        c_encode, c_decode = partial(codec._cdr.encode, prog), partial(codec._cdr.decode, prog)
        data = encode(msg)
        if c_encode(msg) != data or not decode(data) == c_decode(data) == msg:
            raise AssertionError(f"{typename}: the codecs disagree")
        row: dict[str, Any] = {"type": typename, "bytes": len(data)}
        n = 20000
        for what, generated, compiled in (("encode", partial(encode, msg), partial(c_encode, msg)),
                                          ("decode", partial(decode, data),
                                           partial(c_decode, data))):
            py = min(timeit.repeat(generated, number=n, repeat=7)) / n
            c = min(timeit.repeat(compiled, number=n, repeat=7)) / n
            row[what] = {"python_us": round(py * 1e6, 2), "compiled_us": round(c * 1e6, 2),
                         "ratio": round(py / c, 1)}
        rows.append(row)
    return rows


def graph_run(compiled: bool, mode: str, seconds: float, domain: int) -> dict[str, Any]:
    """One composed run of the shipped container in a new process; its plant summary."""
    with tempfile.TemporaryDirectory() as tmp:
        summary = Path(tmp) / "plant.json"
        args = []
        for node in ("plant", "kinematic_stabilizer", "adaptive_tracker"):
            args += ["-p", f"{node}:system:=two_wheel", "-p", f"{node}:mode:={mode}"]
        cmd = [sys.executable, "-m", "nh_bringup.container",
               "plant", "kinematic_stabilizer", "adaptive_tracker", "--ros-args",
               "--params-file", str(ROOT / "src/nh_bringup/config/two_wheel.yaml"), *args,
               "-p", f"plant:t_final:={seconds}", "-p", f"plant:summary_file:={summary}"]
        env = dict(os.environ, NH_ROS_BACKEND="dds", ROS_DOMAIN_ID=str(domain),
                   NH_CDR="" if compiled else "python")
        done = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
        if done.returncode or not summary.exists():
            raise RuntimeError(f"container run failed ({done.returncode}): {done.stderr[-800:]}")
        s = json.loads(summary.read_text())
    return {"compiled": compiled, "steps_per_s": round(s["steps_per_s"], 1),
            "cpu": round(s.get("active_cpu_fraction", 0.0), 4),
            "p99_ms": (s.get("latency_ms") or {}).get("p99"), "x_final": s["x_final"]}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=0)
    ap.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per run")
    ap.add_argument("--domain-id", type=int, default=196)
    a = ap.parse_args(argv)
    out: dict[str, Any] = {"per_sample": codec_times()}
    for row in out["per_sample"]:
        print(f"{row['type']:38s} {row['bytes']:4d} B  " + "  ".join(
            f"{what} {row[what]['python_us']:5.2f} -> {row[what]['compiled_us']:5.2f} us "
            f"({row[what]['ratio']}x)" for what in ("encode", "decode")), file=sys.stderr)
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
        print(f"pair: {key} {pair[0][key]} python, {pair[1][key]} compiled codec "
              f"({pairs[-1]['ratio']}x){same}", file=sys.stderr)
    out["pairs"], out["mode"] = pairs, a.mode
    json.dump(out, sys.stdout)
    print()


if __name__ == "__main__":
    main()
