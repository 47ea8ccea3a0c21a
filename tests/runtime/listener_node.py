"""A plain rclpy-style listener that only uses the seam (run as a child process).

Prints every message it hears on stdout and exits after ``expected`` of them.
"""

from __future__ import annotations

import sys

from nh_dds_runtime.seam import ExternalShutdownException, Node, import_message, rclpy

String = import_message("std_msgs/msg/String")


class Listener(Node):
    def __init__(self) -> None:
        super().__init__("listener")
        self.expected = self.declare_parameter("expected", 3).value
        self.heard = 0
        self.sub = self.create_subscription(String, "chatter", self.on_msg, 10)
        print(f"listening on {self.sub.topic_name}", flush=True)

    def on_msg(self, msg: String) -> None:
        print(f"heard: {msg.data}", flush=True)
        self.heard += 1
        if self.heard >= self.expected:
            rclpy.try_shutdown()


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    node = Listener()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main(sys.argv)
