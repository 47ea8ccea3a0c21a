"""Recorder throughput: ``./nh python benchmarks/bag_bench.py [--seconds 60] [--rate 500]``.

Writes 5 topics x ``rate`` Hz x ``seconds`` of simulated traffic (``samples.sim_messages``)
as fast as possible and prints sustained messages/s and MB/s, separately for the writer
alone (payloads serialized beforehand) and for serialize + write, then the file size and
how long the recovering reader and the structural check take on the result.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from nh_bag.check import check_structure
from nh_bag.reader import open_bag
from nh_bag.writer import BagWriter

# The synthetic traffic is the bag tests' own (one generator for tests and benchmark).
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src" / "nh_bag" / "test"))
from bag_samples import TOPICS, make_typestore, nh_msgs_sources, sim_messages  # noqa: E402


def _writer(path: Path, store: object, compression: str) -> BagWriter:
    writer = BagWriter(path, metadata={"benchmark": "benchmarks/bag_bench.py"},
                       compression=compression, flush_every_s=1.0)
    for topic, type_name in TOPICS.items():
        writer.add_topic_from_typestore(topic, type_name, store, sources=nh_msgs_sources())
    return writer


def run(seconds: float, rate: float, compression: str, out_dir: Path) -> list[str]:
    """Run the benchmark; returns the report lines."""
    store = make_typestore()
    t0 = time.perf_counter()
    payloads = [
        (topic, stamp, store.serialize_cdr(msg, TOPICS[topic]))  # type: ignore[attr-defined]
        for topic, stamp, msg in sim_messages(store, rate_hz=rate, duration_s=seconds)
    ]
    t_ser = time.perf_counter() - t0
    n = len(payloads)
    payload_mb = sum(len(p[2]) for p in payloads) / 1e6

    path = out_dir / "bench.mcap"
    t0 = time.perf_counter()
    with _writer(path, store, compression) as writer:
        for topic, stamp, data in payloads:
            writer.write(topic, data, stamp)
    t_write = time.perf_counter() - t0
    size_mb = path.stat().st_size / 1e6

    path2 = out_dir / "bench_serialize.mcap"
    t0 = time.perf_counter()
    with _writer(path2, store, compression) as writer:
        for topic, stamp, msg in sim_messages(store, rate_hz=rate, duration_s=seconds):
            writer.write(topic, store.serialize_cdr(msg, TOPICS[topic]), stamp)  # type: ignore[attr-defined]
    t_both = time.perf_counter() - t0

    t0 = time.perf_counter()
    with open_bag(path) as bag:
        read = sum(1 for _ in bag)
        damage = len(bag.damage)
    t_read = time.perf_counter() - t0
    t0 = time.perf_counter()
    report = check_structure(path)
    t_check = time.perf_counter() - t0

    need = len(TOPICS) * rate
    return [
        f"traffic: {len(TOPICS)} topics x {rate:g} Hz x {seconds:g} s = {n} messages, "
        f"{payload_mb:.1f} MB of CDR (building + serializing them took {t_ser:.2f} s)",
        f"writer only ({compression}):   {n / t_write:,.0f} msg/s, "
        f"{payload_mb / t_write:.1f} MB/s payload  ({t_write:.2f} s; "
        f"{n / t_write / need:.0f}x the {need:,.0f} msg/s a real-time run needs)",
        f"serialize + write:   {n / t_both:,.0f} msg/s, {payload_mb / t_both:.1f} MB/s payload"
        f"  ({t_both:.2f} s)",
        f"file: {size_mb:.1f} MB ({size_mb / payload_mb:.2f} x payload; message indexes "
        "included)",
        f"read back (open_bag, all chunks verified): {read} messages in {t_read:.2f} s "
        f"({read / t_read:,.0f} msg/s), damage items: {damage}",
        f"check_structure: {'OK' if report.ok else 'DAMAGED'} in {t_check:.2f} s",
    ]


def main(argv: list[str] | None = None) -> int:
    """CLI entry."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--rate", type=float, default=500.0)
    parser.add_argument("--compression", default="zstd", choices=["zstd", "lz4", "none"])
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        for line in run(args.seconds, args.rate, args.compression, Path(tmp)):
            print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
