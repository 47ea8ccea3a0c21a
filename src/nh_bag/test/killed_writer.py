"""Child process for the SIGKILL test: records sample traffic in real time until killed.

Usage: python killed_writer.py OUT.mcap FLUSH_EVERY_S
Prints ``flushed F written W`` lines (F = messages known to be on disk).
"""

from __future__ import annotations

import sys
import time

# Run as a script: its own directory (this test/) is sys.path[0], so bag_samples imports.
from bag_samples import TOPICS, make_typestore, nh_msgs_sources, sim_messages
from nh_bag.writer import BagWriter


def main() -> None:
    path, flush_every = sys.argv[1], float(sys.argv[2])
    store = make_typestore()
    writer = BagWriter(path, metadata={"seed": 7, "system": "car"}, chunk_size=1 << 30,
                       flush_every_s=flush_every)
    for topic, type_name in TOPICS.items():
        writer.add_topic_from_typestore(topic, type_name, store, sources=nh_msgs_sources())
    start = time.monotonic()
    for n, (topic, stamp, msg) in enumerate(sim_messages(store, duration_s=60.0), start=1):
        while time.monotonic() - start < stamp / 1e9:
            time.sleep(0.001)
        writer.write(topic, store.serialize_cdr(msg, TOPICS[topic]), stamp)
        if n % 25 == 0:
            print(f"flushed {writer.flushed_messages} written {n}", flush=True)


if __name__ == "__main__":
    main()
