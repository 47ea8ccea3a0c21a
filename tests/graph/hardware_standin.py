"""A stand-in for a ros2_control two-wheel robot (a separate process, not nh_plant).

It knows nothing of the project's plant package: its own few lines of
physics (a differential-drive base with mass and inertia, driven by wheel
torques), published exactly like a joint_state_broadcaster, an odometry
source and a JointGroupEffortController would: /joint_states, /odom
(odom -> base_link, base_link x along the direction of travel), effort
commands on /effort_controller/commands. Wall-clock stamps, no /clock.

Usage: python hardware_standin.py SECONDS X Y THETA
"""

from __future__ import annotations

import math
import sys
import time

from nh_dds_runtime.seam import Node, QoSProfile, import_message, rclpy

JointState = import_message("sensor_msgs/msg/JointState")
Odometry = import_message("nav_msgs/msg/Odometry")
Float64MultiArray = import_message("std_msgs/msg/Float64MultiArray")

MASS, INERTIA, DT = 12.0, 8.0, 0.002  # deliberately not the simulator's values


def main() -> None:
    seconds, x, y, th = (float(a) for a in sys.argv[1:5])
    rclpy.init(args=[])
    node = Node("robot_driver")
    qos = QoSProfile(depth=100)
    js_pub = node.create_publisher(JointState, "/joint_states", qos)
    odom_pub = node.create_publisher(Odometry, "/odom", qos)
    torque = [0.0, 0.0]
    received = [0]

    def on_command(msg) -> None:
        if len(msg.data) == 2 and all(math.isfinite(a) for a in msg.data):
            torque[:] = list(msg.data)
            received[0] += 1

    node.create_subscription(Float64MultiArray, "/effort_controller/commands", on_command, qos)
    u = omega = 0.0
    wheels = [0.0, 0.0]
    while js_pub.get_subscription_count() < 2 and rclpy.ok():
        rclpy.spin_once(node, timeout_sec=0.05)
    start = time.monotonic()
    k = 0
    while time.monotonic() - start < seconds:
        # Physics of one period (explicit Euler is fine for a stand-in).
        right, left = torque
        u += DT * (right + left) / MASS
        omega += DT * (right - left) / INERTIA
        x += DT * -u * math.sin(th)
        y += DT * u * math.cos(th)
        th += DT * omega
        wheels[0] += DT * (u + omega)
        wheels[1] += DT * (u - omega)
        stamp = node.get_clock().now().to_msg()
        js = JointState()
        js.header.stamp = stamp
        # A driver's own order, and every joint of the robot as a
        # joint_state_broadcaster publishes them: the passive caster too.
        js.name = ["left_wheel_joint", "caster_wheel_joint", "right_wheel_joint"]
        js.position = [wheels[1], 0.0, wheels[0]]
        js.velocity = [u - omega, 0.0, u + omega]
        js.effort = [left, 0.0, right]
        od = Odometry()
        od.header.stamp = stamp
        od.header.frame_id = "odom"
        od.child_frame_id = "base_link"
        od.pose.pose.position.x, od.pose.pose.position.y = x, y
        yaw = th + math.pi / 2
        q = od.pose.pose.orientation
        q.z, q.w = math.sin(yaw / 2), math.cos(yaw / 2)
        od.twist.twist.linear.x, od.twist.twist.angular.z = u, omega
        js_pub.publish(js)
        odom_pub.publish(od)
        k += 1
        while time.monotonic() < start + k * DT:
            rclpy.spin_once(node, timeout_sec=max(0.0, start + k * DT - time.monotonic()))
    print(f"RESULT {x} {y} {th} {received[0]} {k}", flush=True)  # k: states published
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
