"""The parameters a recorded run was started with, per node, from the bag's ``nh_run`` record.

The graph runner stores its params file flattened to dotted keys
(``parameters.<node>.ros__parameters.<name>``, nested maps such as
``kinematics: {l: 0.5}`` becoming ``kinematics.l``; non-string values as JSON)
and the ``name:=value`` overrides it passed to every node (``overrides``, a
JSON list; ``node:name:=value`` addresses one node, as on a ROS command
line).  :meth:`RunParameters.node` resolves them the way a node sees them:
the ``/**`` section, then the node's own section, then the overrides, then
the node-scoped ones; each node uses only what it declares.

Values are read with the nodes' own reader (``nh_dds_runtime.params_yaml``, rcl's
typing: ``-p eps:=1e-3`` is the float 0.001 here exactly as in a node).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml
from nh_dds_runtime.params_yaml import ParamsFileError, load_params_file, parse_param_value

NODE_NAMES = ("plant", "kinematic_stabilizer", "adaptive_tracker")
NODE_ALIASES = {"stabilizer": "kinematic_stabilizer", "tracker": "adaptive_tracker"}
_PREFIX = "parameters."
_MARK = ".ros__parameters."


def parse_value(text: str, where: str = "value") -> Any:
    """A command-line parameter value, typed exactly as a node types ``-p name:=value``
    (rcl's rules); ValueError (``ParamsFileError``) if it is no parameter value."""
    return parse_param_value(text, where)


def parse_assignment(text: str) -> tuple[str, Any]:
    """``name:=value`` or ``name=value`` -> (name, parsed value); ValueError if malformed."""
    for sep in (":=", "="):
        name, found, value = text.partition(sep)
        if found and name.strip():
            return name.strip(), parse_value(value.strip(), f"parameter {name.strip()!r}")
    raise ValueError(f"malformed parameter assignment {text!r}: expected NAME:=VALUE")


def _stored(text: str) -> Any:
    """A value of the flattened record: JSON for non-strings, the string itself otherwise."""
    try:
        return json.loads(text)
    except (json.JSONDecodeError, TypeError):
        return text


def canonical_node(name: str) -> str:
    """``/kinematic_stabilizer`` or ``stabilizer`` -> ``kinematic_stabilizer``."""
    bare = name.lstrip("/") if name != "/**" else name
    return NODE_ALIASES.get(bare, bare)


def nested(flat: Mapping[str, Any]) -> dict[str, Any]:
    """Dotted names back to nested maps (``kinematics.l`` -> ``{kinematics: {l: ...}}``)."""
    out: dict[str, Any] = {}
    for key, value in flat.items():
        parts = key.split(".")
        node = out
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    return out


def _parse_overrides(items: list, strict: bool = False
                     ) -> tuple[list[tuple[str, Any]], dict[str, dict[str, Any]]]:
    """``name:=value`` (every node) and ``node:name:=value`` (that node) assignments
    (``strict``: a malformed one raises, else it is skipped, as a damaged record may be)."""
    overrides: list[tuple[str, Any]] = []
    scoped: dict[str, dict[str, Any]] = {}
    for item in items:
        try:
            name, value = parse_assignment(str(item))
        except (ValueError, ParamsFileError):
            if strict:
                raise
            continue
        node, colon, bare = name.partition(":")
        if colon:  # ROS node-scoped form node:name:=value
            scoped.setdefault(canonical_node(node), {})[bare] = value
        else:
            overrides.append((name, value))
    return overrides, scoped


@dataclass(frozen=True)
class RunParameters:
    """Per-node parameter sections of a run, its overrides and its system name."""

    sections: dict[str, dict[str, Any]] = field(default_factory=dict)
    overrides: tuple[tuple[str, Any], ...] = ()
    system: str | None = None
    software_version: str = ""
    scoped: dict[str, dict[str, Any]] = field(default_factory=dict)

    @classmethod
    def from_params_file(cls, path: str | Path, overrides: Iterable[str] = ()) -> RunParameters:
        """What a graph run started with params file ``path`` and ``overrides`` gives its
        nodes, read with the nodes' own reader (rcl typing, every value checked)."""
        sections: dict[str, dict[str, Any]] = {}
        for pattern, name, override in load_params_file(path).entries():
            sections.setdefault(canonical_node(pattern), {})[name] = override.value
        plain, scoped = _parse_overrides(list(overrides), strict=True)
        params = cls(sections, tuple(plain), None, "", scoped)
        system = params.node("plant").get("system")
        return replace(params, system=str(system) if system else None)

    def per_node(self) -> dict[str, dict[str, Any]]:
        """:meth:`node` for each of the graph's three nodes."""
        return {name: self.node(name) for name in NODE_NAMES}

    @classmethod
    def from_metadata(cls, meta: Mapping[str, str]) -> RunParameters:
        """Parse the flattened ``nh_run`` record (``Bag.metadata()``); {} gives defaults only."""
        sections: dict[str, dict[str, Any]] = {}
        for key, text in meta.items():
            if not key.startswith(_PREFIX) or _MARK not in key:
                continue
            node, _, name = key[len(_PREFIX):].partition(_MARK)
            sections.setdefault(canonical_node(node), {})[name] = _stored(text)
        raw = _stored(meta.get("overrides", "[]"))
        overrides, scoped = _parse_overrides(raw if isinstance(raw, list) else [])
        params = cls(sections, tuple(overrides), None, meta.get("software_version", ""), scoped)
        system = meta.get("system") or params.node("plant").get("system")
        return replace(params, system=str(system) if system else None)

    def node(self, name: str) -> dict[str, Any]:
        """Effective parameters of node ``name`` (``/**``, own section, overrides, scoped)."""
        node = canonical_node(name)
        out = dict(self.sections.get("/**", {}))
        out.update(self.sections.get(node, {}))
        out.update(self.overrides)
        out.update(self.scoped.get(node, {}))
        return out

    def with_overrides(self, extra: Iterable[tuple[str, Any]]) -> RunParameters:
        """A copy with more overrides (later ones win)."""
        return replace(self, overrides=self.overrides + tuple(extra))

    def with_node_values(self, node: str, values: Mapping[str, Any]) -> RunParameters:
        """A copy where node ``node`` (only) also gets ``values``, applied after everything."""
        scoped = {k: dict(v) for k, v in self.scoped.items()}
        scoped.setdefault(canonical_node(node), {}).update(values)
        return replace(self, scoped=scoped)

    def params_yaml(self) -> str:
        """A ros__parameters file that starts each node with exactly these values."""
        doc = {name: {"ros__parameters": nested(self.node(name))} for name in NODE_NAMES}
        return yaml.safe_dump(doc, sort_keys=False)
