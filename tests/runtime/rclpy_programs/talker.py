"""A talker written against the public rclpy API only (runs on rclpy or, through
nh_dds_runtime.rclpy_shim, on the runtime): a Node subclass whose timer publishes
std_msgs/String once a subscriber has matched, five times, then shuts down."""

import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from std_msgs.msg import String

COUNT = 5


class Talker(Node):

    def __init__(self):
        super().__init__('program_talker')
        self.i = 0
        self.pub = self.create_publisher(String, 'chatter', 10)
        self.timer = self.create_timer(0.1, self.on_timer)

    def on_timer(self):
        if self.pub.get_subscription_count() == 0:
            return
        msg = String()
        msg.data = f'Hello World: {self.i}'
        self.get_logger().info(f'Publishing: "{msg.data}"')
        self.pub.publish(msg)
        self.i += 1
        if self.i == COUNT:
            self.timer.cancel()
            self.pub.wait_for_all_acked(Duration(seconds=2.0))
            rclpy.shutdown()


def main(args=None):
    rclpy.init(args=args)
    talker = Talker()
    try:
        rclpy.spin(talker)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        talker.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
