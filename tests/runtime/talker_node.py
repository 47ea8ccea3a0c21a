"""A plain rclpy-style talker that only uses the seam (run as a child process)."""

from __future__ import annotations

import sys

from nh_dds_runtime.seam import ExternalShutdownException, Node, import_message, rclpy

String = import_message("std_msgs/msg/String")


class Talker(Node):
    def __init__(self) -> None:
        super().__init__("talker")
        self.prefix = self.declare_parameter("prefix", "hello").value
        rate = self.declare_parameter("rate_hz", 10.0).value
        self.effort = self.declare_parameter("limits.effort", 1.0).value
        self.joints = self.declare_parameter("joints", ["none"]).value
        self.count = 0
        self.pub = self.create_publisher(String, "chatter", 10)
        self.create_timer(1.0 / rate, self.tick)
        self.get_logger().info(f"talking on {self.pub.topic_name} at {rate} Hz")

    def tick(self) -> None:
        msg = String()
        msg.data = f"{self.prefix} {self.count} effort={self.effort} joints={','.join(self.joints)}"
        self.count += 1
        self.pub.publish(msg)


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    node = Talker()
    try:
        rclpy.spin(node)  # returns (or raises one of these) on SIGINT/SIGTERM/shutdown
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    print("talker: clean shutdown", flush=True)


if __name__ == "__main__":
    main(sys.argv)
