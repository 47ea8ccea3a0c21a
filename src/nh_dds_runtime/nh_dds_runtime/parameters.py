"""Node parameters with rclpy's declare/override/type rules.

Overrides (command line, parameter files, ``parameter_overrides=``) only take effect
for declared parameters; a parameter's type is fixed by its default unless the
descriptor asks for dynamic typing, and an override of another type is rejected with
:class:`InvalidParameterTypeException` naming the node, parameter, both types and
where the override came from.

Descriptors, ranges and set results are the rcl_interfaces messages themselves
(``ParameterDescriptor``, ``FloatingPointRange``, ``IntegerRange``,
``SetParametersResult``), as in rclpy: the parameter services send them as they are.
Every declaration and every successful set is reported to ``on_change`` (the node
publishes it on ``/parameter_events``).

Deviation (deliberate, pragmatic): an integer value for a DOUBLE (or DOUBLE_ARRAY)
parameter is accepted and converted to float, so ``-p gain:=2`` works for
``declare_parameter('gain', 1.0)``; rclpy would reject it.

Size: one module because it is rclpy's parameter semantics in one place: the exception
types, ``Parameter`` and the ``ParameterStore`` whose declare, override and set rules
raise them (its longest methods, ``declare_parameters`` and ``set_parameters_atomically``,
follow rclpy's control flow step by step); the YAML and ``-p`` reading is already apart
(``params_yaml``) and so are the parameter services (``parameter_service``).
"""

from __future__ import annotations

import array
import math
import warnings
from collections.abc import Callable, Sequence
from enum import Enum
from typing import Any

from .interfaces import import_message
from .params_yaml import ParamOverride

__all__ = [
    "FloatingPointRange",
    "IntegerRange",
    "InvalidParameterException",
    "InvalidParameterTypeException",
    "InvalidParameterValueException",
    "Parameter",
    "ParameterAlreadyDeclaredException",
    "ParameterDescriptor",
    "ParameterException",
    "ParameterImmutableException",
    "ParameterNotDeclaredException",
    "ParameterStore",
    "ParameterUninitializedException",
    "SetParametersResult",
]

PARAMETER_SEPARATOR_STRING = "."


class ParameterException(Exception):
    """Base of parameter errors (same message shape as rclpy: ``<msg>: <params>``)."""

    def __init__(self, error_msg: str, parameters: str | list[str]) -> None:
        Exception.__init__(self, f"{error_msg}: {parameters}")


class ParameterNotDeclaredException(ParameterException):
    def __init__(self, parameters: str | list[str]) -> None:
        super().__init__("Invalid access to undeclared parameter(s)", parameters)


class ParameterAlreadyDeclaredException(ParameterException):
    def __init__(self, parameters: str | list[str]) -> None:
        super().__init__("Parameter(s) already declared", parameters)


class InvalidParameterException(ParameterException):
    def __init__(self, parameter_name: str) -> None:
        super().__init__("Invalid parameter name", parameter_name)


class InvalidParameterTypeException(ParameterException):
    """A value whose type differs from the declared one (e.g. a string for a float)."""

    def __init__(self, desired_parameter: Parameter, expected_type: Any, detail: str = "") -> None:
        expected = getattr(expected_type, "name", expected_type)
        given = Parameter.Type.from_parameter_value(desired_parameter.value).name
        msg = (
            f"Trying to set parameter '{desired_parameter.name}' to "
            f"'{desired_parameter.value!r}' of type '{given}', expecting type '{expected}'"
        )
        super().__init__(msg + (f" ({detail})" if detail else ""), desired_parameter.name)


class InvalidParameterValueException(ParameterException):
    def __init__(self, parameter: str, value: Any, reason: str) -> None:
        super().__init__(f"Invalid parameter value ({value}) for parameter. Reason: {reason}",
                         parameter)


class ParameterImmutableException(ParameterException):
    def __init__(self, parameter_name: str) -> None:
        super().__init__("Attempted to modify read-only parameter", parameter_name)


class ParameterUninitializedException(ParameterException):
    def __init__(self, parameter_name: str) -> None:
        super().__init__(f"The parameter '{parameter_name}' is not initialized", parameter_name)


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


class Parameter:
    """A named, typed parameter value (rclpy.parameter.Parameter)."""

    class Type(Enum):
        NOT_SET = 0
        BOOL = 1
        INTEGER = 2
        DOUBLE = 3
        STRING = 4
        BYTE_ARRAY = 5
        BOOL_ARRAY = 6
        INTEGER_ARRAY = 7
        DOUBLE_ARRAY = 8
        STRING_ARRAY = 9

        @classmethod
        def from_parameter_value(cls, value: Any) -> Parameter.Type:
            if value is None:
                return cls.NOT_SET
            if isinstance(value, bool):
                return cls.BOOL
            if isinstance(value, int):
                return cls.INTEGER
            if isinstance(value, float):
                return cls.DOUBLE
            if isinstance(value, str):
                return cls.STRING
            if isinstance(value, bytes):
                return cls.BYTE_ARRAY
            if isinstance(value, (list, tuple, array.array)):
                if all(isinstance(v, bytes) for v in value):
                    return cls.BYTE_ARRAY
                if all(isinstance(v, bool) for v in value):
                    return cls.BOOL_ARRAY
                if all(_is_int(v) for v in value):
                    return cls.INTEGER_ARRAY
                if all(isinstance(v, float) for v in value):
                    return cls.DOUBLE_ARRAY
                if all(isinstance(v, str) for v in value):
                    return cls.STRING_ARRAY
                raise TypeError(
                    f"The given value is not a list of one of the allowed types '{value}'."
                )
            raise TypeError(f"The given value is not one of the allowed types '{value}'.")

        def check(self, value: Any) -> bool:
            try:
                return Parameter.Type.from_parameter_value(value) == self or (
                    self.name.endswith("_ARRAY") and isinstance(value, (list, tuple)) and not value
                )
            except TypeError:
                return False

    def __init__(self, name: str, type_: Parameter.Type | None = None, value: Any = None) -> None:
        if type_ is None:
            type_ = Parameter.Type.from_parameter_value(value)
        if not isinstance(type_, Parameter.Type):
            raise TypeError("type must be an instance of Parameter.Type")
        if not type_.check(value):
            raise ValueError(f"Type '{type_}' and value '{value}' do not agree")
        if isinstance(value, (tuple, array.array)):
            value = list(value)
        self._name = name
        self._type_ = type_
        self._value = value

    @property
    def name(self) -> str:
        return self._name

    @property
    def type_(self) -> Parameter.Type:
        return self._type_

    @property
    def value(self) -> Any:
        return self._value

    _VALUE_FIELDS = {
        "BOOL": "bool_value", "INTEGER": "integer_value", "DOUBLE": "double_value",
        "STRING": "string_value", "BYTE_ARRAY": "byte_array_value",
        "BOOL_ARRAY": "bool_array_value", "INTEGER_ARRAY": "integer_array_value",
        "DOUBLE_ARRAY": "double_array_value", "STRING_ARRAY": "string_array_value",
    }

    @classmethod
    def from_parameter_msg(cls, param_msg: Any) -> Parameter:
        """An rcl_interfaces/msg/Parameter message -> Parameter."""
        type_ = Parameter.Type(param_msg.value.type)
        return cls(param_msg.name, type_, parameter_value_to_python(param_msg.value))

    def get_parameter_value(self) -> Any:
        """The value as an rcl_interfaces/msg/ParameterValue message (as rclpy)."""
        msg = import_message("rcl_interfaces/msg/ParameterValue")(type=self._type_.value)
        field = self._VALUE_FIELDS.get(self._type_.name)
        if field is not None:
            value = self._value
            if self._type_ == Parameter.Type.BYTE_ARRAY:
                value = [b[0] if isinstance(b, bytes) else b for b in (value or [])]
            setattr(msg, field, value)
        return msg

    def to_parameter_msg(self) -> Any:
        return import_message("rcl_interfaces/msg/Parameter")(
            name=self._name, value=self.get_parameter_value()
        )

    def __repr__(self) -> str:
        return f"Parameter(name={self._name!r}, type={self._type_.name}, value={self._value!r})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Parameter):
            return NotImplemented
        return (self._name, self._type_, self._value) == (other._name, other._type_, other._value)

    __hash__ = None  # type: ignore[assignment]


def parameter_value_to_python(value: Any) -> Any:
    """The Python value of an rcl_interfaces/msg/ParameterValue (None when NOT_SET)."""
    try:
        type_ = Parameter.Type(value.type)
    except ValueError:
        raise RuntimeError(f"unexpected parameter type {value.type}") from None
    field = Parameter._VALUE_FIELDS.get(type_.name)
    if field is None:
        return None
    result = getattr(value, field)
    if type_ == Parameter.Type.BYTE_ARRAY:
        return [bytes([b]) for b in result]  # rclpy's BYTE_ARRAY values are 1-byte bytes
    return list(result) if isinstance(result, list) else result


FloatingPointRange = import_message("rcl_interfaces/msg/FloatingPointRange")
IntegerRange = import_message("rcl_interfaces/msg/IntegerRange")
ParameterDescriptor = import_message("rcl_interfaces/msg/ParameterDescriptor")
SetParametersResult = import_message("rcl_interfaces/msg/SetParametersResult")
#: (new, changed, deleted) parameters of one declaration or set
ParameterEventCallback = Callable[[list["Parameter"], list["Parameter"], list["Parameter"]], None]


def _coerce(value: Any, declared: int) -> Any:
    """The documented int -> float leniency, and empty lists for any array type."""
    if declared == Parameter.Type.DOUBLE.value and _is_int(value):
        return float(value)
    if declared == Parameter.Type.DOUBLE_ARRAY.value and isinstance(value, (list, tuple)):
        if value and all(_is_int(v) or isinstance(v, float) for v in value):
            return [float(v) for v in value]
    return value


def _param_type(value: Any, declared: int) -> Parameter.Type:
    if isinstance(value, (list, tuple)) and not value and declared >= 5:
        return Parameter.Type(declared)
    return Parameter.Type.from_parameter_value(value)


def _validate_name(name: str) -> None:
    if not name or name.startswith(".") or name.endswith(".") or ".." in name:
        raise InvalidParameterException(name)


class ParameterStore:
    """The parameters of one node: declarations, descriptors, overrides, callbacks."""

    def __init__(
        self,
        node_fqn: str,
        overrides: dict[str, ParamOverride],
        *,
        allow_undeclared: bool = False,
    ) -> None:
        self._node = node_fqn
        self._overrides = dict(overrides)
        self._allow_undeclared = allow_undeclared
        self._parameters: dict[str, Parameter] = {}
        self._descriptors: dict[str, ParameterDescriptor] = {}
        self._pre_set: list[Callable[[list[Parameter]], list[Parameter]]] = []
        self._on_set: list[Callable[[list[Parameter]], SetParametersResult]] = []
        self._post_set: list[Callable[[list[Parameter]], None]] = []
        #: called after every declaration and successful set (before post-set callbacks)
        self.on_change: ParameterEventCallback | None = None

    @property
    def overrides(self) -> dict[str, ParamOverride]:
        return self._overrides

    def add_overrides(self, params: Sequence[Parameter]) -> None:
        for p in params:
            self._overrides[p.name] = ParamOverride(p.value, "parameter_overrides")

    # ------------------------------------------------------------------ declaration
    def declare_parameter(
        self,
        name: str,
        value: Any = None,
        descriptor: ParameterDescriptor | None = None,
        ignore_override: bool = False,
    ) -> Parameter:
        if value is None and descriptor is None:
            args: tuple = (name,)
        else:
            args = (name, value, descriptor or ParameterDescriptor())
        return self.declare_parameters("", [args], ignore_override)[0]

    def declare_parameters(
        self, namespace: str, parameters: Sequence[tuple], ignore_override: bool = False
    ) -> list[Parameter]:
        declared: list[tuple[str, Any, ParameterDescriptor, str | None]] = []
        for index, entry in enumerate(parameters):
            if not 1 <= len(entry) <= 3:
                raise TypeError(
                    f"Invalid parameter tuple length at index {index}: {entry}; expecting 1 to 3"
                )
            name = entry[0]
            if not isinstance(name, str):
                raise TypeError(f"First element {name} at index {index} is not a str.")
            if namespace:
                name = f"{namespace}.{name}"
            _validate_name(name)
            second = entry[1] if len(entry) > 1 else None
            descriptor = entry[2] if len(entry) > 2 else ParameterDescriptor()
            if descriptor is None:
                descriptor = ParameterDescriptor()
            if not isinstance(descriptor, ParameterDescriptor):
                raise TypeError(f"Third element at index {index} is not a ParameterDescriptor.")
            value = None
            if len(entry) == 1:
                warnings.warn(
                    f"when declaring parameter named '{name}', declaring a parameter only "
                    "providing its name is deprecated; give a default value or a type",
                    stacklevel=3,
                )
                descriptor.dynamic_typing = True
            if isinstance(second, Parameter.Type):
                if second == Parameter.Type.NOT_SET:
                    raise ValueError(f"Cannot declare parameter {{{name}}} as statically typed "
                                     "of type NOT_SET")
                if descriptor.dynamic_typing:
                    raise ValueError(f"When declaring parameter {{{name}}} passing a descriptor "
                                     "with `dynamic_typing=True` is not allowed when the "
                                     "parameter type is provided")
                descriptor.type = second.value
            else:
                value = second
                if not descriptor.dynamic_typing:
                    descriptor.type = Parameter.Type.from_parameter_value(value).value
                    if descriptor.type == Parameter.Type.NOT_SET.value:
                        raise ValueError("Cannot declare a statically typed parameter with "
                                         "default value of type PARAMETER_NOT_SET")
            origin = None
            if not ignore_override and name in self._overrides:
                value = self._overrides[name].value
                origin = self._overrides[name].origin
            declared.append((name, value, descriptor, origin))

        already = [n for n, *_ in declared if n in self._parameters]
        if already:
            raise ParameterAlreadyDeclaredException(already)
        out = []
        for name, value, descriptor, origin in declared:
            descriptor.name = name
            value = _coerce(value, descriptor.type)
            ptype = _param_type(value, descriptor.type)
            param = Parameter(name, ptype, value)
            result = self._check(param, descriptor, check_read_only=False)
            if not result.successful:
                if result.reason.startswith("Wrong parameter type"):
                    detail = f"node {self._node}"
                    if origin:
                        detail += f", override from {origin}"
                    raise InvalidParameterTypeException(
                        param, Parameter.Type(descriptor.type), detail
                    )
                raise InvalidParameterValueException(name, value, result.reason)
            result = self._run_on_set([param])
            if not result.successful:
                raise InvalidParameterValueException(name, value, result.reason)
            self._parameters[name] = param
            self._descriptors[name] = descriptor
            self._report([param], [], [])
            self._run_post_set([param])
            out.append(param)
        return out

    def undeclare_parameter(self, name: str) -> None:
        if name not in self._parameters:
            raise ParameterNotDeclaredException(name)
        if self._descriptors[name].read_only:
            raise ParameterImmutableException(name)
        del self._parameters[name]
        del self._descriptors[name]

    # ------------------------------------------------------------------ access
    def has_parameter(self, name: str) -> bool:
        return name in self._parameters

    def get_parameter(self, name: str) -> Parameter:
        if name in self._parameters:
            param = self._parameters[name]
            if param.type_ != Parameter.Type.NOT_SET or self._descriptors[name].dynamic_typing:
                return param
            raise ParameterUninitializedException(name)
        if self._allow_undeclared:
            return Parameter(name, Parameter.Type.NOT_SET, None)
        raise ParameterNotDeclaredException(name)

    def get_parameters(self, names: Sequence[str]) -> list[Parameter]:
        return [self.get_parameter(n) for n in names]

    def get_parameter_or(self, name: str, alternative_value: Parameter | None = None) -> Parameter:
        if alternative_value is None:
            alternative_value = Parameter(name, Parameter.Type.NOT_SET)
        param = self._parameters.get(name)
        if param is None or param.type_ == Parameter.Type.NOT_SET:
            return alternative_value
        return param

    def get_parameters_by_prefix(self, prefix: str) -> dict[str, Parameter]:
        if prefix:
            prefix += PARAMETER_SEPARATOR_STRING
        return {n[len(prefix):]: p for n, p in self._parameters.items() if n.startswith(prefix)}

    def describe_parameter(self, name: str) -> ParameterDescriptor:
        if name in self._descriptors:
            return self._descriptors[name]
        if self._allow_undeclared:
            return ParameterDescriptor(name=name)
        raise ParameterNotDeclaredException(name)

    # ------------------------------------------------------------------ setting
    def set_parameters(self, parameter_list: Sequence[Parameter]) -> list[SetParametersResult]:
        results = []
        for param in self._run_pre_set(list(parameter_list)):
            results.append(self.set_parameters_atomically([param]))
        return results

    def set_parameters_atomically(self, parameter_list: Sequence[Parameter]) -> SetParametersResult:
        staged = []
        for param in parameter_list:
            if param.name not in self._parameters:
                if not self._allow_undeclared:
                    raise ParameterNotDeclaredException(param.name)
                self._descriptors[param.name] = ParameterDescriptor(
                    name=param.name, type=param.type_.value, dynamic_typing=True
                )
            descriptor = self._descriptors[param.name]
            value = _coerce(param.value, descriptor.type)
            if value is not param.value:
                param = Parameter(param.name, _param_type(value, descriptor.type), value)
            result = self._check(param, descriptor, check_read_only=True)
            if not result.successful:
                return result
            staged.append(param)
        result = self._run_on_set(staged)
        if not result.successful:
            return result
        events: tuple[list[Parameter], list[Parameter], list[Parameter]] = ([], [], [])
        for param in staged:
            if param.type_ == Parameter.Type.NOT_SET and self._allow_undeclared:
                self._parameters.pop(param.name, None)
                events[2].append(param)
            else:
                events[0 if param.name not in self._parameters else 1].append(param)
                self._parameters[param.name] = param
        self._report(*events)
        self._run_post_set(staged)
        return result

    def add_pre_set_parameters_callback(self, cb: Callable) -> None:
        self._pre_set.insert(0, cb)

    def add_on_set_parameters_callback(self, cb: Callable) -> None:
        self._on_set.insert(0, cb)

    def add_post_set_parameters_callback(self, cb: Callable) -> None:
        self._post_set.insert(0, cb)

    def remove_pre_set_parameters_callback(self, cb: Callable) -> None:
        self._pre_set.remove(cb)

    def remove_on_set_parameters_callback(self, cb: Callable) -> None:
        self._on_set.remove(cb)

    def remove_post_set_parameters_callback(self, cb: Callable) -> None:
        self._post_set.remove(cb)

    # ------------------------------------------------------------------ service queries
    def names(self) -> list[str]:
        return list(self._parameters)

    def get_parameter_type(self, name: str) -> Parameter.Type:
        if name in self._parameters:
            return self._parameters[name].type_
        if self._allow_undeclared:
            return Parameter.Type.NOT_SET
        raise ParameterNotDeclaredException(name)

    def list_parameters(self, prefixes: Sequence[str], depth: int) -> tuple[list[str], list[str]]:
        """(names, prefixes) as rcl_interfaces/srv/ListParameters defines them: the
        parameters under any of ``prefixes`` (all if none) at most ``depth`` levels down
        (0 = any depth), and the distinct prefixes of the names returned."""
        sep = PARAMETER_SEPARATOR_STRING

        def shallow(rest: str) -> bool:
            return depth == 0 or rest.count(sep) < depth

        names: list[str] = []
        found: list[str] = []
        for name in self._parameters:
            if prefixes:
                wanted = any(name == p or (name.startswith(p + sep) and shallow(name[len(p) + 1:]))
                             for p in prefixes)
            else:
                wanted = shallow(name)
            if not wanted:
                continue
            names.append(name)
            prefix = name.rpartition(sep)[0]
            if prefix and prefix not in found:
                found.append(prefix)
        return names, found

    # ------------------------------------------------------------------ internals
    def _report(self, new: list[Parameter], changed: list[Parameter],
                deleted: list[Parameter]) -> None:
        if self.on_change is not None and (new or changed or deleted):
            self.on_change(new, changed, deleted)

    def _run_pre_set(self, params: list[Parameter]) -> list[Parameter]:
        for cb in self._pre_set:
            params = cb(params)
        return params

    def _run_on_set(self, params: list[Parameter]) -> SetParametersResult:
        for cb in self._on_set:
            result = cb(params)
            if not result.successful:
                return result
        return SetParametersResult(successful=True)

    def _run_post_set(self, params: list[Parameter]) -> None:
        for cb in self._post_set:
            cb(params)

    def _check(
        self, param: Parameter, descriptor: ParameterDescriptor, check_read_only: bool
    ) -> SetParametersResult:
        if check_read_only and descriptor.read_only:
            return SetParametersResult(successful=False,
                                       reason=f"Trying to set a read-only parameter: {param.name}.")
        if descriptor.dynamic_typing:
            descriptor.type = param.type_.value
        elif param.name in self._parameters and param.type_ == Parameter.Type.NOT_SET:
            return SetParametersResult(successful=False,
                                       reason="Static parameter cannot be undeclared")
        elif param.type_ != Parameter.Type.NOT_SET and param.type_.value != descriptor.type:
            return SetParametersResult(
                successful=False,
                reason=f"Wrong parameter type, expected '{Parameter.Type(descriptor.type)}' got "
                f"'{param.type_}'",
            )
        if param.type_ == Parameter.Type.INTEGER and descriptor.integer_range:
            return _check_range(param, descriptor.integer_range[0], exact=True)
        if param.type_ == Parameter.Type.DOUBLE and descriptor.floating_point_range:
            return _check_range(param, descriptor.floating_point_range[0], exact=False)
        return SetParametersResult(successful=True)


def _check_range(param: Parameter, rng: Any, exact: bool) -> SetParametersResult:
    lo, hi = min(rng.from_value, rng.to_value), max(rng.from_value, rng.to_value)
    v = param.value
    close = (lambda a, b: a == b) if exact else (lambda a, b: math.isclose(a, b, abs_tol=1e-9))
    if close(v, lo) or close(v, hi):
        return SetParametersResult(successful=True)
    if not lo < v < hi:
        return SetParametersResult(successful=False, reason=(
            f"Parameter {param.name} out of range. Min: {lo}, Max: {hi}, value: {v}"))
    if rng.step:
        n = round((v - lo) / rng.step)
        if not close(lo + n * rng.step, v):
            return SetParametersResult(successful=False, reason=(
                f"The parameter value for {param.name} is not a valid step. Min: {lo}, "
                f"max: {hi}, value: {v}, step: {rng.step}"))
    return SetParametersResult(successful=True)
