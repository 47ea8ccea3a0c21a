"""Put recorded messages back in the order their publishers sent them (by header stamp).

The recorder logs each message at its receive time, but one executor drains
several readers, so a burst on one topic can be logged ahead of another
topic's messages of the same instants (seen in lockstep bags:
``/joint_states`` k..k+22 logged before ``/odom`` k).  Each topic's own order
is intact.  The controllers pair states by stamp with bounded memory
(``StampPairer`` depth 16), so feeding them the log order loses pairs that
the live nodes had.  :func:`publication_order` sorts by header stamp instead:

- key ``(epoch, stamp, topic rank, log index)``; ``/clock`` ranks first (the
  plant publishes it before the state of the same instant);
- a message without a stamp (``Float64MultiArray``) takes the largest stamp
  seen before it in log order;
- an epoch starts whenever a stamp lies more than ``jump_ns`` before the
  largest one seen (a restarted plant), so two runs in one bag never interleave.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from nh_kinematics.ros_messages import NS_PER_S, stamp_ns

CLOCK_TOPIC = "/clock"


def message_stamp(msg: Any) -> int | None:
    """Header stamp (or ``/clock`` value) of a deserialized message in ns, else None."""
    header = getattr(msg, "header", None)
    if header is not None and hasattr(header, "stamp"):
        return stamp_ns(header.stamp)
    clock = getattr(msg, "clock", None)
    if clock is not None and hasattr(clock, "sec"):
        return stamp_ns(clock)
    return None


def topic_ranks(topics: Sequence[str]) -> list[int]:
    """Rank per message: ``/clock`` 0, other topics by first appearance (1, 2, ...)."""
    order: dict[str, int] = {CLOCK_TOPIC: 0}
    out = []
    for topic in topics:
        if topic not in order:
            order[topic] = len(order)
        out.append(order[topic])
    return out


def publication_order(
    stamps: Sequence[int | None], ranks: Sequence[int], jump_ns: int = NS_PER_S
) -> list[int]:
    """Indices of messages (given in log order) sorted into publication order."""
    keys: list[tuple[int, int, int, int]] = []
    epoch, high = 0, None
    for i, (stamp, rank) in enumerate(zip(stamps, ranks, strict=True)):
        if stamp is None:
            key_stamp = high if high is not None else 0
        else:
            if high is not None and stamp < high - jump_ns:
                epoch, high = epoch + 1, stamp
            else:
                high = stamp if high is None else max(high, stamp)
            key_stamp = stamp
        keys.append((epoch, key_stamp, rank, i))
    return sorted(range(len(keys)), key=keys.__getitem__)
