"""Singular and unsafe states: STATUS_SINGULAR with zero v_d near a chart's singular set;
saturated efforts are clipped, reported, and do not wind up the adaptive terms."""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pytest
from nh_adaptive_tracker.tracker_node import TrackerNode
from nh_bringup.graph_supervisor import run_graph
from nh_kinematic_stabilizer.stabilizer_node import ReducedVelocityStamped, StabilizerNode
from nh_kinematics.ros_messages import stamp_ns
from reliability_helpers import FakeRobot, InProcess, shipped_graph_run

MARGIN = 0.05
HALF_PI = 0.5 * math.pi
# (system, state within MARGIN of the singular set, what is singular, a state well inside)
NEAR_SINGULAR = [
    ("car", [0.5, 0.2, HALF_PI - 0.02, 0.0], "theta -> +pi/2", [0.5, 0.2, 0.3, 0.0]),
    ("car", [0.5, 0.2, -HALF_PI + 0.02, 0.0], "theta -> -pi/2", [0.5, 0.2, 0.3, 0.0]),
    ("car", [0.5, 0.2, 0.3, HALF_PI - 0.02], "phi -> +pi/2", [0.5, 0.2, 0.3, 0.2]),
    ("hopping", [0.5, -0.5, 0.02], "r -> 0", [0.5, -0.5, 1.5]),
    ("space", [0.3, 0.4, 0.02], "th2 -> 0", [0.3, 0.4, 1.0]),
    ("space", [0.3, 0.4, math.pi - 0.02], "th2 -> pi", [0.3, 0.4, 1.0]),
]


@pytest.mark.parametrize(("system", "x_sing", "what", "x_ok"), NEAR_SINGULAR,
                         ids=[f"{s}:{w}" for s, _, w, _ in NEAR_SINGULAR])
def test_stabilizer_reports_singular_and_commands_zero(system, x_sing, what, x_ok,
                                                       domain_id: int, capfd) -> None:
    with InProcess(domain_id, [f"system:={system}", f"singular_margin:={MARGIN}"]) as g:
        fake = g.add(FakeRobot(system))
        stab = g.add(StabilizerNode())
        assert g.spin_until(lambda: fake.js_pub.get_subscription_count() >= 1
                            and stab.pub.get_subscription_count() >= 1, 10)
        outs = []
        for x in (x_ok, x_sing, x_sing, x_sing, x_ok):
            stamp = fake.send_state(x, np.zeros(2), time.time_ns())
            assert g.spin_until(lambda s=stamp: fake.v_d_for(s), 5), f"no output for {x}"
            outs.append(fake.v_d_for(stamp)[0])
    ok, *sing, ok2 = outs
    assert ok.status == ReducedVelocityStamped.STATUS_OK and any(a != 0 for a in ok.v_d)
    for out in sing:
        assert out.status == ReducedVelocityStamped.STATUS_SINGULAR, what
        assert list(out.v_d) == [0.0, 0.0] and list(out.vdot_d) == [0.0, 0.0]
        assert out.rho == -1.0
    assert ok2.status == ReducedVelocityStamped.STATUS_OK
    assert stab.singular == 3 and stab.singular_events == 1
    err = capfd.readouterr().err
    assert err.count("singular state, commanding zero velocity") == 1  # once per episode
    assert "inside the chart again" in err


def test_plant_started_near_the_singular_set(domain_id: int, tmp_path) -> None:
    """Car started at theta = 1.5 (0.07 from pi/2), margin 0.1: the graph stops the car."""
    overrides = ["system:=car", "t_final:=0.5", "singular_margin:=0.1",
                 "initial_state:=[1.0, 0.5, 1.5, 0.0]"]
    run = shipped_graph_run("car", tmp_path, domain_id, overrides, timeout=120.0)
    code, summary = run_graph(run)
    assert code == 0, json.dumps(summary, indent=1)
    stab = summary["nodes"]["kinematic_stabilizer"]
    plant = summary["nodes"]["plant"]
    assert stab["singular"] == plant["steps"] + 1 and stab["published"] == 0
    assert stab["singular_events"] == 1
    assert np.all(np.isfinite(plant["x_final"])) and np.all(np.isfinite(plant["v_final"]))
    assert np.linalg.norm(plant["v_final"]) < 1e-6  # v_d = 0 and v(0) = 0: it stays put
    assert summary["nodes"]["adaptive_tracker"]["peak_effort"] < 1e-6


def _drive(g: InProcess, fake: FakeRobot, v_d: list[float], n: int, stamp: int) -> int:
    """n samples of state (at rest) and v_d, one at a time; returns the last stamp."""
    for _ in range(n):
        stamp += 2_000_000
        fake.send_state([1.0, 1.0, 0.5], [0.0, 0.0], stamp)
        fake.send_vd(v_d, stamp)
        assert g.spin_until(lambda s=stamp: fake.diagnostics and stamp_ns(
            fake.diagnostics[-1].msg.header.stamp) == s, 5)
    return stamp


def _run_tracker(domain_id: int, limit: float, anti_windup: bool) -> tuple[list, TrackerNode]:
    params = ["system:=two_wheel", f"effort_limit:={limit}",
              f"anti_windup:={'true' if anti_windup else 'false'}"]
    with InProcess(domain_id, params) as g:
        fake = g.add(FakeRobot("two_wheel"))
        trk = g.add(TrackerNode())
        assert g.spin_until(lambda: trk.diag_pub.get_subscription_count() >= 1
                            and fake.vd_pub.get_subscription_count() >= 1, 10)
        stamp = _drive(g, fake, [1.0, 0.0], 300, 10**12)   # large error: saturates at low limit
        stamp = _drive(g, fake, [0.01, 0.0], 20, stamp)    # small error: unsaturated
        _drive(g, fake, [1.0, 0.0], 20, stamp)              # saturated again
        return [r.msg for r in fake.diagnostics], trk


def test_saturation_freezes_adaptation_no_windup(domain_id: int) -> None:
    limit = 2.0
    frozen, trk = _run_tracker(domain_id, limit, anti_windup=True)
    wound, _ = _run_tracker(domain_id, limit, anti_windup=False)
    free, _ = _run_tracker(domain_id, 1000.0, anti_windup=True)
    # Saturation is reported and the efforts are clipped.
    assert all(d.saturated for d in frozen[1:300])
    assert all(abs(a) <= limit for d in frozen for a in d.effort)
    assert trk.saturation_events == 2 and frozen[-1].saturation_events == 2
    assert not any(d.saturated for d in free)
    # Adaptive norms: frozen while saturated; without anti-windup they grow like the
    # unsaturated run's, integrating an error the actuators cannot remove.
    f_frozen = max(d.f_norm for d in frozen[:300])
    f_wound = wound[299].f_norm
    f_free = free[299].f_norm
    assert f_free > 1.0, f_free
    assert f_wound > 0.5 * f_free
    assert f_frozen <= 0.01 * f_wound, (f_frozen, f_wound)
    # Adaptation resumes once out of saturation.
    assert max(d.f_norm for d in frozen[300:320]) >= f_frozen


def test_plant_stops_cleanly_when_the_state_leaves_the_model(domain_id: int, capfd) -> None:
    """Hopping robot with its leg almost retracted, pushed in at full effort: the leg
    length reaches 0, where the true model is singular; the plant reports it and
    exits with code 3 instead of raising out of the callback or integrating NaN."""
    from nh_plant.plant_node import PlantNode

    with InProcess(domain_id, ["system:=hopping", "expected_subscribers:=0",
                               "initial_state:=[0.5, -0.5, 0.01]"]) as g:
        plant = g.add(PlantNode())
        x_before = plant.x.copy()
        for _ in range(200):
            plant.advance(np.array([0.0, -1000.0]))  # leg force inwards
            if plant.done:
                break
        assert plant.done and plant.exit_code == 3
        assert np.all(np.isfinite(plant.x)) and plant.x[2] > 0  # the last valid state
        assert plant.k < 200 and not np.array_equal(plant.x, x_before)
    assert "failed" in capfd.readouterr().err
