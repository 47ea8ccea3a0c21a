"""The numbers a control engineer reports for one run, from its recorded time series.

All times are seconds since the first state's stamp.  Definitions:

- distance to the goal: ``max_i |x_i - goal_i|`` over the configuration
  coordinates (mixed units, m and rad; wrapped headings for the mobile
  robots, see ``units.PERIODIC``), and separately ``rho`` from
  ``/desired_velocity`` (only OK-status samples);
- *enter* d: first sample with distance <= d; *stay* d: first sample after
  which the distance never exceeds d again (None if the last sample is outside);
- effort: peak |T| and RMS per actuator over every recorded command, and the
  number of command entries at the tracker's effort limit;
- tracking error ``e = v_d - v``: from the tracker's diagnostics, else from
  ``/desired_velocity`` and the states matched by stamp;
- adaptive gains: ``|f|, |A|_F, |B|_F`` at the end and their peaks;
- timing: states without a command (by stamp, from the diagnostics; else state
  count - command count); realtime only, estimated from the bag (the bag has
  no send times): late commands (the answer to state k reached the recorder
  after state k+1 did), missed deadlines (control periods dt without a state,
  ``sum(round(gap/dt) - 1)`` over stamp gaps, as the plant counts them) and
  gaps over 2 dt; latency state -> command (lockstep: diagnostics receive time
  - state receive time; realtime: diagnostics receive time - state stamp, one
  system clock, so it includes the recorder's own delay);
- events: saturation episodes (rising edges of the ``saturated`` flag), stale
  samples, the tracker's own counters, non-OK v_d statuses, rejected messages.

``compute_metrics`` returns plain JSON-ready values (None where the bag holds
no data for a metric).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from nh_kinematics.ros_interface import LAYOUTS
from nh_kinematics.ros_messages import NS_PER_S

from .run_data import STATUS_INVALID_STATE, STATUS_OK, STATUS_SINGULAR, RunData
from .units import PERIODIC

DEFAULT_DISTANCES = (0.1, 0.01, 0.001)
REALTIME_SKEW_NS = 60 * NS_PER_S  # stamps this close to receive times are ROS (wall) time


def _f(value: Any) -> float | None:
    """A float for JSON (None for NaN/inf/missing)."""
    if value is None:
        return None
    v = float(value)
    return v if math.isfinite(v) else None


def _rms(a: np.ndarray) -> float | None:
    a = a[np.isfinite(a)]
    return float(np.sqrt(np.mean(a * a))) if a.size else None


def _peak(a: np.ndarray) -> float | None:
    a = a[np.isfinite(a)]
    return float(np.max(np.abs(a))) if a.size else None


def configuration_error(run: RunData) -> np.ndarray:
    """``x - goal`` per sample, headings wrapped to (-pi, pi] where periodic."""
    if run.system is None or not run.states.x.size:
        return np.zeros((0, run.system.n if run.system else 0))
    err = run.states.x - run.system.goal
    for i in PERIODIC.get(run.system.name, ()):
        err[:, i] = math.pi - (math.pi - err[:, i]) % (2.0 * math.pi)
    return err


def enter_and_stay(t: np.ndarray, inside: np.ndarray) -> tuple[float | None, float | None]:
    """First time inside, and the time from which it stays inside to the end."""
    if not t.size:
        return None, None
    hits = np.flatnonzero(inside)
    enter = float(t[hits[0]]) if hits.size else None
    if not inside[-1]:
        return enter, None
    out = np.flatnonzero(~inside)
    return enter, float(t[0] if not out.size else t[out[-1] + 1])


def _mode(run: RunData) -> str:
    mode = run.params.node("plant").get("mode")
    if mode in ("lockstep", "realtime"):
        return str(mode)
    s = run.states
    if s.stamp_ns.size:
        skew = np.median(np.abs(s.log_ns - s.stamp_ns))
        return "realtime" if skew < REALTIME_SKEW_NS else "lockstep"
    return "unknown"


def _dt(run: RunData) -> float | None:
    dt = run.params.node("plant").get("dt")
    if isinstance(dt, int | float) and dt > 0:
        return float(dt)
    if run.states.stamp_ns.size > 2:
        return float(np.median(np.diff(run.states.stamp_ns))) / NS_PER_S
    return None


def convergence(run: RunData, distances: Sequence[float]) -> dict[str, Any]:
    """Final errors and the enter/stay times per distance (configuration and rho)."""
    system = run.system
    err = configuration_error(run)
    t = run.t(run.states.stamp_ns)
    des = run.desired
    ok = des.status == STATUS_OK
    t_rho, rho = run.t(des.stamp_ns)[ok], des.rho[ok]
    dist = np.max(np.abs(err), axis=1) if err.size else np.zeros(0)
    out: dict[str, Any] = {
        "final_time_s": _f(t[-1]) if t.size else None,
        "final_error": ({n: _f(e) for n, e in zip(system.config_names, err[-1], strict=True)}
                        if err.size and system else None),
        "final_distance": _f(dist[-1]) if dist.size else None,
        "initial_distance": _f(dist[0]) if dist.size else None,
        "final_rho": _f(rho[-1]) if rho.size else None,
        "initial_rho": _f(rho[0]) if rho.size else None,
        "within": [],
    }
    for d in distances:
        enter, stay = enter_and_stay(t, dist <= d)
        r_enter, r_stay = enter_and_stay(t_rho, rho <= d)
        out["within"].append({"distance": d, "enter_s": enter, "stay_s": stay,
                              "rho_enter_s": r_enter, "rho_stay_s": r_stay})
    return out


def effort(run: RunData) -> dict[str, Any]:
    """Peak / RMS per actuator over the recorded commands."""
    if run.system is None:
        return {"limit": None, "actuators": {}}
    joints = LAYOUTS[run.system.name].effort_joints
    T = run.commands.effort
    limit = run.tracker.effort_limit if run.tracker else None
    act = {}
    for i, name in enumerate(joints):
        col = T[:, i] if T.size else np.zeros(0)
        at_limit = (int(np.count_nonzero(np.abs(col[np.isfinite(col)]) >= limit * (1 - 1e-12)))
                    if limit else None)
        act[name] = {"peak": _peak(col), "rms": _rms(col), "at_limit": at_limit}
    return {"limit": limit, "commands": int(run.commands.log_ns.size),
            "malformed_commands": run.commands.malformed, "actuators": act}


def tracking_error_series(run: RunData) -> tuple[np.ndarray, np.ndarray, str]:
    """(t, e[N, r], source) from diagnostics, else from v_d and the states by stamp."""
    diag = run.diagnostics
    fresh = ~diag.stale_input  # stale rows: zero effort at the node's clock, no state
    if fresh.any():
        return run.t(diag.stamp_ns[fresh]), diag.tracking_error[fresh], "diagnostics"
    des, s = run.desired, run.states
    if not (des.stamp_ns.size and s.stamp_ns.size):
        return np.zeros(0), np.zeros((0, run.system.r if run.system else 0)), "none"
    index = {int(st): i for i, st in enumerate(s.stamp_ns.tolist())}
    pairs = [(j, index[int(st)]) for j, st in enumerate(des.stamp_ns.tolist())
             if int(st) in index]
    if not pairs:
        return np.zeros(0), np.zeros((0, run.system.r if run.system else 0)), "none"
    dj = np.array([p[0] for p in pairs])
    si = np.array([p[1] for p in pairs])
    return run.t(des.stamp_ns[dj]), des.v_d[dj] - s.v[si], "desired_velocity - state"


def tracking(run: RunData) -> dict[str, Any]:
    """RMS, peak and final tracking error per reduced velocity, and of its norm."""
    t, e, source = tracking_error_series(run)
    names = run.system.velocity_names if run.system else ()
    norm = np.linalg.norm(e, axis=1) if e.size else np.zeros(0)
    return {
        "source": source,
        "samples": int(t.size),
        "components": {n: {"rms": _rms(e[:, i]), "peak": _peak(e[:, i]),
                           "final": _f(e[-1, i]) if e.size else None}
                       for i, n in enumerate(names)},
        "rms_norm": _rms(norm),
        "final_norm": _f(norm[-1]) if norm.size else None,
    }


def adaptation(run: RunData) -> dict[str, Any]:
    """|f|, |A|_F, |B|_F at the end and at their peak."""
    N = run.diagnostics.norms
    out = {}
    for i, name in enumerate(("f", "A", "B")):
        col = N[:, i] if N.size else np.zeros(0)
        out[name] = {"final": _f(col[-1]) if col.size else None, "peak": _peak(col)}
    return out


def _fresh_diagnostics(run: RunData) -> tuple[np.ndarray, np.ndarray]:
    """(stamps, receive times) of the diagnostics that answer a state (not stale rows)."""
    diag = run.diagnostics
    fresh = ~diag.stale_input
    return diag.stamp_ns[fresh], diag.log_ns[fresh]


def _latencies_ms(run: RunData, realtime: bool) -> np.ndarray:
    stamps, logs = _fresh_diagnostics(run)
    s = run.states
    if not (stamps.size and s.stamp_ns.size):
        return np.zeros(0)
    index = {int(st): i for i, st in enumerate(s.stamp_ns.tolist())}
    out = []
    for st, log in zip(stamps.tolist(), logs.tolist(), strict=True):
        k = index.get(int(st))
        if k is not None:
            ref = int(s.stamp_ns[k]) if realtime else int(s.log_ns[k])
            out.append((log - ref) / 1e6)
    return np.asarray(out)


def timing(run: RunData) -> dict[str, Any]:
    """Answered states, late commands, missed deadlines and latency."""
    mode = _mode(run)
    realtime = mode == "realtime"
    s, diag = run.states, run.diagnostics
    d_stamps, d_logs = _fresh_diagnostics(run)
    n_states = int(s.stamp_ns.size)
    n_cmd = int(run.commands.log_ns.size)
    if d_stamps.size:
        answered = np.isin(s.stamp_ns, d_stamps)
        unanswered = int(n_states - np.count_nonzero(answered))
        basis = "stamps of the tracker diagnostics"
    else:
        unanswered = max(0, n_states - n_cmd)
        basis = "state count - command count"
    dt = _dt(run)
    late = missed = gaps = None
    if realtime and s.stamp_ns.size > 1:
        if dt:
            periods = np.diff(s.stamp_ns) / (dt * NS_PER_S)
            missed = int(np.maximum(np.rint(periods) - 1.0, 0.0).sum())
            gaps = int(np.count_nonzero(periods > 2.0))
        if d_stamps.size:
            next_log = {int(a): int(b) for a, b in zip(s.stamp_ns[:-1], s.log_ns[1:],
                                                       strict=True)}
            late = sum(1 for st, log in zip(d_stamps.tolist(), d_logs.tolist(), strict=True)
                       if int(st) in next_log and log > next_log[int(st)])
    elif mode == "lockstep":
        late = missed = gaps = 0  # the plant waits for every command
    lat = _latencies_ms(run, realtime)
    period = np.diff(s.stamp_ns) / 1e6 if s.stamp_ns.size > 2 else np.zeros(0)
    return {
        "mode": mode,
        "dt_s": dt,
        "states": n_states,
        "desired_velocities": int(run.desired.stamp_ns.size),
        "commands": n_cmd,
        "diagnostics": int(diag.stamp_ns.size),
        "clock_messages": run.clock_messages,
        "unanswered_states": unanswered,
        "unanswered_basis": basis,
        "late_commands": late,
        "late_basis": ("answer (diagnostics) received after the next state, both on the "
                       "recorder's clock: an estimate of the plant's late_commands"
                       if realtime else "lockstep: none by construction"),
        "missed_deadlines": missed,
        "missed_basis": ("control periods dt without a state, from stamp gaps"
                         if realtime else "lockstep: none by construction"),
        "gaps_over_2dt": gaps,
        "period_ms": ({"mean": float(period.mean()), "max": float(period.max()),
                       "p99_jitter": float(np.percentile(np.abs(period - dt * 1e3), 99))}
                      if period.size and dt else None),
        "latency_ms": ({"p50": float(np.percentile(lat, 50)),
                        "p99": float(np.percentile(lat, 99)), "max": float(lat.max())}
                       if lat.size else None),
        "latency_basis": ("diagnostics receive time - state stamp" if realtime else
                          "diagnostics receive time - state receive time"),
    }


def _last(a: np.ndarray) -> int | None:
    return int(a[-1]) if a.size else None


def events(run: RunData) -> dict[str, Any]:
    """Saturation, stale input, rejected messages and non-OK v_d statuses."""
    diag = run.diagnostics
    sat = diag.saturated
    rising = int(np.count_nonzero(sat[1:] & ~sat[:-1]) + (1 if sat.size and sat[0] else 0))
    status = run.desired.status
    tracker_rejected = _last(diag.rejected_messages)
    decode_rejected = int(sum(run.rejected_states.values()))
    return {
        "saturation_events": rising,
        "saturated_samples": int(np.count_nonzero(sat)),
        "stale_input_samples": int(np.count_nonzero(diag.stale_input)),
        "tracker_counters": {"rejected_messages": tracker_rejected,
                             "stale_events": _last(diag.stale_events),
                             "saturation_events": _last(diag.saturation_events)},
        "desired_status": {"ok": int(np.count_nonzero(status == STATUS_OK)),
                           "singular": int(np.count_nonzero(status == STATUS_SINGULAR)),
                           "invalid_state": int(np.count_nonzero(status == STATUS_INVALID_STATE))},
        "rejected_state_messages": {"by_tracker": tracker_rejected,
                                    "by_this_analysis": decode_rejected,
                                    "reasons": dict(run.rejected_states)},
        "time_jumps": run.time_jumps,
    }


def data_quality(run: RunData) -> dict[str, Any]:
    """What the bag held and what was wrong with it."""
    return {
        "topics": dict(run.counts),
        "damaged": bool(run.damage),
        "damage": [{"kind": d.kind, "offset": d.offset, "detail": d.detail,
                    "lost_messages": d.lost_messages} for d in run.damage],
        "undecodable_messages": dict(run.decode_errors),
        "parameter_problem": run.config_problem or None,
    }


def run_summary(run: RunData) -> dict[str, Any]:
    """Identity and the main parameters of the run."""
    plant = run.params.node("plant")
    stab, trk = run.stabilizer, run.tracker
    return {
        "label": run.label,
        "bag": str(run.path),
        "system": run.name,
        "goal": run.system.goal.tolist() if run.system else None,
        "initial_state": (run.states.x[0].tolist() if run.states.x.size
                          else plant.get("initial_state")),
        "stabilizer": ({"law": stab.law, "eps": stab.eps, "time_scale": stab.time_scale}
                       if stab else None),
        "tracker": ({"law": trk.law, "k": trk.gains.k, "sigma": trk.gains.sigma,
                     "beta": trk.gains.beta, "dt": trk.dt, "effort_limit": trk.effort_limit}
                    if trk else None),
        "software_version": run.params.software_version or None,
    }


def compute_metrics(run: RunData,
                    distances: Sequence[float] = DEFAULT_DISTANCES) -> dict[str, Any]:
    """Every metric of one run (JSON-ready)."""
    return {
        "run": run_summary(run),
        "data": data_quality(run),
        "convergence": convergence(run, distances),
        "effort": effort(run),
        "tracking": tracking(run),
        "adaptation": adaptation(run),
        "timing": timing(run),
        "events": events(run),
    }
