"""Every type the runtime announces carries the RIHS01 hash real rosidl generates, and
its description and generated classes are rosidl's.

The references are the real install's type description files
(``<prefix>/share/<pkg>/<msg|srv>/<Type>.json``: the description rosidl hashed and the
hash of the type and of every type it references) and, for nh_msgs, the ones colcon
built into ``ros2_ws/install`` from the repository's .msg files. For the message types
the nodes publish, the runtime's classes are also compared with rosidl's generated
Python classes: field names, constants, defaults and the CDR bytes of the same values.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest
from nh_dds_runtime.definitions import BUNDLED_DIR, fielddefs
from nh_dds_runtime.interfaces import import_message, type_hash
from nh_dds_runtime.type_description import type_description
from rosbags.interfaces import Nodetype

HERE = Path(__file__).resolve().parent

# Everything the runtime announces or serves (nested types are checked through the
# type_hashes list of each file), and the service the interop tests use.
ANNOUNCED = [
    "std_msgs/msg/Float64MultiArray", "sensor_msgs/msg/JointState", "nav_msgs/msg/Odometry",
    "rosgraph_msgs/msg/Clock", "nh_msgs/msg/ReducedVelocityStamped",
    "nh_msgs/msg/TrackerDiagnostics", "rcl_interfaces/msg/Log",
    "rcl_interfaces/msg/ParameterEvent", "rmw_dds_common/msg/ParticipantEntitiesInfo",
    "rcl_interfaces/srv/DescribeParameters", "rcl_interfaces/srv/GetParameterTypes",
    "rcl_interfaces/srv/GetParameters", "rcl_interfaces/srv/ListParameters",
    "rcl_interfaces/srv/SetParameters", "rcl_interfaces/srv/SetParametersAtomically",
    "type_description_interfaces/srv/GetTypeDescription", "std_srvs/srv/SetBool",
]
PUBLISHED = ANNOUNCED[:9]


@pytest.fixture
def installed(ros2_session, monkeypatch) -> list[Path]:
    """The real install's share directories; the runtime finds std_srvs there too."""
    prefixes = ros2_session.base_env["AMENT_PREFIX_PATH"]
    monkeypatch.setenv("AMENT_PREFIX_PATH", prefixes)
    return [Path(p) / "share" for p in prefixes.split(":")]


def _description_file(shares: list[Path], type_name: str) -> Path:
    pkg, kind, name = type_name.split("/")
    for share in shares:
        path = share / pkg / kind / f"{name}.json"
        if path.is_file():
            return path
    raise AssertionError(f"no {pkg}/{kind}/{name}.json in {shares}")


@pytest.mark.parametrize("type_name", ANNOUNCED)
def test_hash_and_description_equal_rosidl(installed, type_name: str) -> None:
    reference = json.loads(_description_file(installed, type_name).read_text())
    ours = {h["type_name"]: type_hash(h["type_name"]) for h in reference["type_hashes"]}
    assert ours == {h["type_name"]: h["hash_string"] for h in reference["type_hashes"]}
    assert type_description(type_name) == reference["type_description_msg"]


def test_discovery_hash_is_rosidls() -> None:
    """The known bug: Gid's ``char`` hashed as FIELD_TYPE_CHAR gave e725f4a5..."""
    assert type_hash("rmw_dds_common/msg/ParticipantEntitiesInfo").startswith("RIHS01_91a0593b")


def test_bundled_interfaces_are_the_installed_files(installed) -> None:
    """The definitions the runtime carries for machines without ROS are Jazzy's own
    (those this minimal install has: it lacks example_interfaces)."""
    bundled = sorted(p for p in BUNDLED_DIR.rglob("*") if p.suffix in (".msg", ".srv"))
    compared = set()
    for path in bundled:
        relative = path.relative_to(BUNDLED_DIR)
        real = next((s / relative for s in installed if (s / relative).is_file()), None)
        if real is not None:
            assert path.read_bytes() == real.read_bytes(), relative
            compared.add(relative.parts[0])
    assert {"rcl_interfaces", "rmw_dds_common", "type_description_interfaces"} <= compared


def _sample_values(type_name: str, seed: int = 1) -> dict:
    """Distinct, exactly representable values for every field (recursively)."""
    counter = [seed]

    def base(name: str, bound: int) -> object:
        counter[0] += 1
        n = counter[0]
        if name == "bool":
            return n % 2 == 0
        if name in ("float32", "float64"):
            return n + 0.5
        if name == "string":
            return f"s{n}é"[: bound or None]
        return n % 100 + (1 if name.startswith("u") or name in ("byte", "char") else -50)

    def value(desc: tuple) -> object:
        kind, spec = desc
        if kind == Nodetype.BASE:
            return base(*spec)
        if kind == Nodetype.NAME:
            return values(spec)
        inner, size = spec
        if inner == (Nodetype.BASE, ("byte", 0)) and kind == Nodetype.SEQUENCE:
            return []  # rclpy wants 1-byte bytes objects there, which JSON cannot carry
        count = size if kind == Nodetype.ARRAY else min(size or 3, 3)
        return [value(inner) for _ in range(count)]

    def values(name: str) -> dict:
        return {field: value(desc) for field, desc in fielddefs(name)[1]}

    return values(type_name)


def _ours(type_name: str) -> dict:
    cls = import_message(type_name)

    def plain(msg: object) -> object:
        if hasattr(msg, "get_fields_and_field_types"):
            return {f: plain(getattr(msg, f)) for f in msg.get_fields_and_field_types()}
        if isinstance(msg, list):
            return [plain(v) for v in msg]
        return msg

    def build(name: str, values: dict) -> object:
        kinds = dict(fielddefs(name)[1])
        kwargs = {}
        for field, value in values.items():
            kind, spec = kinds[field]
            inner = spec[0] if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE) else (kind, spec)
            if inner[0] == Nodetype.NAME:
                value = ([build(inner[1], v) for v in value] if isinstance(value, list)
                         else build(inner[1], value))
            kwargs[field] = value
        return import_message(name)(**kwargs)

    constants = {c: v for c, _, v in fielddefs(type_name)[0]}
    return {"fields": [f.name for f in cls._FIELDS], "constants": constants,
            "defaults": plain(cls()),
            "cdr": build(type_name, _sample_values(type_name)).serialize().hex()}


def test_generated_classes_equal_rosidls(ros2) -> None:
    """nh_msgs (from the repository's .msg files) and the other published types: the
    same fields, constants and defaults as rosidl's classes, the same bytes as rclpy."""
    request = [{"type": t, "values": _sample_values(t)} for t in PUBLISHED]
    proc = subprocess.run([ros2.python, str(HERE / "rosidl_reference.py")],
                          input=json.dumps(request), env=ros2.env(), capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    reference = json.loads(proc.stdout)
    for type_name in PUBLISHED:
        ours, theirs = _ours(type_name), reference[type_name]
        for key in ("fields", "constants", "defaults", "cdr"):
            assert ours[key] == theirs[key], f"{type_name} {key}: ours {ours[key]!r}, " \
                                             f"rosidl's {theirs[key]!r}"
