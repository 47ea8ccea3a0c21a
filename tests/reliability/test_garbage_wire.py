"""Garbage on the wire while the graph runs: the nodes keep running and keep converging.

A raw DDS writer (cyclonedds' ``ddspy_write`` on this process's writers)
sends bytes on /joint_states and /effort_controller/commands at ~150 Hz each
for the whole realtime run, interleaved with the real traffic:

- samples whose strings are not UTF-8 (valid CDR: Cyclone passes them on,
  the runtime's decoder refuses them -> counted ``decode_errors``);
- byte-mutated real samples (Cyclone drops those that are not valid CDR at
  the writer; the rest decode to nonsense -> rejected by validation);
- well-formed but invalid messages (NaN, wrong lengths, unknown joints).

Only garbage that must be refused is sent: a well-formed, finite, 2-entry
command from a rogue publisher is a valid command, indistinguishable on the
wire from the tracker's (authenticating publishers is SROS2's job).
"""

from __future__ import annotations

import math
import random
import time

from cyclonedds._clayer import ddspy_write
from nh_kinematics.ros_interface import LAYOUTS
from reliability_helpers import (
    FakeRobot,
    Float64MultiArray,
    InProcess,
    JointState,
    ProcessGraph,
    garbage_command,
    garbage_joint_state,
)

LIMIT = 1000.0
NAMES = set(LAYOUTS["two_wheel"].joint_names)


def _refused_command(data: bytes) -> bool:
    try:
        msg = Float64MultiArray.deserialize(data)
    except Exception:  # noqa: BLE001
        return True
    return len(msg.data) != 2 or not all(math.isfinite(a) for a in msg.data)


def _refused_state(data: bytes) -> bool:
    try:
        msg = JointState.deserialize(data)
    except Exception:  # noqa: BLE001
        return True
    return set(msg.name) != NAMES or len(msg.name) != 2


def _mutated(rng: random.Random, sample: bytes) -> bytes:
    data = bytearray(sample)
    for _ in range(rng.randrange(1, 4)):
        data[4 + rng.randrange(len(data) - 4)] = rng.randrange(256)
    return bytes(data) + b"\0" * ((-len(data)) % 4)


def test_nodes_survive_garbage_and_keep_converging(domain_id: int, tmp_path) -> None:
    rng = random.Random(3)
    graph = ProcessGraph("two_wheel", tmp_path, domain_id,
                         overrides=["mode:=realtime", "t_final:=0.0"])
    real_js = JointState(name=["right_wheel_joint", "left_wheel_joint"], position=[0.1, 0.2],
                         velocity=[0.0, 0.0], effort=[0.0, 0.0]).serialize()
    real_cmd = Float64MultiArray(data=[1.0, 2.0]).serialize()
    invalid_states = [
        JointState(name=["right_wheel_joint", "left_wheel_joint"], position=[math.nan, 0.0],
                   velocity=[0.0, 0.0]),
        JointState(name=["right_wheel_joint", "caster"], position=[0.0, 0.0],
                   velocity=[0.0, 0.0]),
        JointState(name=["right_wheel_joint", "left_wheel_joint"], position=[0.0],
                   velocity=[0.0, 0.0]),
    ]
    invalid_cmds = [Float64MultiArray(data=[1.0]), Float64MultiArray(data=[math.nan, 0.0]),
                    Float64MultiArray(data=[1.0, 2.0, 3.0])]
    sent = {"js": 0, "cmd": 0, "js_refused_by_dds": 0, "cmd_refused_by_dds": 0}
    with InProcess(domain_id) as g:
        # Listens to v_d only: its own garbage on /joint_states is not its problem.
        evil = g.add(FakeRobot("two_wheel", name="garbage", listen=("v_d", "diagnostics")))
        graph.start_all()
        try:
            assert g.spin_until(lambda: len(evil.v_d) > 100, 40), "graph did not start"
            end = time.monotonic() + 8.0
            while time.monotonic() < end:
                kind = rng.randrange(3)
                if kind == 0:
                    js, cmd = garbage_joint_state(), garbage_command()
                elif kind == 1:
                    js, cmd = _mutated(rng, real_js), _mutated(rng, real_cmd)
                else:
                    js = rng.choice(invalid_states).serialize()
                    cmd = rng.choice(invalid_cmds).serialize()
                    js += b"\0" * ((-len(js)) % 4)
                    cmd += b"\0" * ((-len(cmd)) % 4)
                if _refused_state(js):
                    ok = ddspy_write(evil.js_pub._ref, js) == 0
                    sent["js" if ok else "js_refused_by_dds"] += 1
                if _refused_command(cmd):
                    ok = ddspy_write(evil.cmd_pub._ref, cmd) == 0
                    sent["cmd" if ok else "cmd_refused_by_dds"] += 1
                g.spin_for(0.006)
            alive = graph.alive()
        finally:
            graph.stop()
    assert all(alive.values()), f"a node died under garbage: {alive}"
    assert sent["js"] > 300 and sent["cmd"] > 300, sent
    plant = graph.summary("plant")
    stab = graph.summary("kinematic_stabilizer")
    trk = graph.summary("adaptive_tracker")
    assert plant and stab and trk, "a node did not write its summary (did not shut down cleanly)"
    for name, s in (("plant", plant), ("stabilizer", stab), ("tracker", trk)):
        assert s["decode_errors"] > 50, (name, s["decode_errors"])
    assert plant["rejected_commands"] > 50
    assert stab["rejected_total"] > 50 and trk["rejected"] > 100
    for name in ("plant", "kinematic_stabilizer", "adaptive_tracker"):
        log = graph.log(name)
        assert "Traceback" not in log, log[-2000:]
        assert "dropped a malformed" in log
    # Still behaving: efforts finite and bounded, rho decreasing as in a normal run.
    assert plant["max_applied_effort"] <= LIMIT and math.isfinite(plant["max_applied_effort"])
    rho = [r.msg.rho for r in evil.v_d if r.msg.status == 0]
    assert rho[-1] < 0.7 * rho[0], (rho[0], rho[-1])
    commanded = [a for r in evil.diagnostics for a in r.msg.effort]
    assert commanded and all(math.isfinite(a) and abs(a) <= LIMIT for a in commanded)
