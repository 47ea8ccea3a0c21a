"""Malformed bytes never crash a node: fuzzing the runtime's CDR decoders.

For every message type a node subscribes to (plant: Float64MultiArray;
stabilizer/tracker: JointState, Odometry; tracker: ReducedVelocityStamped;
any node on sim time: Clock; the recorder: TrackerDiagnostics):

- valid messages round-trip bit-exactly;
- every truncation of a valid sample is refused (an exception), never
  decoded into a shorter message;
- arbitrary and mutated bytes either decode to a message of the type or
  raise an ``Exception`` (never hang, never escape as BaseException);
- the subscription's dispatch (what the executor runs) turns every decode
  failure into a counted, logged drop and never raises into spin.

(On the wire, Cyclone DDS is a first filter: its Python sertype validates
("normalizes") every sample against the type on write and on receive, and
drops structurally invalid CDR before Python sees it. What reaches the
decoder is valid CDR with bad contents -- invalid UTF-8, huge counts that
still fit, nonsense values -- or anything a buggy foreign implementation
gets past that check; the decoder is tested here against all bytes.)
"""

from __future__ import annotations

import struct

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from nh_dds_runtime.entities import Subscription
from nh_dds_runtime.interfaces import import_message

JointState = import_message("sensor_msgs/msg/JointState")
Odometry = import_message("nav_msgs/msg/Odometry")
Float64MultiArray = import_message("std_msgs/msg/Float64MultiArray")
MultiArrayDimension = import_message("std_msgs/msg/MultiArrayDimension")
ReducedVelocityStamped = import_message("nh_msgs/msg/ReducedVelocityStamped")
TrackerDiagnostics = import_message("nh_msgs/msg/TrackerDiagnostics")
Clock = import_message("rosgraph_msgs/msg/Clock")

TYPES = [JointState, Odometry, Float64MultiArray, ReducedVelocityStamped, TrackerDiagnostics,
         Clock]
FUZZ = settings(max_examples=150, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
text = st.text(st.characters(codec="utf-8", exclude_characters="\x00"), max_size=12)
u32 = st.integers(0, 2**32 - 1)
i32 = st.integers(-(2**31), 2**31 - 1)
flists = st.lists(floats, max_size=6)


def _header(msg, sec: int, nsec: int, frame: str) -> None:
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nsec
    msg.header.frame_id = frame


@st.composite
def joint_states(draw):
    m = JointState()
    _header(m, draw(i32), draw(u32), draw(text))
    m.name = draw(st.lists(text, max_size=4))
    m.position, m.velocity, m.effort = draw(flists), draw(flists), draw(flists)
    return m


@st.composite
def odometries(draw):
    m = Odometry()
    _header(m, draw(i32), draw(u32), draw(text))
    m.child_frame_id = draw(text)
    p = m.pose.pose
    p.position.x, p.position.y, p.position.z = draw(floats), draw(floats), draw(floats)
    p.orientation.z, p.orientation.w = draw(floats), draw(floats)
    m.pose.covariance = draw(st.lists(floats, min_size=36, max_size=36))
    m.twist.twist.linear.x, m.twist.twist.angular.z = draw(floats), draw(floats)
    return m


@st.composite
def multi_arrays(draw):
    m = Float64MultiArray()
    m.layout.dim = [MultiArrayDimension(label=draw(text), size=draw(u32), stride=draw(u32))
                    for _ in range(draw(st.integers(0, 3)))]
    m.layout.data_offset = draw(u32)
    m.data = draw(flists)
    return m


@st.composite
def desired_velocities(draw):
    m = ReducedVelocityStamped()
    _header(m, draw(i32), draw(u32), draw(text))
    m.system, m.law = draw(text), draw(text)
    m.status = draw(st.integers(0, 255))
    m.v_d, m.vdot_d, m.z = draw(flists), draw(flists), draw(flists)
    m.rho = draw(floats)
    m.inside_eps_ball = draw(st.booleans())
    return m


@st.composite
def diagnostics(draw):
    m = TrackerDiagnostics()
    _header(m, draw(i32), draw(u32), draw(text))
    m.law = draw(text)
    m.tracking_error, m.reduced_force, m.effort = draw(flists), draw(flists), draw(flists)
    m.f_norm, m.a_norm, m.b_norm = draw(floats), draw(floats), draw(floats)
    m.saturated, m.stale_input = draw(st.booleans()), draw(st.booleans())
    m.rejected_messages, m.stale_events, m.saturation_events = draw(u32), draw(u32), draw(u32)
    return m


@st.composite
def clocks(draw):
    m = Clock()
    m.clock.sec, m.clock.nanosec = draw(i32), draw(u32)
    return m


STRATEGIES = {JointState: joint_states(), Odometry: odometries(),
              Float64MultiArray: multi_arrays(), ReducedVelocityStamped: desired_velocities(),
              TrackerDiagnostics: diagnostics(), Clock: clocks()}

# Headers a sender could put in front: XCDR1/XCDR2, both endiannesses, and junk.
HEADERS = st.sampled_from([b"\x00\x01\x00\x00", b"\x00\x00\x00\x00", b"\x00\x06\x00\x00",
                           b"\x00\x07\x00\x00", b"\x00\x08\x00\x00", b"\x00\x09\x00\x00",
                           b"\x00\x0a\x00\x00", b"\x00\x0b\x00\x00", b"\xff\xff\x00\x00", b""])


def _decodes_or_raises(cls, data: bytes) -> bool:
    """True if ``data`` decoded to a ``cls``; False if it raised an Exception."""
    try:
        msg = cls.deserialize(data)
    except Exception:  # noqa: BLE001 - any Exception is a refusal; BaseException escapes
        return False
    assert isinstance(msg, cls)
    return True


@pytest.mark.parametrize("cls", TYPES, ids=lambda c: c.__name__)
def test_valid_messages_round_trip_and_truncations_are_refused(cls) -> None:
    @FUZZ
    @given(STRATEGIES[cls])
    def check(msg) -> None:
        data = msg.serialize()
        again = cls.deserialize(data)
        assert again.serialize() == data  # bit-exact (NaN payloads included)
        for cut in range(len(data)):
            assert not _decodes_or_raises(cls, data[:cut]), (
                f"{cls.__name__}: a {cut}-byte prefix of a {len(data)}-byte sample decoded")

    check()


@pytest.mark.parametrize("cls", TYPES, ids=lambda c: c.__name__)
def test_arbitrary_bytes_decode_or_raise(cls) -> None:
    @FUZZ
    @given(HEADERS, st.binary(max_size=300))
    def check(header: bytes, body: bytes) -> None:
        _decodes_or_raises(cls, header + body)

    check()


@pytest.mark.parametrize("cls", TYPES, ids=lambda c: c.__name__)
def test_mutated_samples_decode_or_raise(cls) -> None:
    @FUZZ
    @given(STRATEGIES[cls], st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 255)),
                                     min_size=1, max_size=6))
    def check(msg, edits) -> None:
        data = bytearray(msg.serialize())
        for pos, value in edits:
            data[pos % len(data)] = value
        # Large counts are the dangerous edit: also set a 32-bit word to a huge value.
        pos = 4 + (edits[0][0] % max(1, len(data) - 8)) // 4 * 4
        big = bytearray(data)
        big[pos:pos + 4] = struct.pack("<I", 0xFFFFFFF0)
        _decodes_or_raises(cls, bytes(data))
        _decodes_or_raises(cls, bytes(big))

    check()


class _Logger:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def warn(self, text: str) -> None:
        self.lines.append(text)


class _Node:
    def __init__(self) -> None:
        self.logger = _Logger()

    def get_logger(self) -> _Logger:
        return self.logger


def _bare_subscription(cls, callback) -> Subscription:
    """The executor-side part of a Subscription, without a DDS reader."""
    sub = object.__new__(Subscription)
    sub._node = _Node()
    sub.msg_type = cls
    sub.topic_name = "/fuzz"
    sub.callback = callback
    sub.raw = False
    sub._deserialize = cls.deserialize
    sub._with_info = False
    sub._destroyed = False
    sub.decode_errors = 0
    sub._decode_logged = -1e9
    sub._decode_suppressed = 0
    return sub


@pytest.mark.parametrize("cls", TYPES, ids=lambda c: c.__name__)
def test_dispatch_turns_decode_failures_into_counted_drops(cls) -> None:
    delivered: list = []
    sub = _bare_subscription(cls, delivered.append)

    @FUZZ
    @given(HEADERS, st.binary(max_size=200))
    def check(header: bytes, body: bytes) -> None:
        data = header + body
        before_errors, before_delivered = sub.decode_errors, len(delivered)
        ok = _decodes_or_raises(cls, data)
        sub.dispatch(data, None)  # must never raise
        if ok:
            assert len(delivered) == before_delivered + 1
            assert sub.decode_errors == before_errors
        else:
            assert len(delivered) == before_delivered
            assert sub.decode_errors == before_errors + 1

    check()
    # A valid sample still gets through after all that garbage.
    sub.dispatch(cls().serialize(), None)
    assert isinstance(delivered[-1], cls)
    if sub.decode_errors:
        lines = sub._node.logger.lines
        assert lines and f"malformed {cls.__name__} sample on /fuzz" in lines[0]
        assert len(lines) <= 2 + sub.decode_errors // 1000  # rate-limited (1/s)


@pytest.mark.parametrize("field", ["name", "position"])
def test_a_sequence_count_beyond_the_sample_is_refused_before_allocating(field: str) -> None:
    """A 60-byte JointState that declares 2**32-1 names (or doubles): refused at once by
    the count check, not after a loop of 4e9 iterations or a 32 GiB allocation."""
    import time

    js = JointState(name=["a"], position=[1.0])
    data = bytearray(js.serialize())
    # header: stamp (8) + frame_id (4 + 1, padded to 4) -> the name count at offset 4+16
    at = 4 + 8 + 8 if field == "name" else None
    if at is None:  # the position count follows the one name ("a\0", padded)
        at = 4 + 8 + 8 + 4 + 4 + 2 + 2
    assert struct.unpack_from("<I", data, at)[0] == 1
    struct.pack_into("<I", data, at, 2**32 - 1)
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="beyond the end of the sample"):
        JointState.deserialize(bytes(data))
    assert time.perf_counter() - t0 < 0.01
