"""Services and clients of the runtime, within one process: calls, readiness, the
request header, several clients, service types from .srv files."""

from __future__ import annotations

import threading

import pytest
from nh_dds_runtime.interfaces import import_service
from nh_dds_runtime.seam import ExternalShutdownException, Node, SingleThreadedExecutor
from nh_dds_runtime.services import decode_request_header, encode_request_header
from nh_dds_runtime.task import Future
from runtime_helpers import spin_until

from nh_dds_runtime import services

LIST = "rcl_interfaces/srv/ListParameters"


@pytest.fixture
def ping_srv(tmp_path, monkeypatch) -> type:
    """A service type read from a .srv file whose request is empty."""
    srv = tmp_path / "nh_test_srvs" / "srv"
    srv.mkdir(parents=True)
    (srv / "Ping.srv").write_text("# nothing to ask\n---\nuint8 CODE=7\nstring pong \"hi\"\n"
                                  "int32[<=3] counts\n")
    monkeypatch.setenv("NH_INTERFACE_PATH", str(tmp_path))
    return import_service("nh_test_srvs/srv/Ping")


def test_service_types_like_rosidl(ping_srv) -> None:
    assert ping_srv.Request.__idl_typename__ == "nh_test_srvs::srv::dds_::Ping_Request_"
    assert ping_srv.Response.__idl_typename__ == "nh_test_srvs::srv::dds_::Ping_Response_"
    assert ping_srv.Response.CODE == 7 and ping_srv.Response().pong == "hi"
    # rosidl gives an empty structure one uint8 member, on the wire too
    assert list(ping_srv.Request.get_fields_and_field_types()) == [
        "structure_needs_at_least_one_member"]
    assert ping_srv.Request().serialize() == b"\x00\x01\x00\x00\x00"
    assert list(ping_srv.Event.get_fields_and_field_types()) == ["info", "request", "response"]
    assert import_service(ping_srv) is ping_srv


def test_request_header_round_trip() -> None:
    cdr = import_service(LIST).Request(prefixes=["a"], depth=3).serialize()
    sample = encode_request_header(2**64 - 1, 5, cdr)
    assert sample[:4] == cdr[:4] and len(sample) == len(cdr) + 16
    assert decode_request_header(sample) == (2**64 - 1, 5, cdr)
    with pytest.raises(ValueError, match="no request header"):
        decode_request_header(b"\x00\x01\x00\x00\x01")


def test_call_async_call_and_readiness(ros, ping_srv) -> None:
    server, user = Node("pinged"), Node("pinger")
    client = user.create_client(ping_srv, "ping")
    assert not client.service_is_ready()
    assert client.wait_for_service(timeout_sec=0.2) is False
    seen = []

    def pong(request, response):
        seen.append(request)
        response.pong, response.counts = "pong", [len(seen)]
        return response

    service = server.create_service(ping_srv, "/ping", pong)
    assert service.srv_name == "/ping" and client.srv_name == "/ping"
    assert client.wait_for_service(timeout_sec=10.0)
    executor = SingleThreadedExecutor()
    for node in (server, user):
        executor.add_node(node)
    future = client.call_async(ping_srv.Request())
    executor.spin_until_future_complete(future, timeout_sec=10.0)
    assert future.done() and future.result().pong == "pong" and future.result().counts == [1]

    stop = threading.Event()

    def spin() -> None:
        try:
            while not stop.is_set():
                executor.spin_once(timeout_sec=0.02)
        except ExternalShutdownException:
            pass

    thread = threading.Thread(target=spin)
    thread.start()
    try:
        assert client.call(ping_srv.Request(), timeout_sec=10.0).counts == [2]
    finally:
        stop.set()
        thread.join()
    with pytest.raises(TypeError, match="expected nh_test_srvs/srv/Ping_Request"):
        client.call_async(import_service(LIST).Request())
    server.destroy_service(service)
    assert spin_until(ros, user, lambda: not client.service_is_ready())


def test_clients_take_only_their_responses(ros) -> None:
    list_srv = import_service(LIST)
    node = Node("asked")  # serves its own ~/list_parameters
    users = [Node(f"asker{i}") for i in range(2)]
    clients = [u.create_client(list_srv, "/asked/list_parameters") for u in users]
    executor = SingleThreadedExecutor()
    for n in (node, *users):
        executor.add_node(n)
    for c in clients:
        assert c.wait_for_service(timeout_sec=10.0)
    futures = [c.call_async(list_srv.Request(prefixes=[p])) for c, p in
               zip(clients, ["use_sim_time", "start_type_description_service"], strict=True)]
    for f in futures:
        executor.spin_until_future_complete(f, timeout_sec=10.0)
    assert [f.result().result.names for f in futures] == [
        ["use_sim_time"], ["start_type_description_service"]]


def test_services_announced_with_their_endpoints(ros) -> None:
    node = Node("announced")
    service, client = node.services[0], node.create_client(LIST, "elsewhere")
    entities = node._graph_entities()
    assert service._reader_gid in entities.reader_gids
    assert service._writer_gid in entities.writer_gids
    assert client._reader_gid in entities.reader_gids
    assert client._writer_gid in entities.writer_gids
    assert [s.srv_name for s in node.services] == [
        f"/announced/{name}" for name in (
            "describe_parameters", "get_parameter_types", "get_parameters", "list_parameters",
            "set_parameters", "set_parameters_atomically", "get_type_description")]
    assert "rcl_interfaces/srv/ListParameters" in node._types_in_use()


def test_bad_callback_result_sends_nothing(ros, ping_srv, capsys) -> None:
    node = Node("careless")
    node.create_service(ping_srv, "careless_ping", lambda req, resp: None)
    client = node.create_client(ping_srv, "careless_ping")
    assert client.wait_for_service(timeout_sec=10.0)
    future = client.call_async(ping_srv.Request())
    spin_until(ros, node, lambda: "no response sent" in capsys.readouterr().err)
    assert not future.done()
    client.remove_pending_request(future)
    node.destroy_node()


def _gated_call(ping_srv: type, name: str):
    """A node with a service and a client of it, whose service sees the client's response
    reader as not matched yet ("maybe", the state a fresh ``ros2 param`` node can be
    in) until the returned event is set; one request sent. Returns (node, service,
    client, future, event)."""
    node = Node(name)
    service = node.create_service(ping_srv, f"{name}_ping", lambda req, resp: resp)
    client = node.create_client(ping_srv, f"{name}_ping")
    assert client.wait_for_service(timeout_sec=10.0)
    opened = threading.Event()
    real = service._client_reader_state
    service._client_reader_state = lambda writer: real(writer) if opened.is_set() else "maybe"
    return node, service, client, client.call_async(ping_srv.Request()), opened


@pytest.fixture
def long_reader_wait(monkeypatch) -> None:
    """Responses wait up to a minute for their reader (not 100 ms): a loaded machine
    cannot let one expire between two steps of a test."""
    monkeypatch.setattr(services, "RESPONSE_READER_WAIT_S", 60.0)


def test_a_response_waiting_for_its_reader_never_blocks_the_executor(
        ros, ping_srv, long_reader_wait) -> None:
    node, service, _, future, opened = _gated_call(ping_srv, "patient")
    # The executor has dispatched the request and returned while the reader is unmatched
    # (rmw_cyclonedds would still be sleeping in the callback's thread): the response
    # waits in the service's waiter thread.
    assert spin_until(ros, node, lambda: service._pending), "the request never arrived"
    assert not future.done() and service._waiter is not None and not opened.is_set()
    opened.set()
    assert spin_until(ros, node, future.done), "the response was never sent once matched"
    assert future.result().pong == "hi"
    assert spin_until(ros, node, lambda: service._waiter is None), "the waiter did not end"
    node.destroy_node()


def test_a_response_whose_reader_never_matches_is_dropped_after_100_ms(
        ros, ping_srv, capsys) -> None:
    node, service, client, future, _ = _gated_call(ping_srv, "forsaken")
    err: list[str] = []
    assert spin_until(ros, node, lambda: err.append(capsys.readouterr().err) or
                      "did not match within 100 ms; response" in "".join(err)), "".join(err)
    assert spin_until(ros, node, lambda: service._waiter is None), "the waiter did not end"
    assert not future.done() and not service._pending
    client.remove_pending_request(future)
    node.destroy_node()


def test_destroying_a_service_with_a_waiting_response_ends_its_waiter(
        ros, ping_srv, capsys, long_reader_wait) -> None:
    node, service, _, _, _ = _gated_call(ping_srv, "abandoned")
    assert spin_until(ros, node, lambda: service._pending), "the request never arrived"
    waiter = service._waiter
    node.destroy_node()  # deletes the endpoints while the response waits
    waiter.join(timeout=10.0)
    assert not waiter.is_alive() and service._waiter is None and not service._pending
    err = capsys.readouterr().err
    assert "not sent" not in err and "Traceback" not in err, err


def test_future() -> None:
    future, seen = Future(), []
    future.add_done_callback(lambda f: seen.append(f.result()))
    assert not future.done()
    future.set_result(3)
    future.set_result(4)  # completed once
    assert future.done() and future.result() == 3 and seen == [3]
    future.add_done_callback(lambda f: seen.append("late"))
    assert seen == [3, "late"]
    failed = Future()
    failed.set_exception(ValueError("boom"))
    with pytest.raises(ValueError, match="boom"):
        failed.result()
    cancelled = Future()
    cancelled.cancel()
    assert cancelled.cancelled() and cancelled.done() and cancelled.result() is None
