"""``python -m nh_bag.info FILE``: a ``ros2 bag info`` style summary of one bag.

Layout follows rosbag2_py ``format_bag_metadata.cpp`` (Jazzy): 19-column labels, sizes
in KiB/MiB, times as local date + seconds; then the ``nh_run`` parameters and any damage.
Counts are the messages actually readable (the reader verifies every chunk).
"""

from __future__ import annotations

import sys
import time

from .reader import Bag, BagError, open_bag

_INDENT = " " * 19


def _size(n: int) -> str:
    units = ["B", "KiB", "MiB", "GiB", "TiB"]
    size, i = float(n), 0
    while size >= 1024 and i < 4:
        size, i = size / 1024, i + 1
    return f"{size:.0f} {units[i]}" if i == 0 else f"{size:.1f} {units[i]}"


def _seconds(ns: int) -> str:
    return f"{ns // 1_000_000_000}.{ns % 1_000_000_000:09d}"


def _stamp(ns: int) -> str:
    local = time.localtime(ns // 1_000_000_000)
    day = time.strftime("%b", local) + f" {local.tm_mday:2d} " + time.strftime("%Y", local)
    clock = time.strftime("%H:%M:%S", local) + f".{ns % 1_000_000_000:09d}"
    return f"{day} {clock} ({_seconds(ns)})"


def _block(label: str, rows: list[str]) -> list[str]:
    """First row after the label, the rest indented under it."""
    rows = rows or ["-"]
    return [label + rows[0]] + [_INDENT + row for row in rows[1:]]


def format_info(bag: Bag) -> str:
    """The info text for an opened bag."""
    meta = bag.rosbag2_metadata() or {}
    start, end = bag.start_time_ns, bag.end_time_ns
    lines = [
        "",
        f"Files:             {bag.path.name}",
        f"Bag size:          {_size(bag.size)}",
        f"Storage id:        {meta.get('storage_identifier') or 'mcap'}",
        f"ROS Distro:        {meta.get('ros_distro') or 'unknown'}",
        f"Duration:          {_seconds(bag.duration_ns)}s",
        f"Start:             {_stamp(start) if start is not None else '-'}",
        f"End:               {_stamp(end) if end is not None else '-'}",
        f"Messages:          {bag.message_count}",
    ]
    rows = [
        f"Topic: {t.name} | Type: {t.type_name} | Count: {t.message_count} | "
        f"Serialization Format: {t.message_encoding}"
        for t in bag.topics().values()
    ]
    lines += _block("Topic information: ", rows)
    lines += _block("Run (nh_run):      ", [f"{k}: {v}" for k, v in bag.metadata().items()])
    lines.append(f"Recorded by:       {bag.library or '-'} (profile {bag.profile or '-'})")
    lines += _block("Damage:            ", [str(d) for d in bag.damage] or ["none"])
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """CLI entry; exit 1 when the bag is damaged or unreadable."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1 or args[0] in ("-h", "--help"):
        print("usage: python -m nh_bag.info BAG  (a bag directory, run directory or .mcap)")
        return 0 if args and args[0] in ("-h", "--help") else 2
    try:
        with open_bag(args[0]) as bag:
            print(format_info(bag))
            return 0 if bag.ok else 1
    except BagError as exc:
        print(exc)
        return 1


if __name__ == "__main__":
    sys.exit(main())
