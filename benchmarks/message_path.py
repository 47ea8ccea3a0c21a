"""Where a composed lockstep step goes, per node: encode + write, decode, the callback
body (fill + the node's logic), and the executor around them.

Runs the shipped container (plant, stabilizer, tracker in one process on the
runtime's executor) in this process, with timers wrapped around six runtime
functions (none copied: a change to the runtime is measured as it is); prints one
JSON object.  The wrappers add ~0.3 us per call (a few
percent of a step), so the figures are a little above an unwrapped run's.

    python benchmarks/message_path.py [--t-final 10] [--system two_wheel]

- ``encode``: ``Publisher.publish`` less its write and hand-over (the generated
  codec's ``serialize``, the type check, the padding);
- ``write``: the DDS write of those bytes (Cyclone; no local reader takes them: the
  container's nodes are intra-process, ``nh_dds_runtime.intra_process``) and their
  hand-over to the subscriptions of the same process;
- ``decode``: ``Subscription._deserialize`` of every sample the node takes;
- ``callback``: the node's callbacks less the decode and the node's own publishes
  (the message fills, input checks, pairing and the control law);
- ``executor``: the executor's wait, collect, take and queueing, for all nodes
  (CPU time of ``spin_once`` less the callbacks it ran, from the first command on).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-final", type=float, default=10.0)
    ap.add_argument("--system", default="two_wheel")
    ap.add_argument("--domain-id", type=int, default=214)
    a = ap.parse_args(argv)
    os.environ["NH_ROS_BACKEND"] = "dds"
    os.environ["ROS_DOMAIN_ID"] = str(a.domain_id)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

    from nh_dds_runtime.executor import Executor

    from nh_bringup import container
    from nh_dds_runtime import entities

    pc = time.perf_counter_ns
    acc: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    stack: list[list[int]] = []  # per running callback: [time spent in nested parts]

    def node_of(endpoint: object) -> str:
        return endpoint._node.get_name()  # type: ignore[attr-defined]

    publish = entities.Publisher.publish
    write = entities.write
    deliver = entities.Publisher._deliver_locally
    io = [0]  # write + hand-over time of the publish running now (publishes never nest)

    def timed_write(ref, data, what):  # noqa: ANN001, ANN202
        t0 = pc()
        try:
            return write(ref, data, what)
        finally:
            io[0] += pc() - t0

    def timed_deliver(self, data):  # noqa: ANN001, ANN202
        t0 = pc()
        try:
            return deliver(self, data)
        finally:
            io[0] += pc() - t0

    def timed_publish(self, msg):  # noqa: ANN001, ANN202
        io[0] = 0
        t0 = pc()
        try:
            return publish(self, msg)
        finally:
            total = pc() - t0
            name = node_of(self)
            acc[name]["encode"] += total - io[0]
            acc[name]["write"] += io[0]
            if stack:
                stack[-1][0] += total

    def timed_decoder(sub, decode):  # noqa: ANN001, ANN202
        name = node_of(sub)

        def timed(data):  # noqa: ANN001, ANN202
            t0 = pc()
            msg = decode(data)
            dt = pc() - t0
            acc[name]["decode"] += dt
            if stack:
                stack[-1][0] += dt
            return msg

        return timed

    dispatch = entities.Subscription.dispatch

    def timed_dispatch(self, data, info):  # noqa: ANN001, ANN202
        if not getattr(self, "_bench_timed", False):  # the decoder is set per subscription
            self._deserialize = timed_decoder(self, self._deserialize)
            self._bench_timed = True
        stack.append([0])
        t0 = pc()
        try:
            return dispatch(self, data, info)
        finally:
            total = pc() - t0
            nested = stack.pop()[0]
            name = node_of(self)
            acc[name]["callback"] += total - nested
            acc[name]["messages_in"] += 1
            acc["*"]["callbacks"] += total

    spin_once = Executor._spin_once_impl

    cpu = time.thread_time_ns  # a blocked wait is not the executor's cost

    def timed_spin_once(self, timeout_sec, drain):  # noqa: ANN001, ANN202
        if not acc["plant"]["messages_in"]:  # start-up (discovery): not counted
            return spin_once(self, timeout_sec, drain)
        t0 = cpu()
        before = acc["*"]["callbacks"]
        try:
            return spin_once(self, timeout_sec, drain)
        finally:
            acc["*"]["spin"] += cpu() - t0
            acc["*"]["spin_callbacks"] += acc["*"]["callbacks"] - before

    entities.Publisher.publish = timed_publish
    entities.Publisher._deliver_locally = timed_deliver
    entities.write = timed_write  # the name Publisher.publish calls
    entities.Subscription.dispatch = timed_dispatch
    Executor._spin_once_impl = timed_spin_once

    params = ROOT / "src" / "nh_bringup" / "config" / f"{a.system}.yaml"
    argv_c = ["container", "plant", "kinematic_stabilizer", "adaptive_tracker",
              "--ros-args", "--params-file", str(params), "-p", "plant:mode:=lockstep",
              "-p", f"plant:t_final:={a.t_final}"]
    t0 = time.perf_counter()
    code = 0
    try:
        container.main(argv_c)
    except SystemExit as exc:
        code = exc.code
    wall = time.perf_counter() - t0
    steps = max(acc["plant"]["messages_in"], 1)  # one command per step
    per_step = {node: {k: round(v / steps / 1e3, 2) for k, v in parts.items()
                       if k != "messages_in"}
                for node, parts in acc.items() if node != "*"}
    for node, parts in acc.items():
        if node != "*":
            per_step[node]["messages_in"] = round(parts["messages_in"] / steps, 2)
    star = acc["*"]
    out = {"system": a.system, "steps": steps, "exit_code": code, "wall_s": round(wall, 2),
           "us_per_step": per_step,
           "executor_us_per_step": round((star["spin"] - star["spin_callbacks"]) / steps / 1e3,
                                         2),
           "spin_us_per_step": round(star["spin"] / steps / 1e3, 2)}
    json.dump(out, sys.stdout)
    print()


if __name__ == "__main__":
    main()
