"""One recorded run as numpy time series, read from a bag (intact or damaged).

:func:`load_run` walks the bag once in log-time order.  States are decoded
exactly as the controller nodes decode them (``nh_kinematics.ros_messages.
StateInput``: validation, stamp pairing of ``/joint_states`` with ``/odom``,
heading unwrapping, time-jump detection); ``/desired_velocity``,
``/effort_controller/commands`` and ``/adaptive_tracker/diagnostics`` become
arrays.  Whatever the bag's damage, everything recovered is kept; the damage
list (``BagDamage``), messages that would not decode and states the decoder
rejected are carried along for the report.

Times: ``stamp_ns`` are header stamps (simulated time in lockstep, ROS time in
realtime), ``log_ns`` the recorder's receive times.  ``RunData.t0_ns`` is the
first state's stamp, the stabilizer's time origin.
"""

from __future__ import annotations

import os
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from nh_bag.layout import bag_label
from nh_bag.reader import BagDamage, open_bag
from nh_kinematic_stabilizer.sampled import (  # noqa: F401 - re-exported for the analysis
    STATUS_INVALID_STATE,
    STATUS_OK,
    STATUS_SINGULAR,
)
from nh_kinematics.errors import NhInputError
from nh_kinematics.graph_topics import detect_namespace
from nh_kinematics.ros_interface import LAYOUTS
from nh_kinematics.ros_messages import NS_PER_S, StateInput, stamp_ns

from nh_kinematics import SYSTEM_NAMES, KinematicSystem

from .node_config import ConfigError, StabilizerConfig, TrackerConfig, stabilizer_config
from .node_config import tracker_config as make_tracker_config
from .run_params import RunParameters
from .timeline import message_stamp, publication_order, topic_ranks

STATE_TOPICS = ("/joint_states", "/odom")
DESIRED_TOPIC = "/desired_velocity"
COMMAND_TOPIC = "/effort_controller/commands"
DIAGNOSTICS_TOPIC = "/adaptive_tracker/diagnostics"
CLOCK_TOPIC = "/clock"


def _array(rows: list, width: int, dtype: Any = float) -> np.ndarray:
    if not rows:
        return np.zeros((0, width) if width else (0,), dtype=dtype)
    return np.asarray(rows, dtype=dtype)


def _row(values: Any, width: int) -> list[float]:
    """A float row of ``width`` (NaN-padded/cut if the message had another length)."""
    out = [float("nan")] * width
    vals = list(np.asarray(values, dtype=float).ravel()) if values is not None else []
    out[: min(width, len(vals))] = vals[:width]
    return out


@dataclass
class StateSeries:
    """Decoded states (one per complete joint_states + odom pair)."""

    stamp_ns: np.ndarray  # int64 [N]
    log_ns: np.ndarray  # int64 [N], receive time of the message that completed the pair
    x: np.ndarray  # [N, n]
    v: np.ndarray  # [N, r]
    restart: np.ndarray  # bool [N]: a stamp jump came before it (controllers restarted)


@dataclass
class DesiredSeries:
    """``/desired_velocity`` as recorded (rho = -1 and z = NaN on non-OK status)."""

    stamp_ns: np.ndarray
    log_ns: np.ndarray
    v_d: np.ndarray  # [N, r]
    vdot_d: np.ndarray  # [N, r]
    rho: np.ndarray  # [N]
    inside: np.ndarray  # bool [N]
    status: np.ndarray  # uint8 [N]
    z: np.ndarray  # [N, chained_dim]


@dataclass
class CommandSeries:
    """``/effort_controller/commands`` (no stamp: receive times only)."""

    log_ns: np.ndarray
    effort: np.ndarray  # [N, p]; NaN where a command had the wrong length
    malformed: int = 0


@dataclass
class DiagnosticsSeries:
    """``/adaptive_tracker/diagnostics``."""

    stamp_ns: np.ndarray
    log_ns: np.ndarray
    tracking_error: np.ndarray  # [N, r]
    force: np.ndarray  # [N, r]
    effort: np.ndarray  # [N, p]
    norms: np.ndarray  # [N, 3]: |f|, |A|_F, |B|_F
    saturated: np.ndarray  # bool [N]
    stale_input: np.ndarray  # bool [N]
    rejected_messages: np.ndarray  # uint32 [N] running counters
    stale_events: np.ndarray
    saturation_events: np.ndarray


@dataclass
class RunData:
    """Everything :func:`load_run` recovered from one bag."""

    path: Path
    label: str
    system: KinematicSystem | None
    params: RunParameters
    stabilizer: StabilizerConfig | None
    tracker: TrackerConfig | None
    states: StateSeries
    desired: DesiredSeries
    commands: CommandSeries
    diagnostics: DiagnosticsSeries
    counts: dict[str, int]
    clock_messages: int
    damage: list[BagDamage]
    decode_errors: Counter[str] = field(default_factory=Counter)
    rejected_states: Counter[str] = field(default_factory=Counter)
    time_jumps: int = 0
    config_problem: str = ""

    @property
    def t0_ns(self) -> int | None:
        """Time origin: the first state's stamp (else the first v_d / diagnostics stamp)."""
        for stamps in (self.states.stamp_ns, self.desired.stamp_ns, self.diagnostics.stamp_ns):
            if stamps.size:
                return int(stamps[0])
        return None

    @property
    def log0_ns(self) -> int | None:
        """Log-time origin: the receive time of the first state (or first message)."""
        for logs in (self.states.log_ns, self.desired.log_ns, self.commands.log_ns):
            if logs.size:
                return int(logs[0])
        return None

    def t(self, stamps: np.ndarray) -> np.ndarray:
        """Seconds since the time origin for header stamps."""
        t0 = self.t0_ns
        return (stamps - (t0 or 0)).astype(float) / NS_PER_S

    def t_log(self, logs: np.ndarray) -> np.ndarray:
        """Seconds since the log-time origin for receive times."""
        t0 = self.log0_ns
        return (logs - (t0 or 0)).astype(float) / NS_PER_S

    @property
    def name(self) -> str:
        return self.system.name if self.system is not None else "unknown"


def _guess_system(bag: Any) -> str | None:
    """The system from message contents, when the run record is missing."""
    for topic, _, _, msg in bag.decoded([DESIRED_TOPIC, "/joint_states"]):
        if topic == DESIRED_TOPIC and getattr(msg, "system", "") in SYSTEM_NAMES:
            return str(msg.system)
        if topic == "/joint_states":
            names = set(msg.name)
            for name, lay in LAYOUTS.items():
                if set(lay.joint_names) <= names:
                    return name
    return None


def _configs(params: RunParameters) -> tuple[StabilizerConfig | None, TrackerConfig | None, str]:
    problems = []
    stab = trk = None
    try:
        stab = stabilizer_config(params.node("kinematic_stabilizer"))
    except ConfigError as exc:
        problems.append(f"kinematic_stabilizer: {exc}")
    try:
        trk = make_tracker_config(params.node("adaptive_tracker"))
    except ConfigError as exc:
        problems.append(f"adaptive_tracker: {exc}")
    return stab, trk, "; ".join(problems)


def unique_labels(paths: list[Path]) -> list[str]:
    """Short distinct names for bags: the run's (or bag directory's) name, or the file's
    stem, prefixed by parent dirs where needed."""
    labels = [bag_label(p) for p in paths]
    for depth in (1, 2, 3):
        if len(set(labels)) == len(labels):
            break
        counts = Counter(labels)
        labels = ["_".join([*p.resolve().parent.parts[-depth:], p.stem])
                  if counts[lab] > 1 else lab for p, lab in zip(paths, labels, strict=True)]
    if len(set(labels)) != len(labels):
        labels = [f"{lab}_{i}" for i, lab in enumerate(labels)]
    return labels


class _Collector:
    """Accumulates the rows of one bag walk."""

    def __init__(self, system: KinematicSystem, time_jump_s: float) -> None:
        self.system = system
        self.p = len(LAYOUTS[system.name].effort_joints)
        self.input = StateInput(system, time_jump_s=time_jump_s)
        self.states: dict[str, list] = {k: [] for k in ("stamp", "log", "x", "v", "restart")}
        self.desired: dict[str, list] = {k: [] for k in
                                         ("stamp", "log", "v_d", "vdot_d", "rho", "inside",
                                          "status", "z")}
        self.cmd_log: list[int] = []
        self.cmd: list[list[float]] = []
        self.malformed = 0
        self.diag: dict[str, list] = {k: [] for k in
                                      ("stamp", "log", "e", "F", "T", "norms", "sat", "stale",
                                       "rej", "stale_ev", "sat_ev")}
        self.pending_restart = False
        self._state_msgs: list[tuple[str, int, Any]] = []
        self._first_log: dict[int, int] = {}

    def state_message(self, topic: str, log: int, msg: Any) -> None:
        """Buffer a state message; :meth:`decode_states` feeds them in publication order."""
        self._state_msgs.append((topic, log, msg))

    def decode_states(self) -> None:
        """Run the buffered state messages through StateInput, ordered by stamp."""
        msgs, self._state_msgs = self._state_msgs, []
        stamps = []
        for _, _, msg in msgs:
            try:
                stamps.append(message_stamp(msg))
            except (AttributeError, TypeError, ValueError):
                stamps.append(None)
        jump = self.input.time_jump_ns
        for i in publication_order(stamps, topic_ranks([m[0] for m in msgs]), jump):
            self._decode_state(*msgs[i])

    def _decode_state(self, topic: str, log: int, msg: Any) -> None:
        add = self.input.add_joint_state if topic == "/joint_states" else self.input.add_odometry
        try:
            state = add(msg)
        except NhInputError:
            return  # StateInput counted the reason
        except (AttributeError, TypeError, ValueError):
            self.input.rejected["malformed"] += 1
            return
        if self.input.jumped:
            self.input.jumped = False
            self.pending_restart = True
            self._first_log.clear()
        if state is None:
            try:
                self._first_log.setdefault(stamp_ns(msg.header.stamp), log)
            except (AttributeError, TypeError):
                pass
            return
        s = self.states
        s["stamp"].append(state.stamp_ns)
        s["log"].append(max(log, self._first_log.pop(state.stamp_ns, log)))
        s["x"].append(state.x)
        s["v"].append(state.v)
        s["restart"].append(self.pending_restart)
        self.pending_restart = False

    def desired_message(self, log: int, msg: Any) -> None:
        r, d = self.system.r, self.system.chained_dim
        des = self.desired
        des["stamp"].append(stamp_ns(msg.header.stamp))
        des["log"].append(log)
        des["v_d"].append(_row(msg.v_d, r))
        des["vdot_d"].append(_row(msg.vdot_d, r))
        des["rho"].append(float(msg.rho))
        des["inside"].append(bool(msg.inside_eps_ball))
        des["status"].append(int(msg.status))
        des["z"].append(_row(msg.z, d))

    def command_message(self, log: int, msg: Any) -> None:
        data = np.asarray(msg.data, dtype=float)
        if data.shape != (self.p,):
            self.malformed += 1
        self.cmd_log.append(log)
        self.cmd.append(_row(data, self.p))

    def diagnostics_message(self, log: int, msg: Any) -> None:
        r, g = self.system.r, self.diag
        g["stamp"].append(stamp_ns(msg.header.stamp))
        g["log"].append(log)
        g["e"].append(_row(msg.tracking_error, r))
        g["F"].append(_row(msg.reduced_force, r))
        g["T"].append(_row(msg.effort, self.p))
        g["norms"].append([float(msg.f_norm), float(msg.a_norm), float(msg.b_norm)])
        g["sat"].append(bool(msg.saturated))
        g["stale"].append(bool(msg.stale_input))
        g["rej"].append(int(msg.rejected_messages))
        g["stale_ev"].append(int(msg.stale_events))
        g["sat_ev"].append(int(msg.saturation_events))

    def series(self) -> tuple[StateSeries, DesiredSeries, CommandSeries, DiagnosticsSeries]:
        n, r, d, p = self.system.n, self.system.r, self.system.chained_dim, self.p
        s, des, g = self.states, self.desired, self.diag
        i64 = np.int64
        states = StateSeries(_array(s["stamp"], 0, i64), _array(s["log"], 0, i64),
                             _array(s["x"], n), _array(s["v"], r), _array(s["restart"], 0, bool))
        desired = DesiredSeries(_array(des["stamp"], 0, i64), _array(des["log"], 0, i64),
                                _array(des["v_d"], r), _array(des["vdot_d"], r),
                                _array(des["rho"], 0), _array(des["inside"], 0, bool),
                                _array(des["status"], 0, np.uint8), _array(des["z"], d))
        commands = CommandSeries(_array(self.cmd_log, 0, i64), _array(self.cmd, p),
                                 self.malformed)
        diagnostics = DiagnosticsSeries(
            _array(g["stamp"], 0, i64), _array(g["log"], 0, i64), _array(g["e"], r),
            _array(g["F"], r), _array(g["T"], p), _array(g["norms"], 3),
            _array(g["sat"], 0, bool), _array(g["stale"], 0, bool),
            _array(g["rej"], 0, i64), _array(g["stale_ev"], 0, i64),
            _array(g["sat_ev"], 0, i64))
        return states, desired, commands, diagnostics


def _empty_series() -> tuple[StateSeries, DesiredSeries, CommandSeries, DiagnosticsSeries]:
    e0 = np.zeros(0, dtype=np.int64)
    f2 = np.zeros((0, 0))
    b0 = np.zeros(0, dtype=bool)
    return (StateSeries(e0, e0, f2, f2, b0),
            DesiredSeries(e0, e0, f2, f2, np.zeros(0), b0, np.zeros(0, np.uint8), f2),
            CommandSeries(e0, f2),
            DiagnosticsSeries(e0, e0, f2, f2, f2, np.zeros((0, 3)), b0, b0, e0, e0, e0))


def load_run(path: str | os.PathLike[str], label: str | None = None,
             params: RunParameters | None = None) -> RunData:
    """Read one bag.  Raises ``BagError`` only if the file is not MCAP at all.

    ``params`` replaces the parameters stored in the bag (e.g. with overrides).
    """
    path = Path(path)
    with open_bag(path) as bag:
        # A namespaced robot's bag is read under the graph's own names (/robot1/odom as /odom).
        bag.strip_topic_prefix(detect_namespace({ch.topic for ch in bag.channels.values()}))
        if params is None:
            params = RunParameters.from_metadata(bag.metadata())
        name = params.system if params.system in SYSTEM_NAMES else _guess_system(bag)
        counts = bag.counts()
        damage = list(bag.damage)
        decode_errors: Counter[str] = Counter()
        if name is None:
            states, desired, commands, diagnostics = _empty_series()
            return RunData(path, label or bag_label(path), None, params, None, None, states,
                           desired, commands, diagnostics, counts, counts.get(CLOCK_TOPIC, 0),
                           damage, decode_errors,
                           config_problem="system unknown (no run record and "
                           "no recognisable state message)")
        if params.system != name:
            params = params.with_overrides([("system", name)])
        stab, trk, problem = _configs(params)
        if stab is not None:
            system, time_jump = stab.system, stab.time_jump
        else:  # a run record the nodes would refuse: decode with paper kinematics
            from nh_kinematics import make_system

            system, time_jump = make_system(name), 1.0
        col = _Collector(system, time_jump)
        wanted = (*STATE_TOPICS, DESIRED_TOPIC, COMMAND_TOPIC, DIAGNOSTICS_TOPIC)
        for msg in bag.messages(wanted):
            try:
                decoded = bag.deserialize(msg.data, msg.type_name)
            except Exception:  # noqa: BLE001 - a damaged payload is reported, not fatal
                decode_errors[msg.topic] += 1
                continue
            try:
                if msg.topic in STATE_TOPICS:
                    col.state_message(msg.topic, msg.log_time_ns, decoded)
                elif msg.topic == DESIRED_TOPIC:
                    col.desired_message(msg.log_time_ns, decoded)
                elif msg.topic == COMMAND_TOPIC:
                    col.command_message(msg.log_time_ns, decoded)
                else:
                    col.diagnostics_message(msg.log_time_ns, decoded)
            except (AttributeError, TypeError, ValueError):
                decode_errors[msg.topic] += 1
        col.decode_states()
        states, desired, commands, diagnostics = col.series()
        return RunData(path, label or bag_label(path), system, params, stab, trk, states, desired,
                       commands, diagnostics, counts, counts.get(CLOCK_TOPIC, 0), damage,
                       decode_errors, Counter(col.input.rejected), col.input.time_jumps,
                       problem)
