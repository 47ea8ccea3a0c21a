"""What the runtime knows of a node's endpoints, for the node's summary (both backends:
rclpy knows none of it, and these say so with an empty or None answer)."""

from __future__ import annotations

from typing import Any

__all__ = ["publisher_gids", "samples_in_process"]


def publisher_gids(node: Any) -> dict[str, list[str]]:
    """Topic -> the GUIDs (hex) of the node's publishers, for the graph runner's
    per-publisher recording check. The project's runtime knows them; rclpy's Publisher
    exposes none (then {})."""
    out: dict[str, list[str]] = {}
    for pub in getattr(node, "publishers", []):
        gid = getattr(pub, "_gid", None)
        if isinstance(gid, bytes):
            out.setdefault(pub.topic_name, []).append(gid.hex())
    return out


def samples_in_process(node: Any) -> int | None:
    """How many samples the node's subscriptions got from publishers of its own process
    without DDS (the runtime's intra-process delivery); None where there is none."""
    counts = [sub.intra_samples for sub in getattr(node, "subscriptions", [])
              if getattr(sub, "_intra", None) is not None]
    return sum(counts) if counts else None
