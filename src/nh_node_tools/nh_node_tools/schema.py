"""Parameter schemas: every node parameter's name, type, default and checks, written once.

One YAML file per node, inside the node's package (``nh_plant/plant_parameters.yaml``
...), installed as package data and found with :mod:`importlib.resources`. The
format follows generate_parameter_library::

    include: [graph_node]          # entries shared by several nodes (common_parameters.yaml)
    plant:                         # the node name
      dt:                          # a parameter (nested maps are dotted names: dynamics.m)
        type: double               # bool, int, double, string, or <one of those>_array
        default_value: 0.002       # or per_system: {two_wheel: ..., car: ...}
        read_only: true            # read at start-up only: `ros2 param set` is refused
        description: control period (s)
        validation:
          bounds<>: [0.0, 1.0]     # closed interval -> the descriptor's range
          gt<>: [0.0]              # strict end, checked by the project's validator

``per_system`` (a project field) gives a default per system (``system`` parameter);
a parameter with ``per_system`` exists only for the systems it lists (``dynamics.I_f``
only for the car). Validators (generate_parameter_library's names where they exist):

- ``bounds<>: [lo, hi]`` closed interval (numbers) -- required for every number, so
  every numeric parameter has a documented range; it becomes the descriptor's
  ``FloatingPointRange`` / ``IntegerRange``;
- ``gt<>``, ``lt<>`` (strict), ``one_of<>: [[a, b]]``, ``element_bounds<>: [lo, hi]``,
  ``not_empty<>: []``;
- project ones: ``size_of_default<>: []`` (an array as long as the system's default),
  ``ends_with<>: [".mcap"]``, ``cpu_list<>: []`` (``[-1]`` or CPUs of this machine).

Every double (and double array element) must also be finite. Everything but the
descriptor range is checked by :meth:`ParamSpec.problem` (the nodes at declare
time, the graph runner before it starts anything, the in-process simulator and the
offline re-run) and stated in the descriptor's ``additional_constraints``.

ROS-free: this module imports neither rclpy nor the runtime.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from typing import Any

__all__ = [
    "NODE_SCHEMAS",
    "NodeSchema",
    "ParamSpec",
    "SchemaError",
    "all_schemas",
    "declared_anywhere",
    "load_schema",
]

# Node name -> (package, schema file): where each node's schema lives.
NODE_SCHEMAS: dict[str, tuple[str, str]] = {
    "plant": ("nh_plant", "plant_parameters.yaml"),
    "kinematic_stabilizer": ("nh_kinematic_stabilizer", "stabilizer_parameters.yaml"),
    "adaptive_tracker": ("nh_adaptive_tracker", "tracker_parameters.yaml"),
    "recorder": ("nh_bringup", "recorder_parameters.yaml"),
    "replay": ("nh_bringup", "replay_parameters.yaml"),
    "foxglove_bridge": ("nh_bringup", "foxglove_bridge_parameters.yaml"),
}
COMMON_FILE = ("nh_node_tools", "common_parameters.yaml")
# Parameters every rclpy node declares itself.
BUILTIN = frozenset({"use_sim_time", "start_type_description_service"})

TYPES = {"bool": bool, "int": int, "double": float, "string": str}
_KEYS = {"type", "default_value", "per_system", "description", "read_only", "validation"}
_VALIDATORS = {"bounds<>", "gt<>", "lt<>", "one_of<>", "element_bounds<>", "not_empty<>",
               "size_of_default<>", "ends_with<>", "cpu_list<>"}


class SchemaError(ValueError):
    """A schema file that does not follow the format (a bug in the project, not a user error)."""


def _fmt(v: Any) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _coerce(value: Any, type_name: str) -> Any:
    """The documented leniency: an int where a double is declared is that double."""
    if type_name == "double" and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if (type_name == "double_array" and isinstance(value, list)
            and all(isinstance(a, int) and not isinstance(a, bool) for a in value)):
        return [float(a) for a in value]
    return value


def _has_type(value: Any, type_name: str) -> bool:
    base = TYPES[type_name.removesuffix("_array")]

    def one(a: Any) -> bool:
        return isinstance(a, base) and (base is bool or not isinstance(a, bool))

    if type_name.endswith("_array"):
        return isinstance(value, list) and all(one(a) for a in value)
    return one(value)


@dataclass(frozen=True)
class ParamSpec:
    """One parameter of one node, as its schema states it."""

    name: str
    type: str
    description: str
    default_value: Any = None
    per_system: Mapping[str, Any] | None = None
    read_only: bool = True
    validation: Mapping[str, list] = field(default_factory=dict)

    # ------------------------------------------------------------ defaults
    def applies_to(self, system: str | None) -> bool:
        """Whether a node running ``system`` declares this parameter."""
        return self.per_system is None or system is None or system in self.per_system

    def default(self, system: str | None = None) -> Any:
        """The default (the system's, for a ``per_system`` parameter)."""
        if self.per_system is None:
            return self.default_value
        if system not in self.per_system:
            raise KeyError(f"parameter {self.name!r} has no default for system {system!r}")
        return self.per_system[system]

    # ------------------------------------------------------------ checks
    @property
    def bounds(self) -> tuple[float, float] | None:
        b = self.validation.get("bounds<>")
        return (b[0], b[1]) if b else None

    @property
    def choices(self) -> list | None:
        c = self.validation.get("one_of<>")
        return list(c[0]) if c else None

    def requirement(self) -> str:
        """The checks in words (the descriptor's ``additional_constraints``)."""
        v = self.validation
        parts: list[str] = []
        if self.type in ("double", "double_array"):
            parts.append("finite")
        if "bounds<>" in v:
            lo, hi = v["bounds<>"]
            lo_s = f"> {_fmt(lo)}" if "gt<>" in v and v["gt<>"][0] == lo else f">= {_fmt(lo)}"
            hi_s = f"< {_fmt(hi)}" if "lt<>" in v and v["lt<>"][0] == hi else f"<= {_fmt(hi)}"
            parts.append(f"{lo_s} and {hi_s}")
        if "one_of<>" in v:
            parts.append("one of " + ", ".join(map(str, v["one_of<>"][0])))
        if "size_of_default<>" in v:
            parts.append("as many entries as the system's default (one per coordinate)")
        if "element_bounds<>" in v:
            lo, hi = v["element_bounds<>"]
            parts.append(f"every entry in [{_fmt(lo)}, {_fmt(hi)}]")
        if "not_empty<>" in v:
            parts.append("not empty")
        if "ends_with<>" in v:
            parts.append(f"ends with {v['ends_with<>'][0]}")
        if "cpu_list<>" in v:
            parts.append("[-1] (any CPU) or CPU numbers of this machine")
        return "; ".join(parts)

    def problem(self, value: Any, system: str | None = None, machine: bool = True) -> str | None:
        """None if ``value`` is valid, else what it must be (for "parameter 'x'=v must be ...").

        ``machine``: also check what depends on this machine (CPU numbers); the
        offline re-run of a recorded run does not.
        """
        if not _has_type(value, self.type):
            return f"of type {self.type}"
        v = self.validation
        items = value if isinstance(value, list) else [value]
        if self.type.startswith("double") and not all(math.isfinite(a) for a in items):
            return "finite" if not self.type.endswith("_array") else "a list of finite numbers"
        if "bounds<>" in v:
            lo, hi = v["bounds<>"]
            ok = lo <= value <= hi
            ok = ok and not ("gt<>" in v and value <= v["gt<>"][0])
            ok = ok and not ("lt<>" in v and value >= v["lt<>"][0])
            if not ok:
                return self.requirement().removeprefix("finite; ")
        if "one_of<>" in v and value not in v["one_of<>"][0]:
            return f"one of {list(v['one_of<>'][0])}"
        if "size_of_default<>" in v and system is not None and self.applies_to(system):
            n = len(self.default(system))
            if len(value) != n:
                return f"a list of {n} numbers for {system}"
        if "element_bounds<>" in v:
            lo, hi = v["element_bounds<>"]
            if not all(lo <= a <= hi for a in items):
                return f"a list of numbers in [{_fmt(lo)}, {_fmt(hi)}]"
        if "not_empty<>" in v and not value:
            return "a non-empty list"
        if "ends_with<>" in v and not value.endswith(v["ends_with<>"][0]):
            return f"a path ending in {v['ends_with<>'][0]}"
        if "cpu_list<>" in v:
            if value != [-1] and (not value or any(c < 0 for c in value)):
                return "[-1] (any CPU) or a list of CPU numbers >= 0"
            count = os.cpu_count() or 1
            if machine and value != [-1] and any(c >= count for c in value):
                return f"[-1] or CPUs of this machine (0..{count - 1})"
        return None

    def check(self, value: Any, system: str | None = None, machine: bool = True) -> Any:
        """``value`` coerced (int -> double) and checked; ValueError naming the parameter."""
        value = _coerce(value, self.type)
        why = self.problem(value, system, machine)
        if why is not None:
            raise ValueError(f"parameter {self.name!r}={value!r} must be {why}")
        return value


@dataclass(frozen=True)
class NodeSchema:
    """The parameters of one node, in declaration order."""

    node: str
    specs: tuple[ParamSpec, ...]
    source: str = ""

    def __contains__(self, name: str) -> bool:
        return name in self.names()

    def __getitem__(self, name: str) -> ParamSpec:
        for spec in self.specs:
            if spec.name == name:
                return spec
        raise KeyError(name)

    def names(self, system: str | None = None) -> list[str]:
        return [s.name for s in self.specs if s.applies_to(system)]

    def for_system(self, system: str | None) -> list[ParamSpec]:
        """The parameters a node running ``system`` declares (``system`` first)."""
        return [s for s in self.specs if s.applies_to(system)]

    def declares(self, name: str, system: str | None = None) -> bool:
        return any(s.name == name and s.applies_to(system) for s in self.specs)

    def defaults(self, system: str | None = None) -> dict[str, Any]:
        return {s.name: s.default(system) for s in self.for_system(system)}

    def resolve(self, values: Mapping[str, Any], machine: bool = False) -> dict[str, Any]:
        """What the node would run with, given its effective overrides ``values``: every
        declared parameter (default when not given), coerced and checked. Names the
        node does not declare are ignored (as the node does). ValueError names the
        first invalid parameter, exactly as the node would refuse it."""
        system = None
        if "system" in self:
            system = self["system"].check(values.get("system", self["system"].default()))
        out: dict[str, Any] = {}
        for spec in self.for_system(system):
            raw = values.get(spec.name, spec.default(system))
            out[spec.name] = spec.check(raw, system, machine)
        return out


# ------------------------------------------------------------------ loading
def _read(package: str, filename: str) -> tuple[dict, str]:
    ref = resources.files(package).joinpath(filename)
    try:
        text = ref.read_text(encoding="utf-8")
    except (FileNotFoundError, OSError) as exc:
        raise SchemaError(f"parameter schema {package}/{filename} not found: {exc}") from None
    from nh_dds_runtime.params_yaml import ParamsFileError, load_yaml_text

    try:
        doc = load_yaml_text(text, f"{package}/{filename}")
    except ParamsFileError as exc:
        raise SchemaError(str(exc)) from None
    if not isinstance(doc, dict):
        raise SchemaError(f"{package}/{filename}: expected a mapping")
    return doc, f"{package}/{filename}"


def _leaves(prefix: str, entry: Mapping[str, Any], where: str) -> Iterable[ParamSpec]:
    if "type" not in entry:  # a group: nested names
        for key, sub in entry.items():
            if not isinstance(sub, dict):
                raise SchemaError(f"{where}: {prefix}{key} is neither a parameter nor a group")
            yield from _leaves(f"{prefix}{key}.", sub, where)
        return
    name = prefix.rstrip(".")
    unknown = set(entry) - _KEYS
    if unknown:
        raise SchemaError(f"{where}: parameter {name}: unknown keys {sorted(unknown)}")
    type_name = entry["type"]
    if type_name.removesuffix("_array") not in TYPES:
        raise SchemaError(f"{where}: parameter {name}: unknown type {type_name!r}")
    validation = {k: list(v) for k, v in (entry.get("validation") or {}).items()}
    if set(validation) - _VALIDATORS:
        raise SchemaError(f"{where}: parameter {name}: unknown validators "
                          f"{sorted(set(validation) - _VALIDATORS)}")
    if type_name in ("int", "double") and "bounds<>" not in validation:
        raise SchemaError(f"{where}: parameter {name}: numbers need bounds<> (a documented range)")
    if ("default_value" in entry) == ("per_system" in entry):
        raise SchemaError(f"{where}: parameter {name}: give default_value or per_system")
    if not str(entry.get("description", "")).strip():
        raise SchemaError(f"{where}: parameter {name}: no description")
    per_system = entry.get("per_system")
    spec = ParamSpec(
        name=name, type=type_name, description=" ".join(str(entry["description"]).split()),
        default_value=_coerce(entry.get("default_value"), type_name),
        per_system=None if per_system is None else {
            k: _coerce(v, type_name) for k, v in per_system.items()},
        read_only=bool(entry.get("read_only", True)), validation=validation)
    # A default must pass its own checks (except required values, e.g. replay's bag).
    for system in (per_system or {None: None}):
        default = spec.default(system)
        if not _has_type(default, type_name):
            raise SchemaError(f"{where}: parameter {name}: default {default!r} is not {type_name}")
    yield spec


@cache
def _common() -> dict[str, Any]:
    doc, _ = _read(*COMMON_FILE)
    return doc


@cache
def load_schema(node: str) -> NodeSchema:
    """The schema of project node ``node`` (see :data:`NODE_SCHEMAS`)."""
    if node not in NODE_SCHEMAS:
        raise SchemaError(f"no parameter schema for node {node!r}; known: {sorted(NODE_SCHEMAS)}")
    doc, where = _read(*NODE_SCHEMAS[node])
    entries: dict[str, Any] = {}
    for group in doc.get("include", []):
        if group not in _common():
            raise SchemaError(f"{where}: include {group!r} is not in common_parameters.yaml")
        entries.update(_common()[group])
    if node not in doc:
        raise SchemaError(f"{where}: no section for node {node!r}")
    entries.update(doc[node])
    specs = list(_leaves("", entries, where))
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise SchemaError(f"{where}: a parameter is given twice")
    # ``system`` first: the other defaults depend on it.
    specs.sort(key=lambda s: s.name != "system")
    return NodeSchema(node, tuple(specs), where)


def all_schemas() -> dict[str, NodeSchema]:
    """Every project node's schema."""
    return {node: load_schema(node) for node in NODE_SCHEMAS}


@cache
def declared_anywhere() -> frozenset[str]:
    """Every parameter name some project node declares (for any system), plus rclpy's own."""
    names = {n for schema in all_schemas().values() for n in schema.names()}
    return frozenset(names | BUILTIN)


def group(values: Mapping[str, Any], prefix: str) -> dict[str, Any]:
    """``{"dynamics.m": 1.0, ...}``, ``"dynamics"`` -> ``{"m": 1.0, ...}``."""
    head = prefix + "."
    return {k[len(head):]: v for k, v in values.items() if k.startswith(head)}


def _node_of(pattern: str) -> str:
    return pattern.rstrip("/").rsplit("/", 1)[-1]


def file_warnings(overrides: Any) -> list[str]:
    """Params files (of a ``ParamOverrides``) with no parameters, and sections for a node
    name that is no node of this project (a misspelled ``plnt:``)."""
    out: list[str] = []
    for path, patterns in overrides.files:
        if not patterns:
            out.append(f"params file {path} has no parameters (empty file or empty sections)")
        for pattern in patterns:
            if "*" not in pattern and _node_of(pattern) not in NODE_SCHEMAS:
                out.append(f"params file {path}: section '{pattern}' is for no node of this "
                           f"project ({', '.join(NODE_SCHEMAS)}): not used")
    return out


def override_warnings(node: str, node_fqn: str, system: str | None, overrides: Any,
                      is_declared: Any) -> list[str]:
    """What a node says about overrides it ignores (real rclpy says nothing).

    ``overrides`` is the node's ``ParamOverrides`` (nh_dds_runtime.params_yaml; the
    command line and params files, read with rcl's rules), ``is_declared(name)``
    whether the node declared ``name``. Warned about: a params file with no
    parameters, a section whose node name is no project node, an override no project
    node declares (a misspelling: ``kk``, ``dtt``, ``dynamics.mass``), and a parameter
    in this node's own section that this node does not declare (for this system).
    """
    from nh_dds_runtime.params_yaml import pattern_matches

    out = file_warnings(overrides)
    schema = load_schema(node) if node in NODE_SCHEMAS else None
    for pattern, name, override in overrides.entries():
        if not pattern_matches(pattern, node_fqn) or is_declared(name):
            continue
        if name not in declared_anywhere():
            out.append(f"parameter {name!r} (from {override.origin}) is declared by no node of "
                       "this project: ignored")
        elif pattern == node_fqn and schema is not None:
            if name in schema:
                why = (f"declared by this node only for systems "
                       f"{sorted(schema[name].per_system or [])} (this run: {system})")
            else:
                owners = [n for n, s in all_schemas().items() if name in s]
                why = f"not declared by this node (only by {', '.join(owners)})"
            out.append(f"parameter {name!r} (from {override.origin}) is {why}: ignored")
    return out
