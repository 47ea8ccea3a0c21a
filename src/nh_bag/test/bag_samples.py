"""Synthetic 500 Hz simulation traffic for the bag tests and the throughput benchmark.

A car-like robot driving a smooth arc toward the origin, published the way the node graph
does: ``/clock``, ``/joint_states``, ``/odom``, ``/effort_controller/commands`` and the
custom ``nh_msgs/msg/ReducedVelocityStamped`` on ``/stabilizer/reduced_velocity``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

NH_REDUCED = "nh_msgs/msg/ReducedVelocityStamped"
TOPICS: dict[str, str] = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/odom": "nav_msgs/msg/Odometry",
    "/effort_controller/commands": "std_msgs/msg/Float64MultiArray",
    "/stabilizer/reduced_velocity": NH_REDUCED,
}
JOINTS = ["rear_left_wheel", "rear_right_wheel", "front_steer"]


def nh_msgs_dir() -> Path:
    """``nh_msgs/msg``: the installed share directory if sourced, else the source tree."""
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        candidate = Path(prefix, "share", "nh_msgs", "msg")
        if prefix and candidate.is_dir():
            return candidate
    return Path(__file__).resolve().parents[2] / "nh_msgs" / "msg"  # src/nh_msgs/msg


def nh_msgs_sources() -> dict[str, str]:
    """``pkg/msg/Type`` -> original ``.msg`` text for every nh_msgs message."""
    return {f"nh_msgs/msg/{p.stem}": p.read_text() for p in sorted(nh_msgs_dir().glob("*.msg"))}


def make_typestore() -> object:
    """The Jazzy typestore with the nh_msgs messages registered."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types: dict = {}
    for name, text in nh_msgs_sources().items():
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store


def sim_messages(
    store: object, *, rate_hz: float = 500.0, duration_s: float = 3.0, t0_ns: int = 0
) -> Iterator[tuple[str, int, object]]:
    """``(topic, log_time_ns, message)`` for every topic at every tick, in time order."""
    t = store.types  # type: ignore[attr-defined]
    Time, Header = t["builtin_interfaces/msg/Time"], t["std_msgs/msg/Header"]
    Point, Quat = t["geometry_msgs/msg/Point"], t["geometry_msgs/msg/Quaternion"]
    Pose, PoseCov = t["geometry_msgs/msg/Pose"], t["geometry_msgs/msg/PoseWithCovariance"]
    Vec, Twist = t["geometry_msgs/msg/Vector3"], t["geometry_msgs/msg/Twist"]
    TwistCov = t["geometry_msgs/msg/TwistWithCovariance"]
    Layout, Dim = t["std_msgs/msg/MultiArrayLayout"], t["std_msgs/msg/MultiArrayDimension"]
    cov = np.diag([1e-3, 1e-3, 1e-6, 1e-6, 1e-6, 1e-2]).ravel()
    period_ns = round(1e9 / rate_hz)
    x, y, th, wheel = 1.5, -0.8, 0.6, 0.0
    for k in range(round(duration_s * rate_hz)):
        stamp_ns = t0_ns + k * period_ns
        stamp = Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)
        rho = math.sqrt(x * x + y * y + th * th)
        v, w = -0.8 * (x * math.cos(th) + y * math.sin(th)), -1.2 * th
        dt = 1.0 / rate_hz
        x, y, th = x + v * math.cos(th) * dt, y + v * math.sin(th) * dt, th + w * dt
        wheel += v / 0.05 * dt
        header = Header(stamp=stamp, frame_id="odom")
        yield "/clock", stamp_ns, t["rosgraph_msgs/msg/Clock"](clock=stamp)
        yield "/joint_states", stamp_ns, t["sensor_msgs/msg/JointState"](
            header=Header(stamp=stamp, frame_id=""),
            name=list(JOINTS),
            position=np.array([wheel, wheel * 1.01, 0.3 * math.sin(k * dt)]),
            velocity=np.array([v / 0.05, v / 0.05 * 1.01, 0.3 * math.cos(k * dt)]),
            effort=np.array([0.1 * v, 0.1 * v, 0.01 * w]),
        )
        yield "/odom", stamp_ns, t["nav_msgs/msg/Odometry"](
            header=header,
            child_frame_id="base_link",
            pose=PoseCov(
                pose=Pose(position=Point(x=x, y=y, z=0.0),
                          orientation=Quat(x=0.0, y=0.0, z=math.sin(th / 2), w=math.cos(th / 2))),
                covariance=cov,
            ),
            twist=TwistCov(twist=Twist(linear=Vec(x=v, y=0.0, z=0.0),
                                       angular=Vec(x=0.0, y=0.0, z=w)), covariance=cov),
        )
        yield "/effort_controller/commands", stamp_ns, t["std_msgs/msg/Float64MultiArray"](
            layout=Layout(dim=[Dim(label="joints", size=2, stride=2)], data_offset=0),
            data=np.array([0.1 * v + 0.01 * w, 0.1 * v - 0.01 * w]),
        )
        yield "/stabilizer/reduced_velocity", stamp_ns, t[NH_REDUCED](
            header=header,
            system="car",
            law="rho_exponential",
            status=0,
            v_d=np.array([v, w]),
            vdot_d=np.array([-0.8 * v, -1.2 * w]),
            rho=rho,
            inside_eps_ball=rho < 0.05,
            z=np.array([x, y, th, math.tan(th)]),
        )
