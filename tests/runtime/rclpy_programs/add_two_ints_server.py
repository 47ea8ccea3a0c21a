"""A service in a reentrant callback group on a MultiThreadedExecutor; runs until
interrupted (SIGINT), like the stock service examples."""

import rclpy
from example_interfaces.srv import AddTwoInts
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node


class Adder(Node):

    def __init__(self):
        super().__init__('program_adder')
        self.srv = self.create_service(AddTwoInts, 'add_two_ints', self.on_request,
                                       callback_group=ReentrantCallbackGroup())

    def on_request(self, request, response):
        response.sum = request.a + request.b
        self.get_logger().info(f'Incoming request a: {request.a} b: {request.b}')
        return response


def main(args=None):
    rclpy.init(args=args)
    executor = MultiThreadedExecutor(num_threads=2)
    node = Adder()
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
