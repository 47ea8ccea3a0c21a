"""Bags with known contents, written like the recorder writes them (BagWriter + CDR).

State messages are built by the project's own encoders (``encode_state`` and the
``fill_joint_state`` / ``fill_odometry`` helpers the plant uses), so the analysis
decodes them exactly as the nodes would.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from bag_samples import make_typestore, nh_msgs_sources
from nh_bag.writer import BagWriter
from nh_kinematic_stabilizer.stabilizer import KinematicStabilizer
from nh_kinematics.ros_interface import encode_state
from nh_kinematics.ros_messages import fill_joint_state, fill_odometry, set_stamp

from nh_kinematics import make_system

TOPICS = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/odom": "nav_msgs/msg/Odometry",
    "/desired_velocity": "nh_msgs/msg/ReducedVelocityStamped",
    "/effort_controller/commands": "std_msgs/msg/Float64MultiArray",
    "/adaptive_tracker/diagnostics": "nh_msgs/msg/TrackerDiagnostics",
}
T0_LOG_NS = 1_800_000_000 * 10**9  # receive times: an epoch-like wall clock
_STORE: list[object] = []


def store() -> object:
    """One Jazzy + nh_msgs typestore per process."""
    if not _STORE:
        _STORE.append(make_typestore())
    return _STORE[0]


@dataclass
class Sample:
    """Everything one control period records; None = that message is not recorded."""

    stamp_ns: int
    x: np.ndarray
    v: np.ndarray
    v_d: np.ndarray | None = None
    vdot_d: np.ndarray | None = None
    rho: float = 0.0
    z: np.ndarray | None = None
    status: int = 0
    effort: np.ndarray | None = None
    force: np.ndarray | None = None
    norms: tuple[float, float, float] = (0.0, 0.0, 0.0)
    saturated: bool = False
    counters: tuple[int, int, int] = (0, 0, 0)  # rejected, stale events, saturation events
    extra: dict = field(default_factory=dict)


def _t(ns: int) -> object:
    Time = store().types["builtin_interfaces/msg/Time"]  # type: ignore[attr-defined]
    msg = Time(sec=0, nanosec=0)
    set_stamp(msg, ns)
    return msg


def _header(ns: int, frame: str) -> object:
    return store().types["std_msgs/msg/Header"](stamp=_t(ns), frame_id=frame)  # type: ignore


def state_messages(system: object, s: Sample) -> tuple[object, object]:
    """(JointState, Odometry) of one state, filled by the plant's helpers."""
    t = store().types  # type: ignore[attr-defined]
    vec = t["geometry_msgs/msg/Vector3"]
    js = t["sensor_msgs/msg/JointState"](header=_header(s.stamp_ns, ""), name=[],
                                         position=np.zeros(0), velocity=np.zeros(0),
                                         effort=np.zeros(0))
    odom = t["nav_msgs/msg/Odometry"](
        header=_header(s.stamp_ns, ""), child_frame_id="",
        pose=t["geometry_msgs/msg/PoseWithCovariance"](
            pose=t["geometry_msgs/msg/Pose"](
                position=t["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0),
                orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)),
            covariance=np.zeros(36)),
        twist=t["geometry_msgs/msg/TwistWithCovariance"](
            twist=t["geometry_msgs/msg/Twist"](linear=vec(x=0.0, y=0.0, z=0.0),
                                               angular=vec(x=0.0, y=0.0, z=0.0)),
            covariance=np.zeros(36)))
    state = encode_state(system, s.x, s.v)  # type: ignore[arg-type]
    effort = s.effort if s.effort is not None else np.zeros(system.p)  # type: ignore[attr-defined]
    fill_joint_state(js, system, state, effort)  # type: ignore[arg-type]
    fill_odometry(odom, system, state)  # type: ignore[arg-type]
    for name in ("position", "velocity", "effort"):
        setattr(js, name, np.asarray(getattr(js, name), dtype=float))
    return js, odom


def sample_messages(system: object, s: Sample) -> Iterator[tuple[str, object]]:
    """(topic, message) in the order the graph publishes them."""
    t = store().types  # type: ignore[attr-defined]
    yield "/clock", t["rosgraph_msgs/msg/Clock"](clock=_t(s.stamp_ns))
    js, odom = state_messages(system, s)
    yield "/joint_states", js
    yield "/odom", odom
    if s.v_d is not None:
        r = len(s.v_d)
        yield "/desired_velocity", t["nh_msgs/msg/ReducedVelocityStamped"](
            header=_header(s.stamp_ns, "base_link"), system=system.name,  # type: ignore
            law="rho_exponential", status=s.status, v_d=np.asarray(s.v_d, float),
            vdot_d=np.asarray(s.vdot_d if s.vdot_d is not None else np.zeros(r), float),
            rho=float(s.rho), inside_eps_ball=bool(0 <= s.rho <= 1e-3),
            z=np.asarray(s.z if s.z is not None else [], float))
    if s.effort is not None:
        layout_ = t["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
        yield "/effort_controller/commands", t["std_msgs/msg/Float64MultiArray"](
            layout=layout_, data=np.asarray(s.effort, float))
        e = (np.asarray(s.v_d, float) - s.v) if s.v_d is not None else np.zeros(len(s.v))
        yield "/adaptive_tracker/diagnostics", t["nh_msgs/msg/TrackerDiagnostics"](
            header=_header(s.stamp_ns, ""), law="adaptive", tracking_error=e,
            reduced_force=np.asarray(s.force if s.force is not None else np.zeros(len(s.v))),
            effort=np.asarray(s.effort, float), f_norm=float(s.norms[0]),
            a_norm=float(s.norms[1]), b_norm=float(s.norms[2]), saturated=bool(s.saturated),
            stale_input=False, rejected_messages=s.counters[0], stale_events=s.counters[1],
            saturation_events=s.counters[2])


def write_bag(path: Path, system_name: str, samples: list[Sample], metadata: dict,
              chunk_size: int = 64 * 1024,
              log_offset: Callable[[str, Sample], int] = lambda topic, s: 0,
              t0_log_ns: int = T0_LOG_NS) -> Path:
    """Write the samples; receive time = t0_log_ns + stamp + 1 ms + log_offset(topic, s)."""
    system = make_system(system_name)
    st = store()
    with BagWriter(path, metadata=metadata, chunk_size=chunk_size) as writer:
        for topic, type_name in TOPICS.items():
            writer.add_topic_from_typestore(topic, type_name, st, sources=nh_msgs_sources())
        for s in samples:
            for topic, msg in sample_messages(system, s):
                log = t0_log_ns + s.stamp_ns + 1_000_000 + log_offset(topic, s)
                writer.write(topic, st.serialize_cdr(msg, TOPICS[topic]), log)  # type: ignore
    return path


def run_metadata(system: str, dt: float, mode: str = "lockstep", **tracker: object) -> dict:
    """An ``nh_run`` record shaped like the graph runner's."""
    return {"system": system, "parameters": {
        "/**": {"ros__parameters": {"system": system}},
        "plant": {"ros__parameters": {"mode": mode, "dt": dt}},
        "kinematic_stabilizer": {"ros__parameters": {"eps": 0.001}},
        "adaptive_tracker": {"ros__parameters": {"effort_limit": 1000.0, "dt": dt, **tracker}},
    }, "overrides": [f"system:={system}"]}


INITIAL = {"two_wheel": [1.0, 1.0, 0.5], "car": [1.0, 0.5, 0.3, 0.0],
           "hopping": [0.5, -0.5, 1.5], "space": [0.3, 0.4, 1.0471975511965976]}


def kinematic_run(system_name: str, steps: int = 300, dt: float = 0.02) -> list[Sample]:
    """States of x' = R(x) v_d under the real stabilizer (Euler), with its v_d and z."""
    system = make_system(system_name)
    stab = KinematicStabilizer(system)
    x = np.array(INITIAL[system_name], dtype=float)
    v = np.zeros(system.r)
    out = []
    for k in range(steps):
        res = stab.compute(k * dt, x, v)
        effort = 5.0 * np.tanh(res.v_d[: system.p])
        out.append(Sample(round(k * dt * 1e9), x.copy(), v.copy(), res.v_d, res.vdot_d,
                          float(res.rho), np.asarray(res.z), effort=effort,
                          norms=(0.1 * k * dt, 0.2, 0.3)))
        v = res.v_d
        x = x + dt * (system.constraint_map(x) @ v)
    return out
