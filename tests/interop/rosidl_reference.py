"""What real rosidl generated for some message types, for test_type_hashes.py.

Run with a sourced Jazzy (real rclpy and the built ros2_ws). Reads a JSON list of
``{"type": "pkg/msg/Type", "values": {...}}`` on stdin and prints, per type, the
generated class's field names, constants, default values and the CDR bytes of a
message set to ``values`` (rclpy's own serializer).
"""

from __future__ import annotations

import json
import sys

from rclpy.serialization import serialize_message
from rosidl_runtime_py.convert import message_to_ordereddict
from rosidl_runtime_py.set_message import set_message_fields
from rosidl_runtime_py.utilities import get_message


def describe(type_name: str, values: dict) -> dict:
    cls = get_message(type_name)
    meta = type(cls)
    constants = getattr(meta, f"_{meta.__name__}__constants", {})
    msg = cls()
    set_message_fields(msg, values)
    return {"fields": list(cls.get_fields_and_field_types()),
            "constants": {k: v for k, v in constants.items()},
            "defaults": json.loads(json.dumps(message_to_ordereddict(cls()))),
            "cdr": serialize_message(msg).hex()}


if __name__ == "__main__":
    requests = json.load(sys.stdin)
    json.dump({r["type"]: describe(r["type"], r["values"]) for r in requests}, sys.stdout)
