"""With the default (localhost) range nothing that arrives outside ``lo`` reaches a node.

Cyclone DDS 11.0.1 binds its unicast receive sockets to 0.0.0.0 whatever the interface
selection (no option changes it), so without more a packet sent from another host to
any of this host's addresses at a DDS port reaches Cyclone's RTPS parser. The runtime
therefore pins those sockets to ``lo`` (``SO_BINDTODEVICE``,
``nh_dds_runtime.network.pin_sockets_to_loopback``).

Two network namespaces joined by a veth pair (10.200.0.1 <-> 10.200.0.2, nothing else
reachable): a plant runs in the first with the default environment; from the second, raw
RTPS garbage is sent to 10.200.0.1 at every DDS port of the domain for 2 s. Cyclone logs
each malformed packet it parses ("malformed packet received"): none may appear. Then, as
the control that the probe would see them, the same garbage is sent from inside the
first namespace to 127.0.0.1: those are parsed and logged.
"""

from __future__ import annotations

import subprocess
import sys
import time

from reliability_helpers import ProcessGraph
from test_distributed import CONTROLLER_IP, PLANT_IP, _ip, two_hosts  # noqa: F401

SENDER = r"""
import random, socket, struct, sys, time
host, base, seconds = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
rng = random.Random(1)
sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
sent, end = 0, time.monotonic() + seconds
while time.monotonic() < end:
    head = b"RTPS" + bytes([2, 1, 1, 16]) + bytes(rng.randrange(256) for _ in range(12))
    body = bytes(rng.randrange(256) for _ in range(rng.randrange(4, 60)))
    data = head + bytes([0x15, 0x01]) + struct.pack("<H", rng.randrange(8, 200)) + body
    for port in range(base, base + 40):
        try:
            sock.sendto(data, (host, port))
            sent += 1
        except OSError:
            pass
    time.sleep(0.005)
print(sent)
"""


def _send(ns: str, host: str, base: int, seconds: float) -> int:
    out = subprocess.run(["ip", "netns", "exec", ns, sys.executable, "-c", SENDER, host,
                          str(base), str(seconds)], capture_output=True, text=True,
                         timeout=seconds + 30, check=True)
    return int(out.stdout.strip())


def test_packets_from_outside_lo_never_reach_cyclone(two_hosts, domain_id, tmp_path):  # noqa: F811
    robot, _, station, _ = two_hosts
    graph = ProcessGraph("two_wheel", tmp_path, domain_id,
                         overrides=["mode:=realtime", "t_final:=30.0"],
                         prefix={"plant": ["ip", "netns", "exec", robot]})
    graph.start("plant", ["-p", "plant:expected_subscribers:=0"])
    base = 7400 + 250 * domain_id
    try:
        # An event, not a fixed wait: the plant's sockets exist (3 s was too short for
        # its start-up beside a second test worker), then a second for the rest of them.
        pid = graph.children["plant"].proc.pid

        def plant_sockets() -> list[str]:
            sockets = _ip("netns", "exec", robot, "ss", "-ulpn").stdout
            return [ln.split()[3] for ln in sockets.splitlines() if f"pid={pid}," in ln]

        deadline = time.monotonic() + 60.0
        while not plant_sockets() and time.monotonic() < deadline:
            time.sleep(0.5)
        time.sleep(1.0)
        mine = plant_sockets()
        outside = _send(station, PLANT_IP, base, 2.0)
        time.sleep(1.0)
        log_outside = graph.log("plant")
        t0 = time.time()
        inside = _send(robot, "127.0.0.1", base, 1.0)
        time.sleep(1.0)
        log_all = graph.log("plant")
    finally:
        graph.stop()
    print(f"\nplant's UDP sockets: {mine}; {outside} garbage packets from {CONTROLLER_IP} to "
          f"{PLANT_IP}: {log_outside.count('malformed packet')} parsed; {inside} from "
          f"inside to 127.0.0.1: {log_all.count('malformed packet')} log lines "
          f"(first {_first(log_all, 'malformed packet') - t0:.3f} s after sending began)")
    assert mine and all(a.startswith("127.0.0.1:") or "%lo:" in a for a in mine), mine
    assert outside > 1000
    assert "malformed packet" not in log_outside, log_outside[-1500:]
    assert "malformed packet" in log_all  # the control: the probe does see parsed packets


def _first(log: str, needle: str) -> float:
    for line in log.splitlines():
        if needle in line:
            return float(line.split()[0])
    return float("nan")
