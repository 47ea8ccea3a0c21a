"""Benchmark of the runtime through its rclpy API (figures are printed, nothing asserted).

    ./nh python benchmarks/runtime_bench.py [--samples 2000] [--rate 500]

* ping-pong: this process publishes sensor_msgs/JointState on ``/bench/ping`` from a
  timer at ``--rate`` Hz, a child process echoes each sample on ``/bench/pong`` with its
  receive time; one-way latency uses CLOCK_MONOTONIC (shared by processes on a host),
  round trip is measured in this process.
* CPU: a child process with an idle node (one subscription, no traffic) and a child
  publishing JointState from a 500 Hz timer (with one matched subscriber), each
  measured with psutil over a few seconds.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import threading
import time
from typing import Any

import numpy as np

JOINTS = ["left_wheel", "right_wheel", "caster"]


def _stamp_ns(stamp: Any) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _set_stamp(stamp: Any, ns: int) -> None:
    stamp.sec, stamp.nanosec = divmod(ns, 1_000_000_000)


def _spin_then_shutdown(node: Any, seconds: float, *, stop_on_interrupt: bool = False) -> None:
    """A child role's end: spin ``node`` for ``seconds``, then shut the context down
    (also on Ctrl-C if ``stop_on_interrupt``)."""
    from nh_dds_runtime.seam import ExternalShutdownException, rclpy

    stops = (ExternalShutdownException, KeyboardInterrupt) if stop_on_interrupt else (
        ExternalShutdownException)
    node.create_timer(seconds, rclpy.try_shutdown)
    try:
        rclpy.spin(node)
    except stops:
        pass
    rclpy.try_shutdown()


def role_echo(seconds: float) -> None:
    from nh_dds_runtime.seam import Node, import_message, rclpy

    joint_state = import_message("sensor_msgs/msg/JointState")
    rclpy.init(args=[])
    node = Node("bench_echo")
    pub = node.create_publisher(joint_state, "/bench/pong", 10)

    def echo(msg: Any) -> None:
        msg.header.frame_id = str(time.monotonic_ns())
        pub.publish(msg)

    node.create_subscription(joint_state, "/bench/ping", echo, 10)
    _spin_then_shutdown(node, seconds, stop_on_interrupt=True)


def role_idle(seconds: float) -> None:
    from nh_dds_runtime.seam import Node, import_message, rclpy

    rclpy.init(args=[])
    node = Node("bench_idle")
    node.create_subscription(import_message("sensor_msgs/msg/JointState"), "/bench/none",
                             lambda m: None, 10)
    _spin_then_shutdown(node, seconds)


def role_pub500(seconds: float) -> None:
    from nh_dds_runtime.seam import Node, import_message, rclpy

    joint_state = import_message("sensor_msgs/msg/JointState")
    rclpy.init(args=[])
    node = Node("bench_pub500")
    pub = node.create_publisher(joint_state, "/bench/stream", 10)
    clock = node.get_clock()
    msg = joint_state(name=list(JOINTS))
    rng = np.random.default_rng(0)

    def tick() -> None:
        msg.header.stamp = clock.now().to_msg()
        msg.position = rng.random(3)
        msg.velocity = [0.1, 0.2, 0.3]
        msg.effort = [0.0, 0.0, 0.0]
        pub.publish(msg)

    node.create_timer(1.0 / 500.0, tick)
    _spin_then_shutdown(node, seconds)


def _child(role: str, seconds: float, env: dict[str, str]) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, __file__, "--role", role, "--seconds", str(seconds)],
        env=env,
    )


def _cpu_percent(proc: subprocess.Popen, warmup: float, window: float) -> float:
    import psutil

    ps = psutil.Process(proc.pid)
    time.sleep(warmup)
    ps.cpu_percent(None)
    time.sleep(window)
    return ps.cpu_percent(None)


def _pct(values: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(values), q))


def ping_pong(samples: int, rate: float, env: dict[str, str]) -> dict[str, float]:
    from nh_dds_runtime.seam import ExternalShutdownException, Node, import_message, rclpy

    joint_state = import_message("sensor_msgs/msg/JointState")
    duration = samples / rate + 8.0
    echo = _child("echo", duration, env)
    rclpy.init(args=[])
    node = Node("bench_ping")
    pub = node.create_publisher(joint_state, "/bench/ping", 10)
    rtt: list[float] = []
    one_way: list[float] = []
    sent = [0]

    def on_pong(msg: Any) -> None:
        now = time.monotonic_ns()
        t_send = _stamp_ns(msg.header.stamp)
        rtt.append((now - t_send) / 1e3)
        one_way.append((int(msg.header.frame_id) - t_send) / 1e3)
        if len(rtt) >= samples:
            rclpy.try_shutdown()

    node.create_subscription(joint_state, "/bench/pong", on_pong, 10)
    msg = joint_state(name=list(JOINTS), position=[0.0] * 3, velocity=[0.0] * 3,
                      effort=[0.0] * 3)

    matched = [False]

    def tick() -> None:
        if not matched[0]:  # graph queries are slow: only until the echo is up
            matched[0] = pub.get_subscription_count() > 0 and node.count_publishers("/bench/pong")
            return
        sent[0] += 1
        msg.position = [float(sent[0]), 0.5, -0.5]
        _set_stamp(msg.header.stamp, time.monotonic_ns())
        pub.publish(msg)

    node.create_timer(1.0 / rate, tick)
    node.create_timer(duration, rclpy.try_shutdown)
    t0 = time.monotonic()
    try:
        rclpy.spin(node)
    except ExternalShutdownException:
        pass
    elapsed = time.monotonic() - t0
    rclpy.try_shutdown()
    echo.wait(timeout=duration + 5)
    warm = rtt[len(rtt) // 20:] or rtt
    warm_ow = one_way[len(one_way) // 20:] or one_way
    return {
        "sent": sent[0],
        "received": len(rtt),
        "elapsed_s": elapsed,
        "rtt_p50_us": _pct(warm, 50),
        "rtt_p99_us": _pct(warm, 99),
        "one_way_p50_us": _pct(warm_ow, 50),
        "one_way_p99_us": _pct(warm_ow, 99),
    }


def cpu_figures(env: dict[str, str], window: float = 4.0) -> dict[str, float]:
    out = {}
    idle = _child("idle", window + 3.0, env)
    out["idle_node_cpu_pct"] = _cpu_percent(idle, 1.5, window)
    idle.wait(timeout=15)

    from nh_dds_runtime.seam import ExternalShutdownException, Node, import_message, rclpy

    arrivals: list[float] = []
    rclpy.init(args=[])
    node = Node("bench_sink")
    node.create_subscription(import_message("sensor_msgs/msg/JointState"), "/bench/stream",
                             lambda data: arrivals.append(time.monotonic()), 10, raw=True)
    pub = _child("pub500", window + 3.0, env)
    node.create_timer(window + 3.5, rclpy.try_shutdown)
    result: dict[str, float] = {}
    measurer = threading.Thread(
        target=lambda: result.setdefault("cpu", _cpu_percent(pub, 1.5, window)), daemon=True
    )
    measurer.start()
    try:
        rclpy.spin(node)
    except ExternalShutdownException:
        pass
    rclpy.try_shutdown()
    measurer.join()
    pub.wait(timeout=15)
    out["pub500_node_cpu_pct"] = result.get("cpu", float("nan"))
    steady = arrivals[len(arrivals) // 10:]  # skip start-up
    span = steady[-1] - steady[0] if len(steady) > 1 else float("nan")
    out["pub500_received_rate_hz"] = (len(steady) - 1) / span
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--role", choices=["echo", "idle", "pub500"])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--samples", type=int, default=2000)
    parser.add_argument("--rate", type=float, default=500.0)
    args = parser.parse_args(argv)
    if args.role:
        {"echo": role_echo, "idle": role_idle, "pub500": role_pub500}[args.role](args.seconds)
        return
    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))
    env["NH_ROS_BACKEND"] = "dds"
    os.environ.update({"ROS_DOMAIN_ID": env["ROS_DOMAIN_ID"], "NH_ROS_BACKEND": "dds"})
    print(f"nh_dds_runtime benchmark (domain {env['ROS_DOMAIN_ID']}, {os.cpu_count()} CPUs)")
    pp = ping_pong(args.samples, args.rate, env)
    print(f"JointState ping-pong at {args.rate:.0f} Hz, {pp['received']}/{pp['sent']} samples "
          f"({pp['elapsed_s']:.1f} s):")
    for label, key in (("one-way latency", "one_way"), ("round trip", "rtt")):
        print(f"  {label:16s}  p50 {pp[key + '_p50_us']:7.0f} us   "
              f"p99 {pp[key + '_p99_us']:7.0f} us")
    cpu = cpu_figures(env)
    print(f"CPU idle node (1 subscription, no traffic): {cpu['idle_node_cpu_pct']:5.1f} % of a "
          "core")
    print(f"CPU 500 Hz timer + JointState publisher:    {cpu['pub500_node_cpu_pct']:5.1f} % of a "
          f"core (subscriber saw {cpu['pub500_received_rate_hz']:.0f} Hz)")


if __name__ == "__main__":
    main()
