"""A node's parameter services and /parameter_events, called as ``ros2 param`` calls them,
and ``~/get_type_description``."""

from __future__ import annotations

import pytest
from nh_dds_runtime.interfaces import import_message, import_service, type_hash
from nh_dds_runtime.parameters import (
    FloatingPointRange,
    Parameter,
    ParameterDescriptor,
)
from nh_dds_runtime.seam import Node, SingleThreadedExecutor

SRV = "rcl_interfaces/srv/"


class Caller:
    """Calls one node's services from another node, spinning both."""

    def __init__(self, target: Node) -> None:
        self.target = target
        self.user = Node(f"{target.get_name()}_caller")
        self.executor = SingleThreadedExecutor()
        for node in (target, self.user):
            self.executor.add_node(node)
        self._clients: dict[str, object] = {}

    def __call__(self, service: str, srv_type: str, **fields: object) -> object:
        srv = import_service(srv_type)
        client = self._clients.get(service)
        if client is None:
            client = self._clients[service] = self.user.create_client(
                srv, f"{self.target.get_fully_qualified_name()}/{service}")
            assert client.wait_for_service(timeout_sec=10.0), service
        future = client.call_async(srv.Request(**fields))
        self.executor.spin_until_future_complete(future, timeout_sec=10.0)
        assert future.done(), service
        return future.result()


@pytest.fixture
def target(ros) -> Node:
    node = Node("tuned", namespace="/robot")
    node.declare_parameter("gain", 2.0, ParameterDescriptor(
        description="a gain", floating_point_range=[
            FloatingPointRange(from_value=0.0, to_value=10.0, step=0.0)]))
    node.declare_parameter("fixed", 3, ParameterDescriptor(read_only=True))
    node.declare_parameter("limits.effort", 5.0)
    node.declare_parameter("limits.deep.x", [1, 2])
    return node


def test_list_get_types_describe(target) -> None:
    call = Caller(target)
    everything = call("list_parameters", SRV + "ListParameters").result
    assert everything.names == ["use_sim_time", "start_type_description_service", "gain",
                                "fixed", "limits.effort", "limits.deep.x"]
    assert everything.prefixes == ["limits", "limits.deep"]
    top = call("list_parameters", SRV + "ListParameters", depth=1).result
    assert "limits.effort" not in top.names and "gain" in top.names
    under = call("list_parameters", SRV + "ListParameters", prefixes=["limits"], depth=1).result
    assert under.names == ["limits.effort"] and under.prefixes == ["limits"]

    values = call("get_parameters", SRV + "GetParameters", names=["gain", "limits.deep.x"]).values
    assert (values[0].type, values[0].double_value) == (3, 2.0)
    assert values[1].integer_array_value == [1, 2]
    assert call("get_parameters", SRV + "GetParameters", names=["gain", "nope"]).values == []
    assert call("get_parameter_types", SRV + "GetParameterTypes",
                names=["gain", "fixed", "use_sim_time"]).types == [3, 2, 1]
    described = call("describe_parameters", SRV + "DescribeParameters",
                     names=["gain", "start_type_description_service"]).descriptors
    assert described[0].description == "a gain" and described[0].type == 3
    assert described[0].floating_point_range[0].to_value == 10.0
    assert described[1].read_only and "get_type_description" in described[1].description
    assert call("describe_parameters", SRV + "DescribeParameters",
                names=["nope"]).descriptors == []


def test_set_and_set_atomically(target) -> None:
    call = Caller(target)
    msg = lambda name, value: Parameter(name, value=value).to_parameter_msg()  # noqa: E731
    results = call("set_parameters", SRV + "SetParameters", parameters=[
        msg("gain", 4.0), msg("fixed", 9), msg("gain", 11.0), msg("gain", "x"),
        msg("nope", 1)]).results
    assert [r.successful for r in results] == [True, False, False, False, False]
    assert results[1].reason == "Trying to set a read-only parameter: fixed."
    assert results[2].reason.startswith("Parameter gain out of range")
    assert results[3].reason.startswith("Wrong parameter type")
    assert results[4].reason == "Invalid access to undeclared parameter(s): nope"
    assert target.get_parameter("gain").value == 4.0
    atomic = call("set_parameters_atomically", SRV + "SetParametersAtomically",
                  parameters=[msg("gain", 5.0), msg("fixed", 1)]).result
    assert not atomic.successful and target.get_parameter("gain").value == 4.0
    assert call("set_parameters_atomically", SRV + "SetParametersAtomically",
                parameters=[msg("gain", 5.0), msg("limits.effort", 1.0)]).result.successful
    assert target.get_parameter("limits.effort").value == 1.0


def test_parameter_events(ros) -> None:
    """One event per declaration (use_sim_time and start_type_description_service at
    start-up too) and per successful set, stamped and naming the node."""
    events = []
    listener = Node("events_listener")
    listener.create_subscription(import_message("rcl_interfaces/msg/ParameterEvent"),
                                 "/parameter_events", events.append, 1000)
    node = Node("eventful")  # same participant as the listener: matched at once
    node.declare_parameter("gain", 1.0)
    node.set_parameters([Parameter("gain", value=2.0)])
    node.set_parameters([Parameter("gain", value="wrong")])  # refused: no event
    executor = SingleThreadedExecutor()
    executor.add_node(listener)
    for _ in range(100):
        if len([e for e in events if e.node == "/eventful"]) >= 4:
            break
        executor.spin_once(timeout_sec=0.05)
    mine = [e for e in events if e.node == "/eventful"]
    assert [[p.name for p in e.new_parameters] for e in mine] == [
        ["use_sim_time"], ["start_type_description_service"], ["gain"], []]
    assert [(p.name, p.value.double_value) for p in mine[3].changed_parameters] == [
        ("gain", 2.0)]
    assert mine[3].stamp.sec > 0 and not mine[3].deleted_parameters


def test_get_type_description(target) -> None:
    call = Caller(target)
    srv = "type_description_interfaces/srv/GetTypeDescription"
    name = "rcl_interfaces/msg/ParameterEvent"
    ok = call("get_type_description", srv, type_name=name, type_hash=type_hash(name))
    assert ok.successful and ok.type_description.type_description.type_name == name
    assert [t.type_name for t in ok.type_description.referenced_type_descriptions] == [
        "builtin_interfaces/msg/Time", "rcl_interfaces/msg/Parameter",
        "rcl_interfaces/msg/ParameterValue"]
    assert [(s.type_name, s.encoding) for s in ok.type_sources][0] == (name, "msg")
    service = call("get_type_description", srv, type_name="", include_type_sources=False,
                   type_hash=type_hash("rcl_interfaces/srv/GetParameters"))
    assert service.successful and service.type_sources == []
    unused = call("get_type_description", srv, type_name="std_msgs/msg/String",
                  type_hash=type_hash("std_msgs/msg/String"))
    assert (unused.successful, unused.failure_reason) == (
        False, "Type not currently in use by this node")
    bad = call("get_type_description", srv, type_name=name, type_hash="RIHS01_xyz")
    assert (bad.successful, bad.failure_reason) == (False, "Failed to parse type hash")


def test_service_switches(ros) -> None:
    quiet = Node("quiet", start_parameter_services=False, enable_rosout=False,
                 parameter_overrides=[Parameter("start_type_description_service", value=False)])
    assert quiet.services == [] and quiet.get_parameter("start_type_description_service").value \
        is False
    assert [p.topic_name for p in quiet.publishers] == ["/parameter_events"]
