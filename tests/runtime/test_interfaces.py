"""Message classes: construction like rclpy, and CDR bytes identical to rosbags'."""

from __future__ import annotations

import pickle
from typing import Any

import numpy as np
import pytest
from cyclonedds.idl import IdlStruct
from hypothesis import given, settings
from hypothesis import strategies as st
from msg_values import EXTRA_TYPES, USED_TYPES, build
from nh_dds_runtime.interfaces import (
    InterfaceError,
    _build_field,
    definition_text,
    import_message,
    type_hash,
    typestore,
)
from rosbags.interfaces import Nodetype

ALL_TYPES = USED_TYPES + EXTRA_TYPES


def _machine_bytes(msg: object) -> bytes:
    """What cyclonedds' own (generic) serializer produces for the same sample."""
    return IdlStruct.serialize(msg, use_version_2=False)


@pytest.mark.parametrize("typename", ALL_TYPES)
@pytest.mark.parametrize("mode", ["random", "empty", "long"])
def test_cdr_bytes_equal_rosbags(typename: str, mode: str) -> None:
    store = typestore()
    seeds = range(4) if mode == "random" else range(1)
    for seed in seeds:
        ours, ref = build(typename, np.random.default_rng(seed), mode)
        data = ours.serialize()
        expected = bytes(store.serialize_cdr(ref, typename))
        assert data[:4] == b"\x00\x01\x00\x00"  # XCDR1 little endian, final
        assert data == expected, f"{typename} seed {seed}"
        assert _machine_bytes(ours) == expected
        back = type(ours).deserialize(data)
        assert back == ours
        # and rosbags reads our bytes back to the same values
        assert bytes(store.serialize_cdr(store.deserialize_cdr(data, typename), typename)) == data


def test_non_ascii_strings_round_trip() -> None:
    string = import_message("std_msgs/msg/String")
    text = "Grüße, 日本語, emoji 🚀, Ω≈ç√"
    msg = string(data=text)
    data = msg.serialize()
    store = typestore()
    assert data == bytes(store.serialize_cdr(store.types["std_msgs/msg/String"](data=text),
                                             "std_msgs/msg/String"))
    assert string.deserialize(data).data == text


finite = st.floats(allow_nan=False, width=64)


@settings(max_examples=60, deadline=None)
@given(
    sec=st.integers(-(2**31), 2**31 - 1),
    nanosec=st.integers(0, 2**32 - 1),
    frame=st.text(max_size=20),
    names=st.lists(st.text(max_size=8), max_size=6),
    values=st.lists(finite, max_size=40),
)
def test_joint_state_property(sec: int, nanosec: int, frame: str, names: list[str],
                              values: list[float]) -> None:
    js = import_message("sensor_msgs/msg/JointState")
    store = typestore()
    ours = js(name=names, position=values, velocity=values[::-1], effort=values[:3])
    ours.header.stamp.sec, ours.header.stamp.nanosec, ours.header.frame_id = sec, nanosec, frame
    ref_cls = store.types["sensor_msgs/msg/JointState"]
    header = store.types["std_msgs/msg/Header"](
        stamp=store.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
        frame_id=frame,
    )
    arr = np.array
    ref = ref_cls(header=header, name=names, position=arr(values, dtype=np.float64),
                  velocity=arr(values[::-1], dtype=np.float64),
                  effort=arr(values[:3], dtype=np.float64))
    data = ours.serialize()
    assert data == bytes(store.serialize_cdr(ref, "sensor_msgs/msg/JointState"))
    assert js.deserialize(data) == ours


def test_construction_defaults_and_constants() -> None:
    js = import_message("sensor_msgs/msg/JointState")()
    assert js.name == [] and js.position == [] and js.header.frame_id == ""
    assert js.header.stamp.sec == 0
    odom = import_message("nav_msgs/msg/Odometry")()
    assert odom.pose.pose.orientation.w == 1.0  # geometry_msgs/Quaternion default
    assert len(odom.pose.covariance) == 36 and all(c == 0.0 for c in odom.pose.covariance)
    rvs = import_message("nh_msgs/msg/ReducedVelocityStamped")
    assert (rvs.STATUS_OK, rvs.STATUS_SINGULAR, rvs.STATUS_INVALID_STATE) == (0, 1, 2)
    from nh_kinematic_stabilizer import sampled  # the ROS-free core uses the same values

    assert (sampled.STATUS_OK, sampled.STATUS_SINGULAR, sampled.STATUS_INVALID_STATE) == (
        rvs.STATUS_OK, rvs.STATUS_SINGULAR, rvs.STATUS_INVALID_STATE)
    assert rvs().status == rvs.STATUS_OK
    nav = import_message("sensor_msgs/msg/NavSatStatus")
    assert nav.STATUS_NO_FIX == -1 and nav().status == -2  # .msg default
    assert import_message("sensor_msgs/JointState") is type(js)  # short name, cached class


def test_dds_type_names_and_module() -> None:
    js = import_message("sensor_msgs/msg/JointState")
    assert js.__idl__.idl_transformed_typename == "sensor_msgs::msg::dds_::JointState_"
    assert js.__idl_annotations__["extensibility"] == "final"
    assert js.__idl__.keyless
    assert js.__module__ == "sensor_msgs.msg" and js.__name__ == "JointState"
    rvs = import_message("nh_msgs/msg/ReducedVelocityStamped")
    assert rvs.__idl__.idl_transformed_typename == "nh_msgs::msg::dds_::ReducedVelocityStamped_"


def test_arrays_accept_lists_tuples_numpy() -> None:
    fma = import_message("std_msgs/msg/Float64MultiArray")
    m = fma(data=np.array([1.0, 2.5]))
    assert m.data == [1.0, 2.5] and np.asarray(m.data).dtype == np.float64
    m.data = (3, 4)
    assert m.data == [3.0, 4.0]
    m.data = np.arange(3)  # integer array into float64[] converts
    assert m.data == [0.0, 1.0, 2.0] and all(isinstance(v, float) for v in m.data)
    source = [1.0, 2.0]
    m.data = source
    source.append(3.0)
    assert m.data == [1.0, 2.0]  # copied on assignment, like rclpy
    pose = import_message("geometry_msgs/msg/PoseWithCovariance")()
    pose.covariance = np.eye(6).ravel()
    assert pose.covariance[0] == 1.0 and pose.covariance[1] == 0.0


def test_assignment_is_checked() -> None:
    js = import_message("sensor_msgs/msg/JointState")()
    with pytest.raises(AttributeError, match="no field 'postion'"):
        js.postion = [1.0]
    with pytest.raises(TypeError, match="position must be a sequence"):
        js.position = "1.0"
    with pytest.raises(TypeError, match="frame_id must be a str"):
        js.header.frame_id = 5
    with pytest.raises(TypeError, match="must be a std_msgs/msg/Header"):
        js.header = "x"
    with pytest.raises(TypeError, match="numpy array of dtype <U1"):
        js.position = np.array(["a"])
    cov = import_message("geometry_msgs/msg/PoseWithCovariance")()
    with pytest.raises(ValueError, match="exactly 36 elements"):
        cov.covariance = [0.0] * 35
    t = import_message("builtin_interfaces/msg/Time")()
    with pytest.raises(ValueError, match="out of range for uint32"):
        t.nanosec = -1
    with pytest.raises(TypeError, match="no field"):
        import_message("std_msgs/msg/String")(text="x")


def _assignment_candidates(field: Any) -> list[Any]:
    """Values to assign to a field: of its fast kinds and just beside them."""
    values: list[Any] = [1.5, 2, True, np.float64(0.25), np.bool_(True), np.int32(3), "s",
                         "x" * 300, -1, 2**31, 2**32, 2**63, -(2**63) - 1, 255, 256, -129,
                         None, (1.0, 2.0), np.zeros(3)]
    fast = field.fast
    if isinstance(fast, tuple) and fast[0] == 1:  # a list field: right and wrong lengths
        length, bound = fast[1], fast[2]
        for n in {0, 1, 3, max(length, 0), length + 1, bound, bound + 1} - {-1}:
            values += [[0.5] * n, [1] * n, ["a"] * n]
    if isinstance(fast, type) and hasattr(fast, "_FIELDS"):  # a message field
        values += [fast(), import_message("std_msgs/msg/Empty")()]
    return values


@pytest.mark.parametrize("typename", ALL_TYPES)
def test_assignment_fast_path_stores_what_the_converter_would(typename: str) -> None:
    """What a field's converter keeps or merely copies is stored without it
    (Message._FAST: in C where _cdr is built, the plain types in Python otherwise): for
    every field, an assignment must store (or refuse) exactly what the converter does --
    exact types, numpy scalars, ints in and beyond range, bools, strings, lists of the
    right and wrong lengths -- and a list is stored as a copy, as the converter does."""
    cls = import_message(typename)
    checked = 0
    for field in cls._FIELDS:
        if field.name not in cls._FAST:
            continue
        for value in _assignment_candidates(field):
            msg = cls()
            try:
                expected = field.convert(value)
            except (TypeError, ValueError) as exc:
                with pytest.raises(type(exc)):
                    setattr(msg, field.name, value)
                continue
            setattr(msg, field.name, value)
            stored = getattr(msg, field.name)
            assert type(stored) is type(expected), (field.name, value)
            if isinstance(expected, list):
                assert stored == expected and stored is not value, (field.name, value)
            elif hasattr(expected, "_FIELDS"):
                assert stored is value, (field.name, value)
            else:
                assert stored == expected or stored != stored, (field.name, value)
            checked += 1
    assert checked or not cls._FAST


def test_assignment_fast_path_covers_only_what_converters_keep() -> None:
    diag = import_message("nh_msgs/msg/TrackerDiagnostics")
    fast = diag._FAST
    assert {k: v for k, v in fast.items() if isinstance(v, type)} == {
        "header": import_message("std_msgs/msg/Header"), "law": str, "f_norm": float,
        "a_norm": float, "b_norm": float, "saturated": bool, "stale_input": bool}
    # a bounded string keeps its length check; an int is fast only in its range
    bounded = _build_field("p/msg/T", "name", (Nodetype.BASE, ("string", 10)), None)
    assert bounded.fast is None and bounded.ros_type == "string<=10"
    assert _build_field("p/msg/T", "n", (Nodetype.BASE, ("uint8", 0)), None).fast == (0, 0, 255)
    assert _build_field("p/msg/T", "n", (Nodetype.BASE, ("uint64", 0)), None).fast == (
        0, 0, 2**63 - 1)  # beyond int64: the converter checks
    seq = (Nodetype.SEQUENCE, ((Nodetype.BASE, ("float64", 0)), 4))
    assert _build_field("p/msg/T", "v", seq, None).fast == (1, -1, 4)
    arr = (Nodetype.ARRAY, ((Nodetype.BASE, ("float64", 0)), 9))
    assert _build_field("p/msg/T", "m", arr, None).fast == (1, 9, 0)
    assert "points" not in import_message("geometry_msgs/msg/Polygon")._FAST  # elements checked


def test_message_base_stores_fast_values_and_hands_the_rest_on() -> None:
    """MessageBase's contract (_cdr.c) on a class of its own: what _FAST accepts is
    stored (a list as a copy); anything else, at every edge, goes to _store_checked."""
    from nh_dds_runtime import codec

    handed: list[tuple[str, Any]] = []

    class Probe(codec.MESSAGE_BASE):
        __slots__ = ("f", "i", "seq", "arr", "other")
        _FAST = {"f": float, "i": (0, -5, 7), "seq": (1, -1, 3), "arr": (1, 2, 0)}

        def _store_checked(self, name: str, value: Any) -> None:
            handed.append((name, value))

        if codec.MESSAGE_BASE is object:
            def __setattr__(self, name: str, value: Any) -> None:
                if type(value) is self._FAST.get(name):
                    return object.__setattr__(self, name, value)
                self._store_checked(name, value)

    p = Probe()
    fast = [("f", 1.5), ("i", -5), ("i", 7), ("seq", []), ("seq", [1.0, 2.0, 3.0]),
            ("arr", [1, 2])]
    slow = [("f", 1), ("i", -6), ("i", 8), ("i", 2**70), ("i", True), ("i", 1.0),
            ("seq", [1.0] * 4), ("seq", (1.0,)), ("arr", [1]), ("arr", [1, 2, 3]),
            ("other", 1.5)]
    for name, value in fast:
        handed.clear()
        setattr(p, name, value)
        if codec.COMPILED or isinstance(value, float):
            assert not handed and getattr(p, name) == value, (name, value)
            assert not isinstance(value, list) or getattr(p, name) is not value
        else:  # the Python fallback stores only the plain types itself
            assert handed == [(name, value)]
    for name, value in slow:
        handed.clear()
        setattr(p, name, value)
        assert handed == [(name, value)], (name, value)


def test_message_classes_store_in_c_where_the_codec_is_compiled() -> None:
    from nh_dds_runtime import codec

    cls = import_message("geometry_msgs/msg/Point")
    assert issubclass(cls, codec.MESSAGE_BASE)
    assert (codec.MESSAGE_BASE is not object) == codec.COMPILED
    p = cls()
    codec.store_field(p, "x", "past the checks")  # the in-place edit the codec tests use
    assert p.x == "past the checks"
    del p.x
    with pytest.raises(AttributeError):
        p.x  # noqa: B018


def test_in_place_mutation_breaking_fixed_length_is_caught_on_serialize() -> None:
    cov = import_message("geometry_msgs/msg/PoseWithCovariance")()
    cov.covariance.append(1.0)
    with pytest.raises(ValueError, match="must have 36 elements"):
        cov.serialize()


def test_pickle_and_repr() -> None:
    js = import_message("sensor_msgs/msg/JointState")(name=["a"], position=[1.0])
    assert pickle.loads(pickle.dumps(js)) == js
    assert repr(js).startswith("sensor_msgs.msg.JointState(header=std_msgs.msg.Header(")
    assert js.get_fields_and_field_types()["position"] == "float64[]"


def _uses_char(name: str, seen: set | None = None) -> bool:
    seen = set() if seen is None else seen
    seen.add(name)
    for _, (kind, spec) in typestore().fielddefs[name][1]:
        inner = spec[0] if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE) else (kind, spec)
        if inner[0] == Nodetype.BASE and inner[1][0] == "char":
            return True
        if inner[0] == Nodetype.NAME and inner[1] not in seen and _uses_char(inner[1], seen):
            return True
    return False


def test_type_hash_matches_rosbags_except_char() -> None:
    """rosbags hashes ``char`` as FIELD_TYPE_CHAR (13), rosidl as uint8 (3): that is the
    only difference (Jazzy values, from rosidl's <Type>.json files, below)."""
    for name in ALL_TYPES:
        assert type_hash(name).startswith("RIHS01_") and len(type_hash(name)) == 7 + 64
        if not _uses_char(name):
            assert type_hash(name) == typestore().hash_rihs01(name), name
    assert _uses_char("rmw_dds_common/msg/ParticipantEntitiesInfo")
    assert type_hash("sensor_msgs/msg/JointState") == (
        "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e"
    )
    assert type_hash("rmw_dds_common/msg/ParticipantEntitiesInfo") == (
        "RIHS01_91a0593bacdcc50ea9bdcf849a938b128412cc1ea821245c663bcd26f83c295e"
    )
    assert type_hash("rmw_dds_common/msg/Gid") == (
        "RIHS01_ab6f21cfbb0a6dbb837161e1110c2051a2850ed9f9c53944d7115d9bcebedf71"
    )


def message_definition_text(name: str) -> str:
    """The recorder's schema: rosbag2 layout (bag package) over the runtime's .msg texts."""
    from nh_bag.message_definition import message_definition_text as assemble

    return assemble(name, typestore(), definition_text)


def test_message_definition_text_layout() -> None:
    text = message_definition_text("nh_msgs/msg/ReducedVelocityStamped")
    blocks = text.split("\n" + "=" * 80 + "\n")
    assert blocks[0].startswith("# Desired reduced velocity")  # the .msg verbatim
    assert "uint8 STATUS_OK = 0" in blocks[0]
    assert [b.splitlines()[0] for b in blocks[1:]] == [
        "MSG: std_msgs/Header",
        "MSG: builtin_interfaces/Time",
    ]
    odom = message_definition_text("nav_msgs/msg/Odometry").split("\n" + "=" * 80 + "\n")
    heads = [b.splitlines()[0] for b in odom[1:]]
    # depth-first over sorted dependencies, each type once
    assert heads == [
        "MSG: geometry_msgs/PoseWithCovariance",
        "MSG: geometry_msgs/Pose",
        "MSG: geometry_msgs/Point",
        "MSG: geometry_msgs/Quaternion",
        "MSG: geometry_msgs/TwistWithCovariance",
        "MSG: geometry_msgs/Twist",
        "MSG: geometry_msgs/Vector3",
        "MSG: std_msgs/Header",
        "MSG: builtin_interfaces/Time",
    ]
    assert "float64 w 1" in odom[4]
    assert odom[0].splitlines() == [
        "std_msgs/Header header",
        "string child_frame_id",
        "geometry_msgs/PoseWithCovariance pose",
        "geometry_msgs/TwistWithCovariance twist",
    ]


def test_project_interface_from_interface_path(tmp_path, monkeypatch) -> None:
    pkg = tmp_path / "nh_test_msgs" / "msg"
    pkg.mkdir(parents=True)
    (pkg / "Sample.msg").write_text(
        "int8 MODE_A = -3\n"
        "string<=8 tag\n"
        "bool[3] flags\n"
        "int32[<=4] small\n"
        "string[] words\n"
        "Part[2] parts\n"
        "float32 gain 1.5\n"
        "uint8[] blob\n"
    )
    (pkg / "Part.msg").write_text("uint16 id\nstring label \"hi\"\n")
    monkeypatch.setenv("NH_INTERFACE_PATH", str(tmp_path))
    sample = import_message("nh_test_msgs/msg/Sample")
    m = sample()
    assert sample.MODE_A == -3 and m.gain == 1.5 and m.flags == [False] * 3
    assert m.parts[0].label == "hi"
    with pytest.raises(ValueError, match="longer than its bound 8"):
        m.tag = "123456789"
    with pytest.raises(ValueError, match="more than its bound 4"):
        m.small = [1, 2, 3, 4, 5]
    m.tag, m.small, m.words, m.blob = "abc", [-1, 7], ["x", "yé"], bytes([1, 2, 255])
    m.parts[1].id = 65535
    store = typestore()
    data = m.serialize()
    assert data == _machine_bytes(m)
    ref = store.deserialize_cdr(data, "nh_test_msgs/msg/Sample")
    assert list(ref.blob) == [1, 2, 255] and ref.parts[1].id == 65535
    assert bytes(store.serialize_cdr(ref, "nh_test_msgs/msg/Sample")) == data
    assert sample.deserialize(data) == m


def test_missing_dependency_names_type_and_file(tmp_path, monkeypatch) -> None:
    pkg = tmp_path / "broken_msgs" / "msg"
    pkg.mkdir(parents=True)
    bad = pkg / "Broken.msg"
    bad.write_text("float64 x\nfoo_msgs/Bar y\n")
    monkeypatch.setenv("NH_INTERFACE_PATH", str(tmp_path))
    with pytest.raises(InterfaceError) as err:
        import_message("broken_msgs/msg/Broken")
    text = str(err.value)
    assert "foo_msgs/Bar" in text and str(bad) in text and "field 'y'" in text
    with pytest.raises(InterfaceError, match="unknown message type 'nope_msgs/msg/Nope'"):
        import_message("nope_msgs/msg/Nope")
    with pytest.raises(InterfaceError, match="not a message type name"):
        import_message("JointState")


@pytest.mark.parametrize("typename", USED_TYPES)
def test_definition_text_decodes_our_bytes_with_mcap_ros2(typename: str) -> None:
    """The schema text is what rosbag2 readers expect: mcap_ros2 decodes our CDR with it."""
    from mcap_ros2._dynamic import generate_dynamic

    ours, _ = build(typename, np.random.default_rng(7))
    decoders = generate_dynamic(typename, message_definition_text(typename))
    decoded = decoders[typename](ours.serialize())

    def same(ns, msg) -> None:
        for name in msg.get_fields_and_field_types():
            a, b = getattr(ns, name), getattr(msg, name)
            if hasattr(b, "get_fields_and_field_types"):
                same(a, b)
            elif isinstance(b, list) and b and hasattr(b[0], "get_fields_and_field_types"):
                for x, y in zip(a, b, strict=True):
                    same(x, y)
            else:
                assert list(a) == b if isinstance(b, list) else a == b, name

    same(decoded, ours)
