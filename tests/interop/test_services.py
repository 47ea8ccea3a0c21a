"""Runtime services and clients against real rclpy (rmw_cyclonedds_cpp), byte for byte.

A real rclpy process serves ``/rclpy_flag`` (std_srvs/srv/SetBool) and calls the
runtime's ``/runtime_flag`` and the runtime node's parameter services; the runtime
calls ``/rclpy_flag``; real ``ros2 service call`` calls the runtime. Raw DDS readers
(taps, no pairing ids, so neither side takes them for a service or client) record
every request and reply on the wire: rmw_cyclonedds' request header -- client id
(8 bytes), sequence number (int64 LE) -- between the encapsulation and the message,
the same bytes from either implementation for the same call, and each reply carrying
its request's header.
"""

from __future__ import annotations

import json
import queue
import struct
import subprocess
import threading
import time
from pathlib import Path

import pytest
from cyclonedds.sub import DataReader
from nh_dds_runtime.interfaces import service_wire_type
from nh_dds_runtime.qos import QoSProfile, dds_qos
from nh_dds_runtime.raw_io import take_all

HERE = Path(__file__).resolve().parent
DEADLINE_S = 60.0


class Tap:
    """A plain DDS reader on a service topic: every sample's bytes as they arrive."""

    def __init__(self, node, dds_topic: str, msg_type: type) -> None:
        session = node.context.session
        self._reader = DataReader(
            session.subscriber, session.topic(dds_topic, service_wire_type(msg_type)),
            qos=dds_qos(QoSProfile(depth=100), user_data=b"", writer=False))
        self.samples: list[bytes] = []

    def matched(self) -> int:
        """Writers this tap has matched (a volatile reader misses what came before)."""
        return self._reader.get_subscription_matched_status().current_count

    def poll(self) -> list[bytes]:
        self.samples += [data for data, _ in take_all(self._reader._ref, "tap")]
        return self.samples


def _header(sample: bytes) -> tuple[int, int]:
    return struct.unpack_from("<Qq", sample, 4)


def _wait_for(what: str, condition, seen) -> None:
    end = time.monotonic() + DEADLINE_S
    while time.monotonic() < end:
        if condition():
            return
        time.sleep(0.05)
    raise AssertionError(f"{what} within {DEADLINE_S} s; saw: {seen()}")


@pytest.fixture
def runtime(ros2, monkeypatch):
    """This runtime on the test's domain (std_srvs found in the real install), spun in
    a background thread."""
    from nh_dds_runtime.seam import ExternalShutdownException, SingleThreadedExecutor, rclpy

    monkeypatch.setenv("AMENT_PREFIX_PATH", ros2.base_env["AMENT_PREFIX_PATH"])
    rclpy.init(args=[], domain_id=ros2.domain)
    executor = SingleThreadedExecutor()

    def spin() -> None:
        try:
            while rclpy.ok():
                executor.spin_once(timeout_sec=0.05)
        except ExternalShutdownException:
            pass

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    try:
        yield rclpy, executor
    finally:
        rclpy.try_shutdown()
        thread.join(timeout=10)


def test_services_interoperate_byte_for_byte(ros2, runtime) -> None:
    from nh_dds_runtime.parameters import IntegerRange, ParameterDescriptor
    from nh_dds_runtime.seam import Node, import_service

    rclpy, executor = runtime
    set_bool = import_service("std_srvs/srv/SetBool")
    node = Node("runtime_peer")
    node.declare_parameter("answer", 42, ParameterDescriptor(
        description="the answer", read_only=True,
        integer_range=[IntegerRange(from_value=0, to_value=100, step=1)]))
    calls = []

    def answer(request, response):
        calls.append(request.data)
        response.success, response.message = request.data, f"got {request.data}"
        return response

    node.create_service(set_bool, "/runtime_flag", answer)
    client = node.create_client(set_bool, "/rclpy_flag")
    taps = {name: Tap(node, f"{prefix}/{name}{suffix}", msg)
            for name in ("runtime_flag", "rclpy_flag")
            for prefix, suffix, msg in (("rq", "Request", set_bool.Request),)}
    replies = {name: Tap(node, f"rr/{name}Reply", set_bool.Response)
               for name in ("runtime_flag", "rclpy_flag")}
    executor.add_node(node)

    peer = subprocess.Popen([ros2.python, str(HERE / "rclpy_service_peer.py")],
                            env=ros2.env(), stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    lines: queue.Queue[dict] = queue.Queue()
    threading.Thread(target=lambda: [lines.put(json.loads(ln)) for ln in peer.stdout],
                     daemon=True).start()
    events: list[dict] = []
    try:
        try:
            events.append(lines.get(timeout=DEADLINE_S))
        except queue.Empty:
            raise AssertionError(f"rclpy peer never served: {peer.poll()=}") from None
        assert events[0]["event"] == "serving", events
        # Every tap matches the writers it must record before anything is sent: the peer's
        # reply writer may learn of a tap later than of the client's own reader (one
        # reply missed a tap once), so the peer waits for "go" and our client for this.
        _wait_for("the taps to match their writers",
                  lambda: min(t.matched() for t in (*taps.values(), *replies.values())) >= 1,
                  lambda: {**{f"request {k}": t.matched() for k, t in taps.items()},
                           **{f"reply {k}": t.matched() for k, t in replies.items()}})
        peer.stdin.write("go\n")
        peer.stdin.flush()
        assert client.wait_for_service(timeout_sec=DEADLINE_S), "runtime: no /rclpy_flag"
        ours = [client.call(set_bool.Request(data=d), timeout_sec=DEADLINE_S)
                for d in (True, False)]
        cli = ros2.run('ros2 service call /runtime_flag std_srvs/srv/SetBool "{data: true}"')
        end = time.monotonic() + DEADLINE_S
        while not events or events[-1]["event"] not in ("done", "timeout"):
            assert time.monotonic() < end, f"rclpy peer: {events}; {peer.stderr}"
            try:
                events.append(lines.get(timeout=1.0))
            except queue.Empty:
                assert peer.poll() is None, f"rclpy peer exited: {peer.stderr.read()}"
        _wait_for("all requests and replies on the taps",
                  lambda: [len(t.poll()) for t in (*taps.values(), *replies.values())]
                  == [3, 2, 3, 2],
                  lambda: {**{f"request {k}": len(t.samples) for k, t in taps.items()},
                           **{f"reply {k}": len(t.samples) for k, t in replies.items()}})
    finally:
        peer.stdin.close()
        peer.wait(timeout=30)

    # the runtime's client got rclpy's answers, rclpy's client and ros2 the runtime's
    assert [(r.success, r.message) for r in ours] == [(True, "got True"), (False, "got False")]
    flags = [e for e in events if e["event"] == "flag"]
    assert [(e["success"], e["message"]) for e in flags] == [(True, "got True"),
                                                            (False, "got False")], events
    assert "success=True, message='got True'" in cli.stdout, cli.stdout
    assert sorted(calls) == [False, True, True]
    # rcl_interfaces services with nested messages: rclpy reads the runtime's parameters
    got = next(e for e in events if e["event"] == "get_parameters")
    assert got["values"] == [[2, 42, False], [1, 0, False]]
    described = next(e for e in events if e["event"] == "describe_parameters")
    assert described == {"event": "describe_parameters", "name": "answer", "type": 2,
                         "description": "the answer", "read_only": True,
                         "integer_range": [[0, 100, 1]]}

    # the wire: rclpy's requests (the first two of its process; `ros2 service call`
    # sent the third, its process's first) and the runtime's, the same bytes
    ours_rq = taps["rclpy_flag"].samples
    clients: dict[int, list[bytes]] = {}
    for sample in sorted(taps["runtime_flag"].samples, key=lambda s: _header(s)[1]):
        clients.setdefault(_header(sample)[0], []).append(sample)
    assert sorted([_header(s)[1] for s in c] for c in clients.values()) == [[1], [1, 2]]
    rclpy_requests = next(c for c in clients.values() if len(c) == 2)
    assert len(ours_rq) == 2
    for mine, real in zip(ours_rq, rclpy_requests, strict=True):
        assert mine[:4] == real[:4] == b"\x00\x01\x00\x00"
        assert mine[20:] == real[20:] and len(mine) == len(real), (mine.hex(), real.hex())
    assert _header(ours_rq[1])[1] == _header(ours_rq[0])[1] + 1
    assert _header(ours_rq[0])[0] == _header(ours_rq[1])[0] == client._client_id
    # replies: each carries its request's header; runtime's and rclpy's bytes are equal
    for tap, requests in ((replies["rclpy_flag"], ours_rq),
                          (replies["runtime_flag"], rclpy_requests)):
        headers = {_header(r) for r in requests}
        assert headers <= {_header(s) for s in tap.samples}
    real_replies = sorted(replies["rclpy_flag"].samples, key=lambda s: _header(s)[1])
    runtime_replies = sorted((s for s in replies["runtime_flag"].samples
                              if _header(s)[0] == _header(rclpy_requests[0])[0]),
                             key=lambda s: _header(s)[1])
    assert [s[20:] for s in runtime_replies] == [s[20:] for s in real_replies]
    assert [len(s) for s in runtime_replies] == [len(s) for s in real_replies]
