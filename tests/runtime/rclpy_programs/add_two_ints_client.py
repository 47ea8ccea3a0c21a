"""Three ways to call a service: ``spin_until_future_complete``, a coroutine timer
callback awaiting ``call_async`` (reentrant group, so the response can be handled
while the coroutine waits), and ``Executor.create_task`` with a coroutine."""

import rclpy
from example_interfaces.srv import AddTwoInts
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import SingleThreadedExecutor


def request(a, b):
    req = AddTwoInts.Request()
    req.a = a
    req.b = b
    return req


def main(args=None):
    rclpy.init(args=args)
    node = rclpy.create_node('program_adder_client')
    group = ReentrantCallbackGroup()
    cli = node.create_client(AddTwoInts, 'add_two_ints', callback_group=group)
    while not cli.wait_for_service(timeout_sec=1.0):
        node.get_logger().info('service not available, waiting again...')
    log = node.get_logger()

    future = cli.call_async(request(2, 3))
    rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)
    log.info(f'spin_until_future_complete: 2 + 3 = {future.result().sum}')

    results = []

    async def from_timer():
        timer.cancel()
        response = await cli.call_async(request(40, 2))
        results.append(response.sum)
        log.info(f'coroutine timer: 40 + 2 = {response.sum}')

    timer = node.create_timer(0.05, from_timer, callback_group=group)
    while rclpy.ok() and not results:
        rclpy.spin_once(node, timeout_sec=1.0)

    async def twice(a, b):
        first = await cli.call_async(request(a, b))
        second = await cli.call_async(request(first.sum, first.sum))
        return second.sum

    executor = SingleThreadedExecutor()
    executor.add_node(node)
    task = executor.create_task(twice, 5, 6)
    executor.spin_until_future_complete(task, timeout_sec=10.0)
    log.info(f'create_task: (5 + 6) * 2 = {task.result()}')
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown()


if __name__ == '__main__':
    main()
