"""An outside tester's hostile inputs against a realtime graph, each from a separate process.

The graph (plant, stabilizer, tracker: three processes, the shipped two_wheel params,
realtime) runs; ``hostile_publisher.py`` -- a fourth process -- publishes one kind of
hostile input for a few seconds. Every test checks that the input is refused or
reported where the README's failure table says, with the reaction time printed
(``-s`` shows it), and that control is not degraded:

- hostile stamps (far future, an hour old, negative, zero) alternating with the real
  ones: rejected (``stamp_off_clock``), never a time jump, no controller reset;
- huge finite values (1e308 states and v_d): rejected (``outside_envelope``) before the
  math, no reset, no per-message ERROR line;
- out-of-limit effort commands [1e308, -1e308]: counted and logged (rate-limited);
  clipped or rejected by ``command_limit_policy``;
- a rogue publisher of valid, conflicting states: detected (DDS matched publications),
  warned, counted and listed; with ``extra_publisher_policy: refuse`` the robot is
  stopped while it publishes and recovers when it is gone;
- Cyclone DDS's own malformed-packet lines under raw RTPS garbage: rate-limited.
"""

from __future__ import annotations

import math
import os
import random
import re
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hostile_publisher import MARK_EFFORT
from nh_kinematics.ros_messages import stamp_ns
from reliability_helpers import FakeRobot, InProcess, ProcessGraph, monitored_graph

HERE = Path(__file__).resolve().parent
LIMIT = 1000.0


def hostile(mode: str, seconds: float, rate: float = 100.0) -> subprocess.Popen:
    """Start hostile_publisher.py MODE as its own process (this test's domain)."""
    env = {**os.environ, "NH_ROS_BACKEND": "dds", "PYTHONUNBUFFERED": "1",
           "PYTHONPATH": os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")])}
    return subprocess.Popen([sys.executable, str(HERE / "hostile_publisher.py"), mode,
                             str(seconds), str(rate)], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def finish(proc: subprocess.Popen) -> dict[str, float]:
    """Wait for the hostile process; its ``matched``/``start``/``done`` lines."""
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0, out
    return {m[1]: float(m[2]) for m in re.finditer(r"^(matched|start|done) (\S+)$", out, re.M)}


def _rho(mon: FakeRobot, t0: float = 0.0, t1: float = math.inf) -> list[float]:
    """The stabilizer's rho (not a hostile process's v_d, whose law is "test")."""
    return [r.msg.rho for r in mon.v_d
            if r.msg.status == 0 and r.msg.law != "test" and t0 <= r.wall <= t1]


def _plant_states(mon: FakeRobot) -> list[tuple[float, list[float]]]:
    """(stamp s, applied efforts) of the plant's joint states (not a rogue's)."""
    return [(stamp_ns(r.msg.header.stamp) / 1e9, list(r.msg.effort)) for r in mon.states
            if tuple(r.msg.effort) != MARK_EFFORT]


def _run(tmp_path: Path, domain_id: int, mode: str, seconds: float,
         overrides: list[str] | None = None, pre: float = 2.0, post: float = 1.0):
    """The graph with a monitor; ``mode`` published for ``seconds`` after ``pre`` s."""
    with monitored_graph(tmp_path, domain_id, overrides or []) as (graph, g, mon):
        g.spin_for(pre)
        proc = hostile(mode, seconds)
        g.spin_until(lambda: proc.poll() is not None, seconds + 40)
        times = finish(proc)
        g.spin_for(post)
        alive = graph.alive()
    assert all(alive.values()), f"a node died: {alive}"
    return graph, mon, times


def test_hostile_stamps_are_rejected_and_never_reset_the_controllers(domain_id, tmp_path):
    graph, mon, times = _run(tmp_path, domain_id, "stamps", 4.0)
    stab = graph.summary_of("kinematic_stabilizer", "rejected", "time_jumps")
    trk = graph.summary_of("adaptive_tracker", "rejected_by_reason", "time_jump_resets")
    sent = times["done"]
    print(f"\n{sent:.0f} hostile pairs: stabilizer rejected {stab['rejected']}, tracker "
          f"{trk['rejected_by_reason']}; time jumps {stab['time_jumps']}, "
          f"{trk['time_jumps']}; resets {trk['time_jump_resets']}")
    assert stab["time_jumps"] == 0 and trk["time_jumps"] == 0 and trk["time_jump_resets"] == 0
    assert stab["rejected"].get("stamp_off_clock", 0) >= 0.9 * 2 * sent
    # The tracker's keep-last queue (qos_depth) also holds the plant's 500 Hz states and
    # its v_d: a loaded machine overwrites some hostile halves before they are taken
    # (89 % taken beside two busy loops and a second graph); every one taken is refused.
    assert trk["rejected_by_reason"].get("state.stamp_off_clock", 0) >= 0.7 * 2 * sent
    # Control not degraded: rho keeps falling through the attack (nominal ~10 %/s here).
    rho = _rho(mon, times["start"], times["start"] + 4.0)
    assert rho and rho[-1] < 0.8 * rho[0], (rho[0], rho[-1])
    log = graph.log("adaptive_tracker")
    assert "time jump" not in log and "Traceback" not in log
    assert log.count("[stamp_off_clock]") <= 4.0 + 3  # rate-limited: one a second


def test_huge_finite_values_are_rejected_before_the_math(domain_id, tmp_path):
    graph, mon, times = _run(tmp_path, domain_id, "huge", 4.0)
    stab = graph.summary_of("kinematic_stabilizer", "rejected")
    trk = graph.summary_of("adaptive_tracker", "rejected_by_reason", "nonfinite_resets")
    plant = graph.summary_of("plant", "max_applied_effort")
    sent = times["done"]
    print(f"\n{sent:.0f} huge states + v_d: stabilizer rejected {stab['rejected']}, tracker "
          f"{trk['rejected_by_reason']}, resets {trk['nonfinite_resets']} non-finite, "
          f"{trk['time_jump_resets']} time jump")
    # Each hostile pair is refused: by the envelope once paired, or (a half whose stamp
    # is behind the plant's latest) by the stamp order; none reaches the math. Which of
    # the two depends on the delivery delay against the plant's 2 ms period: about half
    # by the envelope on a quiet machine, 49 % seen beside two busy loops; a tenth shows
    # that the envelope path is taken at all. The nodes' keep-last queues also hold the
    # plant's states (and the tracker's the stabilizer's v_d): under load some hostile
    # samples are overwritten before they are taken (89 % of the hostile pairs counted
    # beside a second test run), hence 0.7; what matters is that none taken reaches the
    # math.
    for name, got in (("stabilizer", stab["rejected"]), ("tracker", {
            k.removeprefix("state."): n for k, n in trk["rejected_by_reason"].items()
            if k.startswith("state.")})):
        assert got.get("outside_envelope", 0) >= 0.1 * sent, (name, got)
        assert got["outside_envelope"] + got.get("stamp_not_increasing", 0) >= 0.7 * sent, (
            name, got)
    assert trk["rejected_by_reason"].get("outside_envelope", 0) >= 0.7 * sent  # the v_d
    assert trk["nonfinite_resets"] == 0 and trk["time_jump_resets"] == 0
    assert plant["max_applied_effort"] <= LIMIT
    log = graph.log("adaptive_tracker")
    assert "non-finite effort" not in log and log.count("ERROR") == 0, log[-1500:]
    assert log.count("[outside_envelope]") <= 2 * (4.0 + 3)  # state and v_d: one a second
    rho = _rho(mon, times["start"], times["start"] + 4.0)
    assert rho and rho[-1] < 0.8 * rho[0], (rho[0], rho[-1])


@pytest.mark.parametrize("policy", ["clip", "reject"])
def test_out_of_limit_commands_are_counted_and_clipped_or_rejected(policy, domain_id,
                                                                    tmp_path):
    """The plant alone (the hostile process is its only commander), realtime."""
    graph = ProcessGraph("two_wheel", tmp_path, domain_id,
                         overrides=["mode:=realtime", "t_final:=0.0",
                                    f"command_limit_policy:={policy}"])
    with InProcess(domain_id) as g:
        mon = g.add(FakeRobot("two_wheel", name="monitor", publish=False, listen=("states",)))
        graph.start("plant", ["-p", "plant:expected_subscribers:=0"])
        try:
            assert g.spin_until(lambda: len(mon.states) > 50, 40), "plant did not start"
            proc = hostile("commands", 3.0)
            g.spin_until(lambda: proc.poll() is not None, 45)
            times = finish(proc)
            g.spin_for(0.5)
        finally:
            graph.stop()
    plant = graph.summary_of("plant", "out_of_limit_commands", "rejected")
    applied = [(stamp_ns(r.msg.header.stamp) / 1e9, max(map(abs, r.msg.effort)))
               for r in mon.states]
    hit = [t for t, e in applied if t > times["start"] and e > 0.0]
    print(f"\n{policy}: {times['done']:.0f} commands [1e308, -1e308]: out_of_limit "
          f"{plant['out_of_limit_commands']}, rejected {plant['rejected']}, "
          f"max applied {plant['max_applied_effort']}"
          + (f", first applied {hit[0] - times['start']:.3f} s after the first" if hit else ""))
    assert plant["out_of_limit_commands"] >= 0.9 * times["done"]
    log = graph.log("plant")
    assert "Traceback" not in log
    if policy == "clip":
        assert plant["max_applied_effort"] == LIMIT and hit
        assert 1 <= log.count("beyond effort_limit") <= 3.0 + 3  # at most one a second
    else:
        assert plant["max_applied_effort"] == 0.0 and not hit, "an out-of-limit command applied"
        assert plant["rejected"].get("out_of_limit", 0) == plant["out_of_limit_commands"]
        assert 1 <= log.count("[out_of_limit]") <= 3.0 + 3


def _warn_wall(log: str, needle: str) -> float | None:
    """The wall time (rcutils stamp) of the first log line containing ``needle``."""
    for line in log.splitlines():
        if needle in line:
            m = re.search(r"\] \[(\d+\.\d+)\]", line)
            if m:
                return float(m[1])
    return None


def test_rogue_state_publisher_is_detected_and_refused(domain_id, tmp_path):
    graph, mon, times = _run(tmp_path, domain_id, "states", 4.0,
                             overrides=["extra_publisher_policy:=refuse"], post=3.0)
    stab = graph.summary_of("kinematic_stabilizer", "publishers", "refused")
    trk = graph.summary_of("adaptive_tracker", "publishers", "refused_commands")
    for name, s in (("stabilizer", stab), ("tracker", trk)):
        js = s["publishers"]["/joint_states"]
        assert s["extra_publisher_events"] >= 1 and js["max_publishers"] == 2, (name, s)
        assert len(js["seen"]) == 2, js  # both publishers listed (GIDs)
        assert s["publishers"]["/odom"]["max_publishers"] == 2
    warned = {n: _warn_wall(graph.log(n), "2 publishers on /joint_states")
              for n in ("kinematic_stabilizer", "adaptive_tracker")}
    assert all(warned.values()), warned
    detect = max(warned.values()) - times["matched"]
    # Refused: zero effort applied while the rogue publishes ...
    applied = _plant_states(mon)
    zero_at = next((t for t, e in applied if t > times["matched"]
                    and all(a == 0.0 for a in e)), None)
    assert zero_at is not None, "the plant kept applying effort with a rogue state publisher"
    during = [e for t, e in applied if zero_at + 0.2 < t < times["start"] + 3.5]
    assert during and all(all(a == 0.0 for a in e) for e in during)
    # ... and control resumes once it is gone.
    after = [e for t, e in applied if t > times["start"] + 4.0 + 1.5]
    assert after and any(any(a != 0.0 for a in e) for e in after), "no recovery"
    print(f"\nrogue state publisher: warned {detect:.2f} s after it matched, zero effort "
          f"applied after {zero_at - times['matched']:.2f} s; stabilizer refused "
          f"{stab['refused']} states, tracker {trk['refused_commands']} commands")
    assert detect < 2.0 and zero_at - times["matched"] < 2.5


def test_rogue_command_publisher_is_warned_about_and_listed(domain_id, tmp_path):
    """Default policy (warn): the plant keeps running, says so, and lists both publishers."""
    graph, mon, times = _run(tmp_path, domain_id, "commands", 2.0, pre=1.0)
    plant = graph.summary_of("plant", "publishers", "out_of_limit_commands")
    cmd = plant["publishers"]["/effort_controller/commands"]
    assert plant["extra_publisher_events"] >= 1 and cmd["max_publishers"] == 2, plant
    assert len(cmd["seen"]) == 2
    wall = _warn_wall(graph.log("plant"), "2 publishers on /effort_controller/commands")
    assert wall is not None
    print(f"\nrogue command publisher: warned {wall - times['matched']:.2f} s after it matched")
    assert wall - times["matched"] < 2.0


def _rtps_garbage(rng: random.Random) -> bytes:
    """An RTPS header (vendor 1.16) followed by a DATA submessage whose lengths lie."""
    head = b"RTPS" + bytes([2, 1, 1, 16]) + bytes(rng.randrange(256) for _ in range(12))
    body = bytes(rng.randrange(256) for _ in range(rng.randrange(4, 60)))
    return head + bytes([0x15, 0x01]) + struct.pack("<H", rng.randrange(8, 200)) + body


def test_cyclone_malformed_packet_lines_are_rate_limited(domain_id, tmp_path):
    """Raw RTPS garbage at every DDS port of the domain (Cyclone logs each packet)."""
    graph = ProcessGraph("two_wheel", tmp_path, domain_id,
                         overrides=["mode:=realtime", "t_final:=6.0"])
    graph.start("plant", ["-p", "plant:expected_subscribers:=0"])
    rng = random.Random(1)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    ports = [7400 + 250 * domain_id + k for k in range(40)]
    try:
        time.sleep(3.0)
        sent, end = 0, time.monotonic() + 3.0
        while time.monotonic() < end:
            data = _rtps_garbage(rng)
            for port in ports:
                try:
                    sock.sendto(data, ("127.0.0.1", port))
                    sent += 1
                except OSError:
                    pass
            time.sleep(0.002)
        graph.children["plant"].proc.wait(timeout=30)
    finally:
        sock.close()
        graph.stop()
    plant = graph.summary_of("plant", "dds_log_lines_suppressed")
    log = graph.log("plant")
    lines = log.count("malformed packet received")
    print(f"\n{sent} garbage packets: {lines} malformed-packet lines in the log, "
          f"{plant['dds_log_lines_suppressed']} suppressed")
    assert plant["dds_log_lines_suppressed"] > 100
    assert 1 <= lines <= 3.0 + 2, log[-2000:]  # one a second (and one at the start)
    assert "more like it since the last report" in log
