"""Command line (rcl arguments.c semantics), names/remapping and parameter files."""

from __future__ import annotations

import math
import sys
import textwrap

import pytest
from nh_dds_runtime.arguments import RosArgsError, parse_ros_args, remove_ros_args
from nh_dds_runtime.names import (
    InvalidNameError,
    dds_topic_name,
    expand_topic_name,
    remap_name,
    remap_node,
)
from nh_dds_runtime.params_yaml import load_params_file


def _values(args, fqn: str) -> dict:
    return {k: o.value for k, o in args.params.for_node(fqn).items()}


def test_ros_args_scope_and_remove_ros_args() -> None:
    argv = ["prog", "--verbose", "--ros-args", "-p", "a:=1", "-r", "x:=y", "--", "extra",
            "--ros-args", "--log-level", "debug"]
    args = parse_ros_args(argv)
    assert args.non_ros_args == ["prog", "--verbose", "extra"]
    assert remove_ros_args(argv) == ["prog", "--verbose", "extra"]
    assert _values(args, "/n") == {"a": 1}
    assert args.remaps[0].match == "x" and args.remaps[0].replacement == "y"
    assert args.log_level == 10
    assert remove_ros_args(["prog", "--", "x"]) == ["prog", "--", "x"]  # outside the scope


def test_param_values_are_typed_like_rcl() -> None:
    args = parse_ros_args([
        "--ros-args",
        "-p", "i:=3", "-p", "f:=2.5", "-p", "e:=1e3", "-p", "b:=true", "-p", "y:=yes",
        "-p", "s:=hello", "-p", "q:='42'", "-p", "l:=[1, 2, 3]", "-p", "fl:=[1.0, 2.5]",
        "-p", "hex:=0x1f", "-p", "inf:=.inf", "-p", "talker:only:=7", "--param", "dotted.name:=1",
    ])
    values = _values(args, "/talker")
    assert values["i"] == 3 and isinstance(values["i"], int)
    assert values["f"] == 2.5 and values["e"] == 1000.0 and isinstance(values["e"], float)
    assert values["b"] is True and values["y"] is True
    assert values["s"] == "hello" and values["q"] == "42"
    assert values["l"] == [1, 2, 3] and values["fl"] == [1.0, 2.5]
    assert values["hex"] == 31 and math.isinf(values["inf"])
    assert values["only"] == 7 and values["dotted.name"] == 1
    assert "only" not in _values(args, "/other")


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--ros-args", "-p", "gain=2"], "malformed parameter override '-p gain=2'"),
        (["--ros-args", "-p"], "'-p' at the end of the arguments needs a value"),
        (["--ros-args", "--bogus"], "unknown ROS argument(s) ['--bogus']"),
        (["--ros-args", "-r", "a=b"], "malformed remap rule '-r a=b'"),
        (["--ros-args", "-r", "__ns:=relative"], "must be absolute"),
        (["--ros-args", "--log-level", "loud"], "'loud' is not a log level"),
        (["--ros-args", "-p", "9bad:=1"], "'9bad' is not a valid parameter name"),
        (["--ros-args", "-p", "x:={a: 1}"], "is a mapping"),
        (["--ros-args", "-p", "x:=[1, 2.5]"], "mixes element types"),
        (["--ros-args", "-p", "x:=[1, [2]]"], "containing a list element"),
        (["--ros-args", "-p", "x:="], "has no value"),
    ],
)
def test_malformed_arguments_fail_clearly(argv: list[str], needle: str) -> None:
    with pytest.raises(RosArgsError) as err:
        parse_ros_args(["prog", *argv])
    assert needle in str(err.value)


def test_unknown_ros_args_collected_when_not_strict() -> None:
    args = parse_ros_args(["--ros-args", "--bogus", "-p", "a:=1"], strict=False)
    assert args.unknown_ros_args == ["--bogus"]


def test_params_file_layouts_and_precedence(tmp_path) -> None:
    path = tmp_path / "params.yaml"
    path.write_text(textwrap.dedent("""
        /**:
          ros__parameters:
            common: 1
            gain: 0.5
        talker:
          ros__parameters:
            gain: 2.0
            limits: {effort: 10.0, velocity: {max: 3}}
            names: [a, b]
            y: 4
        /robot/talker:
          ros__parameters:
            ns_only: true
        /robot:
          /*:
            ros__parameters:
              any_in_robot: "yes"
    """))
    args = parse_ros_args(["--ros-args", "--params-file", str(path), "-p", "gain:=9.0"])
    root = _values(args, "/talker")
    assert root["common"] == 1 and root["limits.effort"] == 10.0
    assert root["limits.velocity.max"] == 3 and root["names"] == ["a", "b"]
    assert root["y"] == 4  # a key named y is a string, not YAML's boolean
    # '/**' was seen first, so the later '-p gain' (also '/**') updates it in place and
    # the node-specific entry, seen after it, still wins -- exactly rcl + rclpy.
    assert root["gain"] == 2.0
    robot = _values(args, "/robot/talker")
    assert robot["ns_only"] is True and robot["any_in_robot"] == "yes"
    assert "limits.effort" not in robot  # 'talker:' means '/talker' only
    assert _values(args, "/other")["gain"] == 9.0
    assert args.param_files == [str(path)]


@pytest.mark.parametrize(
    ("content", "needles"),
    [
        ("talker:\n  ros__parameters:\n    bad: {a: [1, {b: 2}]}\n",
         ["node /talker", "parameter 'bad.a'", "containing a dict element"]),
        ("talker:\n  ros__parameters:\n    nothing:\n",
         ["node /talker", "parameter 'nothing'", "has no value"]),
        ("talker:\n  ros__parameters:\n    a: 1\n    a: 2\n",
         ["key 'a' is given twice (lines 3 and 4)"]),
        ("talker:\n  ros__parameters:\n    mixed: [1, 2.5]\n",
         ["parameter 'mixed'", "mixes element types"]),
        ("talker:\n  gain: 1\n", ["'/talker/gain' has a value before 'ros__parameters'"]),
        ("talker: [1, 2\n", ["YAML syntax error"]),
        ("- 1\n- 2\n", ["top level must map node names"]),
    ],
)
def test_bad_params_file_fails_clearly(tmp_path, content: str, needles: list[str]) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(content)
    with pytest.raises(RosArgsError) as err:
        parse_ros_args(["--ros-args", "--params-file", str(path)])
    text = str(err.value)
    assert str(path) in text
    for needle in needles:
        assert needle in text


def test_missing_params_file() -> None:
    with pytest.raises(RosArgsError, match="--params-file /no/such.yaml: file not found"):
        parse_ros_args(["--ros-args", "--params-file", "/no/such.yaml"])


def test_load_params_file_direct(tmp_path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text("/ns/node:\n  ros__parameters:\n    rate: 500\n")
    overrides = load_params_file(path)
    assert overrides.patterns() == ["/ns/node"]
    assert overrides.for_node("/ns/node")["rate"].origin == f"--params-file {path}"


def test_topic_expansion() -> None:
    assert expand_topic_name("chatter", "talker", "/") == "/chatter"
    assert expand_topic_name("chatter", "talker", "/ns") == "/ns/chatter"
    assert expand_topic_name("/abs", "talker", "/ns") == "/abs"
    assert expand_topic_name("~/odom", "diff", "/robot") == "/robot/diff/odom"
    assert expand_topic_name("~", "diff", "/") == "/diff"
    assert expand_topic_name("{node}/x", "n", "/ns") == "/ns/n/x"
    assert dds_topic_name("/joint_states") == "rt/joint_states"
    for bad in ("", "a//b", "9abc", "a/", "~x", "a b", "{nope}"):
        with pytest.raises(InvalidNameError):
            expand_topic_name(bad, "n", "/")


def test_remapping_rules() -> None:
    local = parse_ros_args(["--ros-args", "-r", "chatter:=/conversation",
                            "-r", "other:odom:=/ignored"]).remaps
    global_ = parse_ros_args(["--ros-args", "-r", "chatter:=/global", "-r", "odom:=wheel_odom",
                              "-r", "__node:=renamed", "-r", "__ns:=/robot"]).remaps
    rules = [local, global_]
    assert remap_name("/chatter", "talker", "/", rules) == "/conversation"  # local first
    assert remap_name("/odom", "talker", "/", rules) == "/wheel_odom"
    assert remap_name("/ns/odom", "talker", "/ns", rules) == "/ns/wheel_odom"  # expanded
    assert remap_name("/unrelated", "talker", "/", rules) == "/unrelated"
    assert remap_node("talker", "/", rules) == ("renamed", "/robot")
    prefixed = parse_ros_args(["--ros-args", "-r", "listener:__node:=ear"]).remaps
    assert remap_node("talker", "/", [prefixed]) == ("talker", "/")
    assert remap_node("listener", "/", [prefixed]) == ("ear", "/")


def test_node_renaming_and_remaps_through_init(ros) -> None:
    from nh_dds_runtime.seam import Node, import_message

    ros.try_shutdown()
    ros.init(args=["prog", "--ros-args", "-r", "__node:=renamed", "-r", "__ns:=/robot",
                   "-r", "odom:=wheel/odom"])
    node = Node("talker")
    assert (node.get_name(), node.get_namespace()) == ("renamed", "/robot")
    assert node.get_fully_qualified_name() == "/robot/renamed"
    string = import_message("std_msgs/msg/String")
    assert node.create_publisher(string, "odom", 1).topic_name == "/robot/wheel/odom"
    assert node.create_publisher(string, "~/status", 1).topic_name == "/robot/renamed/status"
    local = Node("other", cli_args=["-r", "odom:=/local_odom"])
    assert local.create_publisher(string, "odom", 1).topic_name == "/local_odom"


def test_bad_arguments_at_init_leave_context_usable(ros) -> None:
    ros.try_shutdown()
    with pytest.raises(RosArgsError, match="malformed parameter override"):
        ros.init(args=["prog", "--ros-args", "-p", "oops"])
    assert not ros.ok()
    ros.init(args=["prog"])
    assert ros.ok()



# rcl_yaml_param_parser (parse.c, get_value): a quoted or !!str scalar is a string; else
# bool (y/yes/true/on ... n/no/false/off), else int when strtoll(s, &end, 0) consumes it
# all without ERANGE, else double when strtod does, else string. Empty -> "No value".
TRICKY = [
    ("1e-3", 0.001), (".5", 0.5), ("5.", 5.0), ("1_000", "1_000"), ("0x10", 16),
    ("-0x10", -16), ("010", 8), ("09", 9.0), ("0b101", "0b101"), ("0o10", "0o10"),
    ("yes", True), ("Y", True), ("on", True), ("Off", False), ("n", False),
    ("yEs", "yEs"), ("~", "~"), ("null", "null"), ("'5'", "5"), ('"1e-3"', "1e-3"),
    ("'yes'", "yes"), ("!!str 10", "10"), ("!!float 5", 5), ("1e400", "1e400"),
    ("1e-400", "1e-400"), ("0x1p3", 8.0), ("+5", 5), ("9223372036854775808", 2.0**63),
    ("2024-01-01", "2024-01-01"), ("1e", "1e"), ("0x", "0x"), (".inf", math.inf),
    ("-.Inf", -math.inf), ("inf", math.inf), ("-Infinity", -math.inf),
]


@pytest.mark.parametrize(("text", "expected"), TRICKY, ids=[t for t, _ in TRICKY])
def test_tricky_scalars_are_typed_like_rcl(text: str, expected) -> None:
    from nh_dds_runtime.params_yaml import parse_param_value

    value = parse_param_value(text, "x")
    assert type(value) is type(expected) and value == expected, (text, value)
    # ... and the same from a params file and from every reader of the project
    from nh_analysis.run_params import parse_assignment

    assert parse_assignment(f"eps:={text}")[1] == value


@pytest.mark.parametrize("text", ["nan", ".NaN", "NaN(1)"])
def test_nan_scalars(text: str) -> None:
    from nh_dds_runtime.params_yaml import parse_param_value

    assert math.isnan(parse_param_value(text, "x"))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc strtoll/strtod oracle")
@pytest.mark.parametrize("text", [t for t, _ in TRICKY if t[0] not in "'\"!"]
                         + ["1.5e+3", "-.5e-2", "+.5", "0x1.8p1", "1e-310", "5e-324", "0.0e-999",
                            "00", "-0", "0x7fffffffffffffff", "0x8000000000000000", "1__0"])
def test_plain_scalars_match_libc(text: str) -> None:
    """rcl's get_value on this machine's libc (strtoll, then strtod, checking errno and end)."""
    import ctypes
    import ctypes.util

    from nh_dds_runtime.params_yaml import rcl_scalar

    libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
    libc.strtoll.restype = ctypes.c_longlong
    libc.strtoll.argtypes = [ctypes.c_char_p, ctypes.POINTER(ctypes.c_char_p), ctypes.c_int]
    libc.strtod.restype = ctypes.c_double
    libc.strtod.argtypes = [ctypes.c_char_p, ctypes.POINTER(ctypes.c_char_p)]
    buf = ctypes.create_string_buffer(text.encode())
    end = ctypes.c_char_p()

    def parsed(fn, *extra):
        ctypes.set_errno(0)
        value = fn(buf, ctypes.byref(end), *extra)
        consumed = ctypes.cast(end, ctypes.c_void_p).value - ctypes.addressof(buf)
        return value if ctypes.get_errno() == 0 and consumed == len(text) > 0 else None

    got = rcl_scalar(text)
    if isinstance(got, bool):
        return  # the bool words come first in rcl (not numbers anyway)
    oracle = parsed(libc.strtoll, 0)
    if oracle is None and text.lstrip("+-") not in (".inf", ".Inf", ".INF", ".nan", ".NaN"):
        oracle = parsed(libc.strtod)
    if oracle is None:
        assert isinstance(got, str) or text.lstrip("+-").startswith("."), (text, got)
        return
    assert type(got) is type(oracle), (text, got, oracle)
    assert got == oracle or (math.isnan(got) and math.isnan(oracle)), (text, got, oracle)
