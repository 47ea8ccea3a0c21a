"""The real-rclpy side of test_services.py: a SetBool service and clients of the runtime.

Run with a sourced Jazzy. Serves ``/rclpy_flag`` (std_srvs/srv/SetBool: success =
data, message "got <data>"), then, after a line on stdin ("go"), as a client, calls
the runtime's ``/runtime_flag`` with True and then False and the runtime node's
``get_parameters`` and ``describe_parameters``, printing one JSON line per answer.
Keeps serving until stdin closes.
"""

from __future__ import annotations

import json
import sys
import threading

import rclpy
from rcl_interfaces.srv import DescribeParameters, GetParameters
from rclpy.executors import SingleThreadedExecutor
from std_srvs.srv import SetBool


def report(**fields: object) -> None:
    print(json.dumps(fields), flush=True)


def answer(request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
    response.success = request.data
    response.message = f"got {request.data}"
    return response


def main() -> None:
    rclpy.init()
    node = rclpy.create_node("rclpy_peer")
    node.create_service(SetBool, "/rclpy_flag", answer)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    threading.Thread(target=executor.spin, daemon=True).start()
    flag = node.create_client(SetBool, "/runtime_flag")
    report(event="serving")
    # the test's raw taps are volatile: it says "go" once they match this process's writers
    sys.stdin.readline()

    if not flag.wait_for_service(timeout_sec=60.0):
        report(event="timeout", service="/runtime_flag")
        return
    for data in (True, False):
        response = flag.call(SetBool.Request(data=data), timeout_sec=30.0)
        report(event="flag", data=data, success=response.success, message=response.message)

    get = node.create_client(GetParameters, "/runtime_peer/get_parameters")
    describe = node.create_client(DescribeParameters, "/runtime_peer/describe_parameters")
    for client in (get, describe):
        client.wait_for_service(timeout_sec=30.0)
    values = get.call(GetParameters.Request(names=["answer", "use_sim_time"]), timeout_sec=30.0)
    report(event="get_parameters", values=[[v.type, v.integer_value, v.bool_value]
                                           for v in values.values])
    described = describe.call(DescribeParameters.Request(names=["answer"]), timeout_sec=30.0)
    d = described.descriptors[0]
    report(event="describe_parameters", name=d.name, type=d.type, description=d.description,
           read_only=d.read_only, integer_range=[[r.from_value, r.to_value, r.step]
                                                 for r in d.integer_range])
    report(event="done")
    sys.stdin.read()  # the test closes stdin when it is done with /rclpy_flag
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
