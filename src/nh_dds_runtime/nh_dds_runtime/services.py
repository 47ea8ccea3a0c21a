"""Services and clients, on the wire exactly as rmw_cyclonedds (Jazzy) makes them.

A service ``/s`` of type ``pkg/srv/Foo`` is a reader on ``rq/sRequest`` (DDS type
``pkg::srv::dds_::Foo_Request_``) and a writer on ``rr/sReply``
(``pkg::srv::dds_::Foo_Response_``); a client is the mirror image. Every sample is the
CDR encapsulation header, then rmw_cyclonedds' request header -- the client id (the
instance handle of the client's request writer, uint64) and the sequence number
(int64, one counter per process, from 1) -- then the message. The service copies the
header into its response; a client keeps only responses carrying its own id.

Pairing, as rmw_cyclonedds does it: both endpoints of a service carry
``serviceid=<id>;`` in USER_DATA, those of a client ``clientid=<id>;`` (ahead of
``typehash=...;``). A client's service is ready when one matched request reader and
one matched response writer have the same service id; a service answers only once
its response writer has matched the requesting client's response reader (waiting up
to 100 ms, as rmw_cyclonedds does, because ``service_is_ready`` does not guarantee it).

Unlike rmw_cyclonedds, that wait never happens in the executor: rmw_send_response
sleeps in polls of 10 ms inside the service callback's thread, so a realtime node
whose timer shares the executor (the plant, or a whole composed graph) would lose up
to 50 periods of 2 ms to a ``ros2 param`` command whose fresh node has not matched
yet. A response that cannot go out at once is serialized and handed to the service's
waiter thread (started on demand, gone when nothing waits), which sends it when the
reader matches or drops it, with the same warning, after the same 100 ms.
"""

from __future__ import annotations

import itertools
import struct
import threading
import time
from typing import Any

from cyclonedds.core import ReadCondition
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Policy
from cyclonedds.sub import DataReader

from .context import delete_entity
from .interfaces import service_wire_type, type_hash
from .names import dds_service_topic_names
from .qos import QoSProfile, dds_qos, for_services
from .raw_io import ANY_STATE, matched_handles, take_all, write
from .task import Future

__all__ = ["Client", "Service", "decode_request_header", "encode_request_header"]

# rmw_cyclonedds copies the two integers' bytes into the (little-endian) CDR stream
REQUEST_HEADER = struct.Struct("<Qq")
_ENCAPSULATION = 4
RESPONSE_READER_WAIT_S = 0.1
WAIT_POLL_S = 0.01

_sequence = itertools.count(1)
_sequence_lock = threading.Lock()


def _next_sequence() -> int:
    with _sequence_lock:
        return next(_sequence)


def encode_request_header(client_id: int, sequence: int, message_cdr: bytes) -> bytes:
    """A message's CDR (with encapsulation) -> the sample rmw_cyclonedds writes. The
    16-byte header keeps the message's 8-byte alignment intact."""
    return (message_cdr[:_ENCAPSULATION] + REQUEST_HEADER.pack(client_id, sequence)
            + message_cdr[_ENCAPSULATION:])


def decode_request_header(sample: bytes) -> tuple[int, int, bytes]:
    """A request/response sample -> (client id, sequence number, the message's CDR)."""
    if len(sample) < _ENCAPSULATION + REQUEST_HEADER.size:
        raise ValueError(f"service sample of {len(sample)} bytes has no request header")
    client_id, sequence = REQUEST_HEADER.unpack_from(sample, _ENCAPSULATION)
    message = sample[:_ENCAPSULATION] + sample[_ENCAPSULATION + REQUEST_HEADER.size:]
    return client_id, sequence, message


def _user_data_key(endpoint: Any, key: str) -> str | None:
    """``key``'s value in a discovered endpoint's ``k=v;`` USER_DATA (rmw's parse)."""
    if endpoint is None or Policy.Userdata not in endpoint.qos:
        return None
    text = endpoint.qos[Policy.Userdata].data.decode("utf-8", "replace")
    for item in text.split(";"):
        name, sep, value = item.partition("=")
        if sep and name == key:
            return value
    return None


def _endpoint_id_text(endpoint_id: bytes) -> str:
    """rmw_cyclonedds' spelling of a client/service id: hex bytes joined by '.', the
    first one right-aligned in two characters."""
    return f"{endpoint_id[0]:2x}" + "".join(f".{b:x}" for b in endpoint_id[1:])


class _Endpoints:
    """The writer, reader and read condition of one service or client."""

    def __init__(self, node: Any, srv_type: type, name: str, qos: QoSProfile,
                 is_service: bool) -> None:
        session = node.context.session
        profile = for_services(qos)
        self.fqn = node.resolve_topic_name(name)
        request_topic, reply_topic = dds_service_topic_names(
            self.fqn, profile.avoid_ros_namespace_conventions)
        request, response = srv_type.Request, srv_type.Response
        if is_service:
            (wtopic, wtype), (rtopic, rtype) = (reply_topic, response), (request_topic, request)
        else:
            (wtopic, wtype), (rtopic, rtype) = (request_topic, request), (reply_topic, response)
        key = "serviceid" if is_service else "clientid"
        prefix = f"{key}={_endpoint_id_text(session.next_endpoint_id())};"

        def qos_for(msg_type: type, writer: bool) -> Any:
            user_data = f"{prefix}typehash={type_hash(msg_type)};".encode()
            return dds_qos(profile, user_data=user_data, writer=writer)

        self.writer = DataWriter(session.publisher,
                                 session.topic(wtopic, service_wire_type(wtype)),
                                 qos=qos_for(wtype, True))
        try:
            self.reader = DataReader(session.subscriber,
                                     session.topic(rtopic, service_wire_type(rtype)),
                                     qos=qos_for(rtype, False))
        except Exception:
            delete_entity(self.writer)
            raise
        self.read_condition = ReadCondition(self.reader, ANY_STATE)
        self.profile = profile

    def delete(self) -> None:
        delete_entity(self.read_condition)
        delete_entity(self.reader)
        delete_entity(self.writer)


class _ServiceEndpoint:
    """What a service and a client share: their reader/writer pair (``_Endpoints``),
    the resolved name and profile, and taking the samples their reader holds."""

    def __init__(self, node: Any, srv_type: type, srv_name: str, qos: QoSProfile,
                 *, is_service: bool) -> None:
        self._node = node
        self.srv_type = srv_type
        self._dds = _Endpoints(node, srv_type, srv_name, qos, is_service=is_service)
        self.srv_name = self._dds.fqn
        self.qos_profile = self._dds.profile
        self.read_condition = self._dds.read_condition
        self._reader_gid = self._dds.reader.guid.bytes
        self._writer_gid = self._dds.writer.guid.bytes
        self._destroyed = False

    @property
    def service_name(self) -> str:
        return self.srv_name

    def take_all(self) -> list[tuple[bytes, Any]]:
        return take_all(self._dds.reader._ref, self.srv_name, quiet=self._destroyed)


class Service(_ServiceEndpoint):
    """rclpy Service: ``callback(request, response)`` returns the response to send."""

    def __init__(self, node: Any, srv_type: type, srv_name: str, callback: Any,
                 qos: QoSProfile) -> None:
        super().__init__(node, srv_type, srv_name, qos, is_service=True)
        self.callback = callback
        self.decode_errors = 0
        # responses whose client's reader has not matched yet: (deadline, sequence,
        # request writer, sample), and the thread that sends them (send_response)
        self._pending: list[tuple[float, int, int, bytes]] = []
        self._pending_lock = threading.Lock()
        self._waiter: threading.Thread | None = None

    def dispatch(self, data: bytes, info: Any) -> None:
        """Answer one request sample (malformed ones are counted and dropped)."""
        if self._destroyed:
            return
        try:
            client_id, sequence, cdr = decode_request_header(data)
            request = self.srv_type.Request.deserialize(cdr)
        except Exception as exc:  # noqa: BLE001 - a malformed request never stops spin
            self.decode_errors += 1
            self._node.get_logger().warn(
                f"dropped a malformed request on {self.srv_name}: {type(exc).__name__}: {exc}",
                throttle_duration_sec=1.0)
            return
        response = self.callback(request, self.srv_type.Response())
        if not isinstance(response, self.srv_type.Response):
            self._node.get_logger().error(
                f"service {self.srv_name}: callback returned {type(response).__name__}, not "
                f"{self.srv_type.Response._TYPE_NAME}; no response sent")
            return
        self.send_response(response, (client_id, sequence, info.publication_handle))

    def send_response(self, response: Any, header: tuple[int, int, int]) -> None:
        """Send ``response`` for the request ``header`` = (client id, sequence, handle of
        the client's request writer) now if the client's response reader is matched, else
        from the waiter thread once it is (module docstring); never blocks."""
        client_id, sequence, request_writer = header
        state = self._client_reader_state(request_writer)
        if state == "gone":
            return  # the client left: nobody to answer
        data = encode_request_header(client_id, sequence, response.serialize())
        if state == "yes":
            write(self._dds.writer._ref, data, self.srv_name)
            return
        with self._pending_lock:
            if self._destroyed:
                return
            self._pending.append(
                (time.monotonic() + RESPONSE_READER_WAIT_S, sequence, request_writer, data))
            if self._waiter is None:
                self._waiter = threading.Thread(
                    target=self._send_when_matched, daemon=True,
                    name=f"response waiter {self.srv_name}")
                self._waiter.start()

    def _send_when_matched(self) -> None:
        """The waiter thread: polls the pending responses' readers every 10 ms; exits when
        none is left (a later one starts it again)."""
        while True:
            with self._pending_lock:
                if self._destroyed or not self._pending:
                    self._pending.clear()
                    self._waiter = None
                    return
                now = time.monotonic()
                waiting = []
                for item in self._pending:
                    deadline, sequence, request_writer, data = item
                    try:
                        state = self._client_reader_state(request_writer)
                        if state == "yes":
                            write(self._dds.writer._ref, data, self.srv_name)
                    except Exception as exc:  # noqa: BLE001 - the thread must go on
                        self._node.get_logger().error(
                            f"service {self.srv_name}: response {sequence} not sent: "
                            f"{type(exc).__name__}: {exc}")
                        continue
                    if state == "maybe" and now < deadline:
                        waiting.append(item)
                    elif state == "maybe":
                        self._node.get_logger().warn(
                            f"service {self.srv_name}: the client's response reader did not "
                            f"match within {RESPONSE_READER_WAIT_S * 1e3:.0f} ms; response "
                            f"{sequence} dropped")
                self._pending = waiting
            time.sleep(WAIT_POLL_S)

    def _client_reader_state(self, request_writer: int) -> str:
        """"yes" (the client's response reader is matched), "maybe" or "gone"."""
        writer_ep = self._dds.reader.get_matched_publication_data(request_writer)
        if writer_ep is None:
            return "gone"
        client_id = _user_data_key(writer_ep, "clientid")
        if client_id is None:
            return "yes"  # a client without an id (older rmw): assume all is well
        writer = self._dds.writer
        for handle in matched_handles(writer):
            if _user_data_key(writer.get_matched_subscription_data(handle), "clientid") == (
                    client_id):
                return "yes"
        return "maybe"

    def destroy(self) -> None:
        self._node.destroy_service(self)

    def _delete(self) -> None:
        with self._pending_lock:  # the waiter thread is not between a check and a write
            self._destroyed = True
            self._pending.clear()
        self._dds.delete()


class Client(_ServiceEndpoint):
    """rclpy Client: ``call_async`` -> Future, ``call`` (blocks; spin elsewhere),
    ``wait_for_service``, ``service_is_ready``."""

    def __init__(self, node: Any, srv_type: type, srv_name: str, qos: QoSProfile) -> None:
        super().__init__(node, srv_type, srv_name, qos, is_service=False)
        # the binding may hand the uint64 handle out as a signed int
        self._client_id = self._dds.writer.instance_handle & 0xFFFF_FFFF_FFFF_FFFF
        self._pending: dict[int, Future] = {}
        self._lock = threading.Lock()

    def call_async(self, request: Any) -> Future:
        """Send ``request``; the Future completes when the executor takes the response."""
        if not isinstance(request, self.srv_type.Request):
            raise TypeError(f"expected {self.srv_type.Request._TYPE_NAME}, got "
                            f"{type(request).__name__}")
        future = Future()
        sequence = _next_sequence()
        with self._lock:
            self._pending[sequence] = future
        try:
            write(self._dds.writer._ref,
                  encode_request_header(self._client_id, sequence, request.serialize()),
                  self.srv_name)
        except Exception:
            with self._lock:
                self._pending.pop(sequence, None)
            raise
        return future

    def call(self, request: Any, timeout_sec: float | None = None) -> Any:
        """Send and wait for the response (None on timeout). Another thread must spin
        the node, as with rclpy; never call this from a callback."""
        done = threading.Event()
        future = self.call_async(request)
        future.add_done_callback(lambda _: done.set())
        if not done.wait(timeout_sec):
            self.remove_pending_request(future)
        if future.exception() is not None:
            raise future.exception()
        return future.result()

    def remove_pending_request(self, future: Future) -> None:
        with self._lock:
            for sequence, pending in list(self._pending.items()):
                if pending is future:
                    del self._pending[sequence]

    def dispatch(self, data: bytes, info: Any) -> None:
        """Complete the pending call a response belongs to (other clients' are skipped)."""
        try:
            client_id, sequence, cdr = decode_request_header(data)
        except ValueError:
            return
        if client_id != self._client_id:
            return
        with self._lock:
            future = self._pending.pop(sequence, None)
        if future is None or future.done():
            return
        try:
            future.set_result(self.srv_type.Response.deserialize(cdr))
        except Exception as exc:  # noqa: BLE001 - a malformed response fails that call
            future.set_exception(exc)

    def service_is_ready(self) -> bool:
        """A service is matched: a request reader and a response writer with one id."""
        writer, reader = self._dds.writer, self._dds.reader
        request_readers = matched_handles(writer)
        response_writers = matched_handles(reader)
        ids = {_user_data_key(writer.get_matched_subscription_data(h), "serviceid")
               for h in request_readers} - {None}
        if not ids:  # services without ids (older rmw): any matched pair will do
            return bool(request_readers) and bool(response_writers)
        return any(_user_data_key(reader.get_matched_publication_data(h), "serviceid") in ids
                   for h in response_writers)

    def wait_for_service(self, timeout_sec: float | None = None) -> bool:
        """Wait until ``service_is_ready()`` (polled every 10 ms) or the timeout."""
        end = None if timeout_sec is None else time.monotonic() + timeout_sec
        while self._node.context.ok() and not self.service_is_ready():
            if end is not None and time.monotonic() >= end:
                return False
            time.sleep(WAIT_POLL_S)
        return self.service_is_ready()

    def destroy(self) -> None:
        self._node.destroy_client(self)

    def _delete(self) -> None:
        self._destroyed = True
        with self._lock:
            pending, self._pending = list(self._pending.values()), {}
        for future in pending:
            future.cancel()
        self._dds.delete()
