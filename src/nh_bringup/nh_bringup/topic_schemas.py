"""The ``ros2msg`` schema text and type hash of a message type, the same for the bag and
the live view, on either backend.

On real rclpy the texts are the installed ``.msg`` files (ament index
``share/<pkg>/msg/<Type>.msg``), concatenated as rosbag2's LocalMessageDefinitionSource
does; nothing of the project's runtime, cyclonedds or rosbags is imported. On the
project's runtime they come from its interfaces module (the same files for project
types, rosbags' Jazzy store for standard ones) with its RIHS01 hashes.
"""

from __future__ import annotations

from collections.abc import Callable

from nh_bag.message_definition import ament_msg_text, message_definition_text


def definition_source(backend: str) -> Callable[[str], tuple[str, str]]:
    """``type name -> (schema text, RIHS01 hash or "")`` for ``backend`` (rclpy or dds)."""
    if backend == "rclpy":
        def from_ament(type_name: str) -> tuple[str, str]:
            return message_definition_text(type_name, None, ament_msg_text), ""

        return from_ament

    from nh_dds_runtime.interfaces import definition_text, import_message, typestore

    store = typestore()

    def from_runtime(type_name: str) -> tuple[str, str]:
        import_message(type_name)  # registers project types in the typestore
        text = message_definition_text(type_name, store, definition_text)
        return text, store.hash_rihs01(type_name)

    return from_runtime
