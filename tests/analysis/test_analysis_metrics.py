"""Metrics on a synthetic bag whose every number is known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest
from nh_analysis.metrics import compute_metrics, enter_and_stay
from nh_analysis.report import format_comparison, format_run
from nh_analysis.run_data import load_run
from synthetic_bag import Sample, run_metadata, write_bag

DT = 0.01
N = 1001  # t = 0 .. 10 s
X0 = np.array([0.8, -0.4, 0.2])
BUMP = range(600, 620)  # x gets +0.05 here: out of the 0.01 ball again
SINGULAR = 500  # v_d status SINGULAR at this sample
SATURATED = [*range(300, 310), *range(700, 705)]  # two saturation episodes
NO_COMMAND = (100, 101)  # states the tracker did not answer
LIMIT_HIT = 50  # T1 = effort limit here


def _t(k: int) -> float:
    return k * DT


def _samples() -> list[Sample]:
    out = []
    for k in range(N):
        t = _t(k)
        x = X0 * math.exp(-t)
        if k in BUMP:
            x = x + np.array([0.05, 0.0, 0.0])
        v = np.array([-0.5 * math.exp(-t), 0.1])
        e = np.array([0.1 * math.exp(-t), -0.05])
        effort = np.array([2.0 * math.sin(t), -3.0])
        if k == LIMIT_HIT:
            effort[0] = 1000.0
        s = Sample(round(t * 1e9), x, v, v_d=v + e, vdot_d=np.zeros(2), rho=math.exp(-t),
                   z=np.array([t, 2 * t, 3 * t]), effort=effort,
                   norms=(t / 10.0, abs(math.sin(t)), 2.0), saturated=k in SATURATED,
                   counters=(3 if k > 900 else 0, 0, (k >= 300) + (k >= 700)))
        if k == SINGULAR:
            s.status, s.rho, s.z = 1, -1.0, np.zeros(0)
        if k in NO_COMMAND:
            s.effort = None
        out.append(s)
    return out


@pytest.fixture(scope="module")
def metrics(tmp_path_factory: pytest.TempPathFactory) -> dict:
    path = tmp_path_factory.mktemp("m") / "known.mcap"
    write_bag(path, "two_wheel", _samples(), run_metadata("two_wheel", DT),
              log_offset=lambda topic, s: 500_000 if topic == "/adaptive_tracker/diagnostics"
              else 0)
    return compute_metrics(load_run(path), (0.1, 0.01, 0.001))


def _first(cond) -> float:
    return next(_t(k) for k in range(N) if cond(k))


def test_enter_and_stay_definition() -> None:
    t = np.arange(6.0)
    assert enter_and_stay(t, np.array([0, 1, 0, 1, 1, 1], bool)) == (1.0, 3.0)
    assert enter_and_stay(t, np.array([1, 1, 1, 1, 1, 1], bool)) == (0.0, 0.0)
    assert enter_and_stay(t, np.array([0, 1, 1, 1, 1, 0], bool)) == (1.0, None)
    assert enter_and_stay(t, np.zeros(6, bool)) == (None, None)


def test_convergence_times_and_final_errors(metrics: dict) -> None:
    conv = metrics["convergence"]
    dist = [float(np.max(np.abs(X0 * math.exp(-_t(k)) + (0.05 if k in BUMP else 0) *
                                np.array([1, 0, 0])))) for k in range(N)]
    w = {x["distance"]: x for x in conv["within"]}
    assert w[0.1]["enter_s"] == pytest.approx(_first(lambda k: dist[k] <= 0.1))
    assert w[0.1]["stay_s"] == pytest.approx(w[0.1]["enter_s"])  # the bump stays inside 0.1
    assert w[0.01]["enter_s"] == pytest.approx(_first(lambda k: dist[k] <= 0.01))
    assert w[0.01]["enter_s"] < 6.0
    assert w[0.01]["stay_s"] == pytest.approx(_t(BUMP[-1] + 1))  # left the ball in the bump
    assert w[0.001]["stay_s"] == pytest.approx(_first(lambda k: k > BUMP[-1] and
                                                      dist[k] <= 0.001))
    # rho = exp(-t) on OK samples only (the SINGULAR one, rho = -1, is not "inside")
    assert w[0.01]["rho_enter_s"] == pytest.approx(_first(lambda k: math.exp(-_t(k)) <= 0.01))
    assert w[0.01]["rho_stay_s"] == pytest.approx(w[0.01]["rho_enter_s"])
    assert conv["final_time_s"] == pytest.approx(10.0)
    xf = X0 * math.exp(-10.0)
    assert list(conv["final_error"]) == ["x", "y", "theta"]
    np.testing.assert_allclose(list(conv["final_error"].values()), xf, rtol=1e-12, atol=1e-15)
    assert conv["final_distance"] == pytest.approx(float(np.max(np.abs(xf))), rel=1e-12)
    assert conv["final_rho"] == pytest.approx(math.exp(-10.0), rel=1e-12)


def test_effort_and_tracking(metrics: dict) -> None:
    t = np.array([_t(k) for k in range(N) if k not in NO_COMMAND])
    t1 = 2.0 * np.sin(t)
    t1[np.flatnonzero(np.isclose(t, _t(LIMIT_HIT)))] = 1000.0
    act = metrics["effort"]["actuators"]
    assert list(act) == ["right_wheel_joint", "left_wheel_joint"]
    assert act["right_wheel_joint"]["peak"] == pytest.approx(1000.0)
    assert act["right_wheel_joint"]["rms"] == pytest.approx(float(np.sqrt(np.mean(t1**2))))
    assert act["right_wheel_joint"]["at_limit"] == 1
    assert act["left_wheel_joint"]["peak"] == pytest.approx(3.0)
    assert act["left_wheel_joint"]["rms"] == pytest.approx(3.0)
    assert metrics["effort"]["commands"] == N - len(NO_COMMAND)
    trk = metrics["tracking"]
    assert trk["source"] == "diagnostics"
    e_u = 0.1 * np.exp(-t)
    assert trk["components"]["u"]["rms"] == pytest.approx(float(np.sqrt(np.mean(e_u**2))))
    assert trk["components"]["u"]["peak"] == pytest.approx(0.1)
    assert trk["components"]["omega"]["rms"] == pytest.approx(0.05)
    assert trk["components"]["omega"]["final"] == pytest.approx(-0.05)
    assert trk["final_norm"] == pytest.approx(math.hypot(0.1 * math.exp(-10), 0.05))


def test_adaptation_events_and_timing(metrics: dict) -> None:
    t = np.array([_t(k) for k in range(N) if k not in NO_COMMAND])
    ada = metrics["adaptation"]
    assert ada["f"]["final"] == pytest.approx(1.0) and ada["f"]["peak"] == pytest.approx(1.0)
    assert ada["A"]["final"] == pytest.approx(abs(math.sin(10.0)))
    assert ada["A"]["peak"] == pytest.approx(float(np.max(np.abs(np.sin(t)))))
    assert ada["B"]["final"] == ada["B"]["peak"] == pytest.approx(2.0)
    ev = metrics["events"]
    assert ev["saturation_events"] == 2
    assert ev["saturated_samples"] == len(SATURATED)
    assert ev["tracker_counters"] == {"rejected_messages": 3, "stale_events": 0,
                                      "saturation_events": 2}
    assert ev["desired_status"] == {"ok": N - 1, "singular": 1, "invalid_state": 0}
    assert ev["rejected_state_messages"]["by_this_analysis"] == 0
    tim = metrics["timing"]
    assert tim["mode"] == "lockstep" and tim["dt_s"] == DT
    assert tim["states"] == N and tim["desired_velocities"] == N
    assert tim["commands"] == tim["diagnostics"] == N - len(NO_COMMAND)
    assert tim["clock_messages"] == N
    assert tim["unanswered_states"] == len(NO_COMMAND)
    assert tim["late_commands"] == 0 and tim["missed_deadlines"] == 0
    assert tim["latency_ms"]["p50"] == pytest.approx(0.5)
    assert tim["latency_ms"]["max"] == pytest.approx(0.5)
    assert metrics["data"]["damaged"] is False


def test_tables_show_the_numbers(metrics: dict) -> None:
    text = format_run(metrics)
    assert "unanswered states" in text and "2 (by stamps" in text
    assert "peak 1000" in text
    assert "stay 6.200 s" in text
    table = format_comparison([metrics, metrics])
    assert table.count("known") >= 2 and "final rho" in table


def test_realtime_gaps_late_answers_and_latency(tmp_path) -> None:
    """Realtime run: 3 + 1 missing control periods, 3 answers after the next state."""
    skipped = {50, 51, 52, 120}
    slow = {10, 11, 12}  # their diagnostics arrive 15 ms late (> one period of 10 ms)
    samples = [Sample(round(_t(k) * 1e9) + 10**18, X0, np.zeros(2), v_d=np.zeros(2),
                      rho=1.0, z=np.zeros(3), effort=np.zeros(2))
               for k in range(200) if k not in skipped]

    def offset(topic: str, s: Sample) -> int:
        if topic != "/adaptive_tracker/diagnostics":
            return 0
        k = round((s.stamp_ns - 10**18) / (DT * 1e9))
        return 15_000_000 if k in slow else 500_000

    path = write_bag(tmp_path / "rt.mcap", "two_wheel", samples,
                     run_metadata("two_wheel", DT, mode="realtime"), log_offset=offset,
                     t0_log_ns=0)
    tim = compute_metrics(load_run(path))["timing"]
    assert tim["mode"] == "realtime"
    assert tim["missed_deadlines"] == 4 and tim["gaps_over_2dt"] == 1
    assert tim["late_commands"] == len(slow)
    assert tim["unanswered_states"] == 0
    # latency = diagnostics receive - stamp = 1 ms + 0.5 ms (15 ms for the slow ones)
    assert tim["latency_ms"]["p50"] == pytest.approx(1.5)
    assert tim["latency_ms"]["max"] == pytest.approx(16.0)
