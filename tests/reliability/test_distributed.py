"""Distributed run: the plant on one host, the controllers on another.

The two hosts are Linux network namespaces joined by a veth pair
(10.200.0.1/24 <-> 10.200.0.2/24); nothing else is reachable from inside
them, so no packet leaves the namespaces this test creates. Each host is
configured one of the two ways the README gives robot/workstation users:

- ``ros_env``: ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` and
  ``ROS_STATIC_PEERS=<other host>`` (the standard ROS 2 variables);
- ``cyclonedds_uri``: a Cyclone DDS file pinning the interface, unicast only,
  both hosts as peers (for machines with several interfaces).

- lockstep: the run equals the in-process simulator to 1e-9, as on one host
  (tests/graph/test_graph_lockstep.py), so it converges exactly as there;
- realtime: rho decreases as on one host, and the state->command latency
  over the link is reported.

By default nothing leaves localhost: tests/runtime/test_network.py
(test_default_config_is_loopback_only).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from nh_bringup.graph_config import CONFIG_DIR
from nh_bringup.params import closed_loop_config
from nh_experiments.closed_loop import simulate
from reliability_helpers import ProcessGraph

PLANT_IP, CONTROLLER_IP = "10.200.0.1", "10.200.0.2"


def _ip(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run(["ip", *args], capture_output=True, text=True, check=check,
                          timeout=20)


def _netns_unavailable() -> str | None:
    if os.geteuid() != 0:
        return "needs root to create network namespaces"
    if shutil.which("ip") is None:
        return "iproute2 ('ip') is not installed"
    probe = f"nhprobe{os.getpid()}"
    res = _ip("netns", "add", probe, check=False)
    if res.returncode != 0:
        return f"'ip netns add' failed: {res.stderr.strip()}"
    _ip("netns", "del", probe, check=False)
    return None


@pytest.fixture
def two_hosts():
    """Two namespaces 'robot' (plant) and 'workstation' (controllers) on one veth link.

    Yields (robot namespace, its veth, station namespace, its veth)."""
    reason = _netns_unavailable()
    if reason:
        pytest.skip(reason)
    tag = f"{os.getpid() % 100000}"
    robot, station = f"nhrobot{tag}", f"nhstation{tag}"
    va, vb = f"nhva{tag}", f"nhvb{tag}"
    try:
        _ip("netns", "add", robot)
        _ip("netns", "add", station)
        _ip("link", "add", va, "type", "veth", "peer", "name", vb)
        _ip("link", "set", va, "netns", robot)
        _ip("link", "set", vb, "netns", station)
        for ns, dev, addr in ((robot, va, PLANT_IP), (station, vb, CONTROLLER_IP)):
            _ip("-n", ns, "addr", "add", f"{addr}/24", "dev", dev)
            _ip("-n", ns, "link", "set", dev, "up")
            _ip("-n", ns, "link", "set", "lo", "up")
        yield robot, va, station, vb
    finally:
        for ns in (robot, station):
            _ip("netns", "del", ns, check=False)


CYCLONE_XML = """<CycloneDDS><Domain id="any">
  <General>
    <Interfaces><NetworkInterface name="{dev}"/></Interfaces>
    <AllowMulticast>false</AllowMulticast>
  </General>
  <Discovery>
    <ParticipantIndex>auto</ParticipantIndex>
    <Peers><Peer address="{robot_ip}"/><Peer address="{station_ip}"/></Peers>
  </Discovery>
</Domain></CycloneDDS>
"""


def _host(ns: str, dev: str, peer: str, style: str, tmp_path) -> list[str]:
    prefix = ["ip", "netns", "exec", ns, "env"]
    if style == "ros_env":
        return [*prefix, "ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET", f"ROS_STATIC_PEERS={peer}"]
    path = tmp_path / f"cyclonedds-{ns}.xml"
    path.write_text(CYCLONE_XML.format(dev=dev, robot_ip=PLANT_IP, station_ip=CONTROLLER_IP))
    return [*prefix, f"CYCLONEDDS_URI=file://{path}"]


def _graph(tmp_path, domain_id: int, hosts, overrides: list[str],
           style: str = "ros_env") -> ProcessGraph:
    robot, va, station, vb = hosts
    plant = _host(robot, va, CONTROLLER_IP, style, tmp_path)
    controllers = _host(station, vb, PLANT_IP, style, tmp_path)
    return ProcessGraph("two_wheel", tmp_path, domain_id, overrides=overrides,
                        prefix={"plant": plant, "kinematic_stabilizer": controllers,
                                "adaptive_tracker": controllers})


def _wait_plant(graph: ProcessGraph, timeout: float) -> int | None:
    proc = graph.children["plant"].proc
    try:
        return proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        return None


@pytest.mark.parametrize("style", ["ros_env", "cyclonedds_uri"])
def test_lockstep_across_hosts_equals_one_host(style: str, two_hosts, domain_id: int,
                                               tmp_path) -> None:
    t_final = 2.0
    overrides = ["mode:=lockstep", f"t_final:={t_final}"]
    graph = _graph(tmp_path, domain_id, two_hosts, overrides, style)
    graph.start_all()
    try:
        code = _wait_plant(graph, 120)
    finally:
        graph.stop()
    log = graph.log("plant")
    assert code == 0, f"plant exit {code}\n{log[-3000:]}"
    plant = graph.summary("plant")
    assert plant["steps"] == round(t_final / 0.002)
    reference = simulate(closed_loop_config(CONFIG_DIR / "two_wheel.yaml",
                                            ["system:=two_wheel", *overrides]))
    np.testing.assert_allclose(plant["x_final"], reference.x_final, rtol=0, atol=1e-9)
    np.testing.assert_allclose(plant["v_final"], reference.v_final, rtol=0, atol=1e-9)
    # The traffic went over the link: 1000 states out, 1000 commands back.
    robot, va = two_hosts[0], two_hosts[1]
    stats = Path(f"/sys/class/net/{va}/statistics")
    tx = int(_ip("netns", "exec", robot, "cat", str(stats / "tx_bytes")).stdout)
    rx = int(_ip("netns", "exec", robot, "cat", str(stats / "rx_bytes")).stdout)
    assert tx > 1000 * 200 and rx > 1000 * 50, (tx, rx)


def test_realtime_across_hosts_converges(two_hosts, domain_id: int, tmp_path) -> None:
    graph = _graph(tmp_path, domain_id, two_hosts, ["mode:=realtime", "t_final:=6.0"])
    started = time.monotonic()
    graph.start_all()
    try:
        code = _wait_plant(graph, 90)
    finally:
        graph.stop()
    assert code == 0, graph.log("plant")[-3000:]
    plant = graph.summary("plant")
    stab = graph.summary("kinematic_stabilizer")
    assert plant["steps"] == 3000 and time.monotonic() - started < 60
    # One command per published state (a late tick integrates several periods, one state).
    assert plant["commands_received"] > 0.9 * plant["states_published"], plant
    # x0 = (1, 1, 0.5): rho ~1.4 at the start; one host reaches ~0.6 at 6 s.
    assert stab["last_rho"] < 0.9, stab["last_rho"]
    assert plant["latency_ms"]["p50"] < 20.0, plant["latency_ms"]
    print(f"\nacross the veth link: latency {plant['latency_ms']}, rho {stab['last_rho']:.3f}, "
          f"states {plant['states_published']}, commands {plant['commands_received']}")
