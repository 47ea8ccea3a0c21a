"""Random message values built twice: as our message and as the rosbags reference object.

Both are generated from the same typestore field definitions and the same random
draws, so ``ours.serialize()`` must equal ``typestore.serialize_cdr(reference)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from nh_dds_runtime.interfaces import import_message, typestore
from rosbags.interfaces import Nodetype

DTYPES = {
    "bool": np.bool_, "byte": np.uint8, "char": np.uint8, "uint8": np.uint8, "int8": np.int8,
    "int16": np.int16, "uint16": np.uint16, "int32": np.int32, "uint32": np.uint32,
    "int64": np.int64, "uint64": np.uint64, "float32": np.float32, "float64": np.float64,
}
NON_ASCII = ["é", "ß", "Ω", "日本", "🚀", "ж", " ", "a", "Z", "_", "0"]

# Every interface the project's nodes use, plus a few that exercise other field kinds.
USED_TYPES = [
    "std_msgs/msg/Float64MultiArray",
    "std_msgs/msg/Header",
    "std_msgs/msg/String",
    "sensor_msgs/msg/JointState",
    "nav_msgs/msg/Odometry",
    "geometry_msgs/msg/PoseWithCovariance",
    "geometry_msgs/msg/TwistWithCovariance",
    "rosgraph_msgs/msg/Clock",
    "builtin_interfaces/msg/Time",
    "nh_msgs/msg/ReducedVelocityStamped",
    "nh_msgs/msg/TrackerDiagnostics",
]
EXTRA_TYPES = [
    "rmw_dds_common/msg/ParticipantEntitiesInfo",  # char[16], string<=256, nested sequences
    "sensor_msgs/msg/CameraInfo",  # fixed float64 arrays, uint32
    "sensor_msgs/msg/NavSatFix",  # int8, uint16, fixed covariance, uint8 constants
    "std_msgs/msg/UInt8MultiArray",  # uint8[]
    "geometry_msgs/msg/PolygonStamped",  # float32 inside a sequence of structs
    "diagnostic_msgs/msg/DiagnosticArray",  # byte, nested string sequences
    "std_msgs/msg/Int64MultiArray",
]


def _scalar(base: str, bound: int, rng: np.random.Generator, ascii_only: bool) -> Any:
    if base == "string":
        n = int(rng.integers(0, min(bound, 12) + 1 if bound else 12))
        alphabet = NON_ASCII[6:] if ascii_only or bound else NON_ASCII
        return "".join(alphabet[int(i)] for i in rng.integers(0, len(alphabet), n))
    if base == "bool":
        return bool(rng.random() < 0.5)
    dtype = DTYPES[base]
    if base in ("float32", "float64"):
        value = float(rng.uniform(-1e6, 1e6)) * (10.0 ** int(rng.integers(-8, 8)))
        return float(np.float32(value)) if base == "float32" else value
    info = np.iinfo(dtype)
    high = 127 if base == "byte" else int(info.max)  # rosbags packs byte as signed
    return int(rng.integers(int(info.min), high, endpoint=True, dtype=dtype))


def _length(bound: int, mode: str, rng: np.random.Generator, primitive: bool) -> int:
    if mode == "empty":
        n = 0
    elif mode == "long":
        n = 10_000 if primitive else 300
    else:
        n = int(rng.integers(0, 7))
    return min(n, bound) if bound else n


def build(typename: str, rng: np.random.Generator, mode: str = "random") -> tuple[Any, Any]:
    """(our message, rosbags reference message) with identical field values."""
    store = typestore()
    ours_cls = import_message(typename)
    ref_cls = store.types[typename]
    ours_kw: dict[str, Any] = {}
    ref_kw: dict[str, Any] = {}
    for name, desc in store.fielddefs[typename][1]:
        ours_kw[name], ref_kw[name] = _value(desc, rng, mode)
    return ours_cls(**ours_kw), ref_cls(**ref_kw)


def _value(desc: tuple, rng: np.random.Generator, mode: str) -> tuple[Any, Any]:
    kind, spec = desc
    if kind == Nodetype.BASE:
        v = _scalar(spec[0], spec[1], rng, ascii_only=False)
        return v, v
    if kind == Nodetype.NAME:
        return build(spec, rng, "random" if mode == "long" else mode)
    elem, size = spec
    primitive = elem[0] == Nodetype.BASE and elem[1][0] != "string"
    if kind == Nodetype.ARRAY:
        n = size
    else:
        n = _length(size, mode, rng, primitive or elem[0] == Nodetype.BASE)
    pairs = [_value(elem, rng, mode if mode != "long" else "random") for _ in range(n)]
    ours = [p[0] for p in pairs]
    if primitive:
        return ours, np.array(ours, dtype=DTYPES[elem[1][0]])
    return ours, [p[1] for p in pairs]
