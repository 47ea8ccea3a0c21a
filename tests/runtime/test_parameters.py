"""Node parameters: rclpy's declare/override rules, types and errors."""

from __future__ import annotations

import pytest
from nh_dds_runtime.parameters import (
    FloatingPointRange,
    InvalidParameterTypeException,
    InvalidParameterValueException,
    Parameter,
    ParameterAlreadyDeclaredException,
    ParameterDescriptor,
    ParameterNotDeclaredException,
    ParameterUninitializedException,
)
from nh_dds_runtime.seam import Node


def _node(ros, args: list[str], name: str = "tuner", **kwargs):
    ros.try_shutdown()
    ros.init(args=["prog", "--ros-args", *args])
    return Node(name, **kwargs)


def test_overrides_apply_only_to_declared_parameters(ros) -> None:
    node = _node(ros, ["-p", "gain:=3.5", "-p", "undeclared:=1", "-p", "names:=[a, b]"])
    assert node.declare_parameter("gain", 1.0).value == 3.5
    assert node.declare_parameter("names", ["x"]).value == ["a", "b"]
    assert node.declare_parameter("other", 7).value == 7
    assert not node.has_parameter("undeclared")
    with pytest.raises(ParameterNotDeclaredException):
        node.get_parameter("undeclared")
    assert node.get_parameter("gain").type_ == Parameter.Type.DOUBLE
    with pytest.raises(ParameterAlreadyDeclaredException):
        node.declare_parameter("gain", 2.0)


def test_type_mismatch_names_parameter_types_and_origin(ros) -> None:
    node = _node(ros, ["-p", "gain:=fast"])
    with pytest.raises(InvalidParameterTypeException) as err:
        node.declare_parameter("gain", 1.0)
    text = str(err.value)
    assert "'gain'" in text and "'STRING'" in text and "DOUBLE" in text
    assert "/tuner" in text and "-p gain:=fast" in text


def test_int_override_accepted_for_float_parameter(ros) -> None:
    node = _node(ros, ["-p", "gain:=2", "-p", "gains:=[1, 2]"])
    value = node.declare_parameter("gain", 1.0).value
    assert value == 2.0 and isinstance(value, float)
    assert node.declare_parameter("gains", [0.5]).value == [1.0, 2.0]
    # but not the other way round: a float for an int parameter is an error
    node2 = _node(ros, ["-p", "count:=2.5"], name="counter")
    with pytest.raises(InvalidParameterTypeException):
        node2.declare_parameter("count", 1)


def test_params_file_override_type_error_names_file(ros, tmp_path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text("tuner:\n  ros__parameters:\n    rate: [1, 2]\n")
    node = _node(ros, ["--params-file", str(path)])
    with pytest.raises(InvalidParameterTypeException) as err:
        node.declare_parameter("rate", 500)
    assert str(path) in str(err.value) and "INTEGER_ARRAY" in str(err.value)


def test_parameter_overrides_argument_and_auto_declare(ros) -> None:
    node = _node(ros, ["-p", "a:=1"], parameter_overrides=[Parameter("a", value=5),
                                                            Parameter("b", value="x")],
                 automatically_declare_parameters_from_overrides=True)
    assert node.get_parameter("a").value == 5  # constructor overrides win over the CLI
    assert node.get_parameter("b").value == "x"


def test_use_sim_time_declared_and_set(ros) -> None:
    node = _node(ros, [])
    assert node.get_parameter("use_sim_time").value is False
    assert not node.get_clock().ros_time_is_active
    result = node.set_parameters([Parameter("use_sim_time", value=True)])[0]
    assert result.successful and node.get_clock().ros_time_is_active
    assert node.get_clock().now().nanoseconds == 0  # no /clock received yet
    bad = node.set_parameters([Parameter("use_sim_time", value="yes")])[0]
    assert not bad.successful


def test_static_typing_ranges_and_read_only(ros) -> None:
    node = _node(ros, [])
    node.declare_parameter("mode", Parameter.Type.STRING)
    with pytest.raises(ParameterUninitializedException):
        node.get_parameter("mode")
    desc = ParameterDescriptor(
        floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1.0, step=0.0)])
    with pytest.raises(InvalidParameterValueException, match="out of range"):
        node.declare_parameter("ratio", 2.0, desc)
    ro = node.declare_parameter("fixed", 1, ParameterDescriptor(read_only=True))
    assert ro.value == 1
    assert not node.set_parameters([Parameter("fixed", value=2)])[0].successful
    dyn = node.declare_parameter("anything", 1, ParameterDescriptor(dynamic_typing=True))
    assert dyn.value == 1
    assert node.set_parameters([Parameter("anything", value="now a string")])[0].successful
    assert not node.set_parameters([Parameter("mode", value=3)])[0].successful
    prefixed = node.declare_parameters("limits", [("effort", 10.0), ("velocity", 2.0)])
    assert [p.name for p in prefixed] == ["limits.effort", "limits.velocity"]
    assert set(node.get_parameters_by_prefix("limits")) == {"effort", "velocity"}


def test_on_set_callback_can_reject(ros) -> None:
    from nh_dds_runtime.parameters import SetParametersResult

    node = _node(ros, [])
    node.declare_parameter("gain", 1.0)
    node.add_on_set_parameters_callback(
        lambda params: SetParametersResult(successful=all(p.value > 0 for p in params),
                                           reason="must be > 0"))
    assert node.set_parameters([Parameter("gain", value=2.0)])[0].successful
    result = node.set_parameters([Parameter("gain", value=-1.0)])[0]
    assert not result.successful and result.reason == "must be > 0"
    assert node.get_parameter("gain").value == 2.0


def test_parameter_value_message(ros) -> None:
    node = _node(ros, ["-p", "gains:=[1.5, 2.5]"])
    value = node.declare_parameter("gains", [0.0]).get_parameter_value()
    assert value.type == Parameter.Type.DOUBLE_ARRAY.value
    assert value.double_array_value == [1.5, 2.5]
    assert Parameter("flag", value=True).to_parameter_msg().value.bool_value is True
