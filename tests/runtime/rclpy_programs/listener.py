"""A listener in the old style: ``rclpy.wait_for_message`` for the first message,
then ``spin_once`` in a loop until the talker's five messages have arrived."""

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.wait_for_message import wait_for_message
from std_msgs.msg import String

COUNT = 5


def main(args=None):
    rclpy.init(args=args)
    node = rclpy.create_node('program_listener')
    ok, first = wait_for_message(String, node, 'chatter', time_to_wait=30.0)
    node.get_logger().info(f'wait_for_message: {ok} "{first.data if ok else None}"')
    heard = [first.data] if ok else []

    def on_message(msg):
        heard.append(msg.data)
        node.get_logger().info(f'I heard: "{msg.data}"')

    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(String, 'chatter', on_message, qos)
    while rclpy.ok() and len(heard) < COUNT:
        rclpy.spin_once(node, timeout_sec=0.5)
    node.get_logger().info(f'heard {len(heard)} messages')
    node.destroy_node()
    rclpy.shutdown()


if __name__ == '__main__':
    main()
