"""The per-system ROS message layout round-trips (x, v) and follows driver conventions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from nh_kinematics.errors import NhInputError
from nh_kinematics.ros_interface import (
    LAYOUTS,
    StateDecoder,
    encode_state,
    quaternion_to_yaw,
    yaw_to_quaternion,
)

from nh_kinematics import SYSTEM_NAMES, make_system

STATES = {
    "two_wheel": ([1.0, -2.0, 0.3], [0.4, -0.2]),
    "car": ([0.5, 1.5, -0.4, 0.2], [0.7, 0.1]),
    "hopping": ([0.2, -0.5, 1.7], [0.3, -0.1]),
    "space": ([0.1, 0.4, 1.2], [-0.2, 0.5]),
}


def _roundtrip(system, x, v, decoder=None):
    msg = encode_state(system, np.array(x), np.array(v))
    qx, qy, qz, qw = yaw_to_quaternion(msg.yaw)
    yaw = quaternion_to_yaw(qx, qy, qz, qw)
    decoder = decoder or StateDecoder(system)
    names = list(LAYOUTS[system.name].joint_names)
    return decoder.decode(names, msg.joint_position, msg.joint_velocity, msg.position, yaw,
                          msg.linear, msg.angular_z)


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_encode_decode_roundtrip(name: str) -> None:
    system = make_system(name)
    x, v = STATES[name]
    x2, v2 = _roundtrip(system, x, v)
    np.testing.assert_allclose(x2, x, atol=1e-14)
    np.testing.assert_allclose(v2, v, atol=1e-14)


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_joint_velocities_are_power_conjugate(name: str) -> None:
    """T . qdot = F . v for any efforts T (qdot = B^T v)."""
    system = make_system(name)
    x, v = (np.array(a) for a in STATES[name])
    msg = encode_state(system, x, v)
    T = np.array([1.3, -0.7])
    F = system.actuator_map(x) @ T
    assert math.isclose(T @ msg.joint_velocity, F @ v, rel_tol=1e-12)


def test_hopping_joints_carry_the_shape_coordinates_and_their_rates() -> None:
    """hip_joint = psi = th2 - th1 and its rate is v[0]; leg_joint = r, rate v[1];
    the odometry's angular rate is th1dot (issue #15: v is the shape rate)."""
    system = make_system("hopping")
    x, v = (np.array(a) for a in STATES["hopping"])
    msg = encode_state(system, x, v)
    xdot = system.constraint_map(x) @ v
    np.testing.assert_allclose(msg.joint_position, [x[1] - x[0], x[2]], atol=1e-15)
    np.testing.assert_allclose(msg.joint_velocity, [xdot[1] - xdot[0], xdot[2]], atol=1e-15)
    np.testing.assert_allclose(msg.joint_velocity, v, atol=1e-15)
    assert msg.angular_z == pytest.approx(xdot[0], abs=1e-15)


def test_two_wheel_base_link_points_along_travel() -> None:
    system = make_system("two_wheel")
    msg = encode_state(system, np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.0]))
    # theta = 0 moves along +y in the world: REP-103 base_link x forward -> yaw = pi/2.
    assert math.isclose(msg.yaw, math.pi / 2)
    assert msg.linear == (1.0, 0.0)


def test_decoder_unwraps_heading_across_pi() -> None:
    system = make_system("two_wheel")
    decoder = StateDecoder(system)
    ths = np.linspace(2.5, 4.0, 40)  # theta + pi/2 crosses pi on the way
    out = [_roundtrip(system, [0.0, 0.0, th], [0.0, 1.0], decoder)[0][2] for th in ths]
    np.testing.assert_allclose(out, ths, atol=1e-12)


def test_decoder_rejects_missing_joints_and_non_finite() -> None:
    system = make_system("car")
    decoder = StateDecoder(system)
    with pytest.raises(NhInputError, match="lacks joints"):
        decoder.decode(["drive_joint"], [0.0], [0.0], (0, 0), 0.0, (0, 0), 0.0)
    with pytest.raises(NhInputError, match="non-finite"):
        decoder.decode(["drive_joint", "steering_joint"], [0.0, float("nan")], [0.0, 0.0],
                       (0, 0), 0.0, (0, 0), 0.0)
    with pytest.raises(NhInputError, match="2 names but 1 positions"):
        decoder.decode(["drive_joint", "steering_joint"], [0.0], [0.0, 0.0],
                       (0, 0), 0.0, (0, 0), 0.0)


def test_decoder_accepts_reordered_joint_names() -> None:
    system = make_system("space")
    x, v = _roundtrip(system, *STATES["space"])
    decoder = StateDecoder(system)
    msg = encode_state(system, np.array(STATES["space"][0]), np.array(STATES["space"][1]))
    x2, v2 = decoder.decode(["elbow_joint", "shoulder_joint"], msg.joint_position[::-1],
                            msg.joint_velocity[::-1], msg.position, msg.yaw, msg.linear,
                            msg.angular_z)
    np.testing.assert_allclose(x2, x)
    np.testing.assert_allclose(v2, v)
