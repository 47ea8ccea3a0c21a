"""Which configuration coordinates travel in which ROS message, per system.

A real robot publishes two things the controllers need (and the simulator
publishes the same, so hardware can replace it):

- ``sensor_msgs/JointState`` on ``/joint_states`` (ros2_control's
  joint_state_broadcaster): one entry per joint, position / velocity / effort;
- ``nav_msgs/Odometry`` on ``/odom`` (``odom`` -> ``base_link``): the base
  pose and its body-frame twist, from wheel odometry, mocap or an IMU.

Efforts go the other way as ``std_msgs/Float64MultiArray`` on
``/effort_controller/commands`` (JointGroupEffortController), one entry per
actuated joint in ``effort_joints`` order, which is the order of the paper's
actuator vector T.

Actuated joint velocities are the power conjugates of the efforts:
``T . qdot = F . v = (B T) . v``, hence ``qdot = B(x)^T v`` for every system.

| system | odom pose / twist | joints (position, velocity) | efforts (T order) |
|---|---|---|---|
| two_wheel | x, y, yaw = theta + pi/2 (base_link x axis along the direction of travel); twist.linear.x = u, angular.z = omega | right_wheel_joint, left_wheel_joint (wheel angles; qdot = B^T v) | right (T1), left (T2) |
| car | rear-axle x, y, yaw = theta; linear.x = u, angular.z = thetadot | drive_joint (conjugate of T1: qdot = u (1 + sin^2 phi)), steering_joint (phi, phidot) | drive (T1), steering (T2) |
| hopping | pinned body: position 0, yaw = th1, angular.z = th1dot | hip_joint (psi = th2 - th1, relative; velocity psidot = v1), leg_joint (r, prismatic; rdot = v2) | hip torque tau, leg force f |
| space | pinned vehicle: position 0, yaw = phi, angular.z = phidot | shoulder_joint (th1), elbow_joint (th2), both relative | shoulder, elbow torques |

This module is pure numpy (no message classes): the nodes copy these arrays
into and out of messages.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .base import KinematicSystem, wrap_angle
from .errors import NhInputError


@dataclass(frozen=True)
class RosLayout:
    """Names and frames a system's driver uses."""

    joint_names: tuple[str, ...]
    effort_joints: tuple[str, ...]
    odom_frame: str = "odom"
    base_frame: str = "base_link"


LAYOUTS: dict[str, RosLayout] = {
    "two_wheel": RosLayout(
        ("right_wheel_joint", "left_wheel_joint"), ("right_wheel_joint", "left_wheel_joint")
    ),
    "car": RosLayout(("drive_joint", "steering_joint"), ("drive_joint", "steering_joint")),
    "hopping": RosLayout(("hip_joint", "leg_joint"), ("hip_joint", "leg_joint")),
    "space": RosLayout(("shoulder_joint", "elbow_joint"), ("shoulder_joint", "elbow_joint")),
}

# Joints whose position is integrated from their velocity (not part of x).
_INTEGRATED_JOINTS = {"two_wheel": (0, 1), "car": (0,), "hopping": (), "space": ()}
#: the coordinate of x whose rate is the body's yaw rate (the odometry's angular z)
_YAW_RATE = {"two_wheel": 2, "car": 2, "hopping": 0, "space": 0}


@dataclass
class RosState:
    """What the driver publishes at one instant (unbatched)."""

    joint_position: np.ndarray
    joint_velocity: np.ndarray
    position: tuple[float, float]  # base x, y in odom
    yaw: float
    linear: tuple[float, float]  # body-frame twist linear x, y
    angular_z: float


def layout(system: KinematicSystem) -> RosLayout:
    """The ROS layout of a kinematic system."""
    return LAYOUTS[system.name]


def yaw_to_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation about z."""
    return (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))


def quaternion_to_yaw(qx: float, qy: float, qz: float, qw: float) -> float:
    """Yaw of a quaternion (any tilt is ignored; planar systems)."""
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def encode_state(
    system: KinematicSystem,
    x: np.ndarray,
    v: np.ndarray,
    integrated_positions: np.ndarray | None = None,
    joint_rates: np.ndarray | None = None,
) -> RosState:
    """Driver view of (x, v). ``integrated_positions`` are wheel angles kept by the plant;
    ``joint_rates`` its ``B(x)^T v`` if it has them already (else computed here)."""
    name = system.name
    if name not in _YAW_RATE:
        raise NhInputError(f"no ROS layout for system {name!r}")
    qdot = system.joint_rates(x, v) if joint_rates is None else joint_rates
    xs = np.asarray(x, dtype=float).tolist()
    vs = np.asarray(v, dtype=float).tolist()
    q = np.zeros(2)
    if name == "two_wheel":  # v = (forward speed, yaw rate)
        return RosState(
            _with_integrated(q, integrated_positions, name), qdot,
            (xs[0], xs[1]), float(wrap_angle(xs[2] + 0.5 * math.pi)), (vs[0], 0.0), vs[1],
        )
    # the body's yaw rate: a component of xdot = R(x) v
    yaw_rate = float(system.configuration_rate(x, v)[_YAW_RATE[name]])
    if name == "car":
        q[1] = xs[3]
        return RosState(
            _with_integrated(q, integrated_positions, name), qdot,
            (xs[0], xs[1]), float(wrap_angle(xs[2])), (vs[0], 0.0), yaw_rate,
        )
    if name == "hopping":
        q[:] = (xs[1] - xs[0], xs[2])
        return RosState(q, qdot, (0.0, 0.0), float(wrap_angle(xs[0])), (0.0, 0.0), yaw_rate)
    q[:] = (xs[1], xs[2])  # space
    return RosState(q, qdot, (0.0, 0.0), float(wrap_angle(xs[0])), (0.0, 0.0), yaw_rate)


def _with_integrated(q: np.ndarray, integrated: np.ndarray | None, name: str) -> np.ndarray:
    """Joint positions that are not configuration coordinates (wheel angles), from
    ``integrated`` (the plant's running integral of every joint velocity)."""
    if integrated is not None:
        for i in _INTEGRATED_JOINTS[name]:
            q[i] = integrated[i]
    return q


class StateDecoder:
    """Controller view: (x, v) from a JointState + Odometry pair.

    Keeps the last yaw so that absolute angles stay continuous across the
    +-pi wrap of the quaternion (the plant integrates them unwrapped), which
    keeps node runs equal to in-process runs.
    """

    def __init__(self, system: KinematicSystem) -> None:
        self.system = system
        self.layout = layout(system)
        self._index: tuple[int, ...] | None = None
        self._index_key: tuple[str, ...] | None = None
        self._last_angle: float | None = None

    def reset(self) -> None:
        """Forget the unwrapping history (after a time jump)."""
        self._last_angle = None

    def joint_indices(self, names: list[str] | tuple[str, ...]) -> tuple[int, ...]:
        """Indices of the layout's joints in a message's name list (cached)."""
        key = tuple(names)
        if key != self._index_key:
            try:
                self._index = tuple(key.index(j) for j in self.layout.joint_names)
            except ValueError:
                missing = [j for j in self.layout.joint_names if j not in key]
                raise NhInputError(
                    f"{self.system.name}: joint_states lacks joints {missing} (got {list(key)})"
                ) from None
            self._index_key = key
        return self._index  # type: ignore[return-value]

    def _unwrap(self, angle: float) -> float:
        if self._last_angle is None:
            angle = float(wrap_angle(angle))  # first sample: the representative in (-pi, pi]
        else:
            angle = self._last_angle + float(wrap_angle(angle - self._last_angle))
        self._last_angle = angle
        return angle

    def decode(
        self,
        joint_names: list[str] | tuple[str, ...],
        joint_position: np.ndarray,
        joint_velocity: np.ndarray,
        position: tuple[float, float],
        yaw: float,
        linear: tuple[float, float],
        angular_z: float,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(x, v) of the system; raises NhInputError on missing joints or non-finite data."""
        idx = self.joint_indices(joint_names)
        if len(joint_position) != len(joint_names) or len(joint_velocity) != len(joint_names):
            raise NhInputError(
                f"{self.system.name}: joint_states has {len(joint_names)} names but "
                f"{len(joint_position)} positions and {len(joint_velocity)} velocities"
            )
        # Plain floats: these are two or three numbers, numpy would cost more than the math.
        q = [float(joint_position[i]) for i in idx]
        qd = [float(joint_velocity[i]) for i in idx]
        values = (*q, *qd, *position, *linear, yaw, angular_z)
        if not all(map(math.isfinite, values)):
            raise NhInputError(f"{self.system.name}: state messages contain non-finite values")
        name = self.system.name
        if name == "two_wheel":
            th = self._unwrap(yaw - 0.5 * math.pi)
            return np.array([position[0], position[1], th]), np.array([linear[0], angular_z])
        if name == "car":
            th = self._unwrap(yaw)
            return np.array([position[0], position[1], th, q[1]]), np.array([linear[0], qd[1]])
        if name == "hopping":
            th1 = self._unwrap(yaw)
            # v = (psidot, rdot): the joints' own rates (B = I)
            return np.array([th1, th1 + q[0], q[1]]), np.array(qd)
        if name == "space":
            phi = self._unwrap(yaw)
            return np.array([phi, q[0], q[1]]), np.array(qd)
        raise NhInputError(f"no ROS layout for system {name!r}")
