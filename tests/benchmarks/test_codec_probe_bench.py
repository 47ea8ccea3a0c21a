"""The compiled-codec probe decodes what the generated codec decodes, and refuses what
it refuses: otherwise its figures (``benchmarks/codec_probe_bench.py``) would time a
different decoder."""

from __future__ import annotations

import shutil
import struct
import sysconfig
from pathlib import Path

import codec_probe_bench as bench
import pytest

pytestmark = pytest.mark.skipif(
    shutil.which("cc") is None or not Path(sysconfig.get_paths()["include"], "Python.h").exists(),
    reason="needs a C compiler and Python's headers",
)


@pytest.fixture(scope="module")
def probe(tmp_path_factory: pytest.TempPathFactory):  # noqa: ANN201
    return bench.build_probe(tmp_path_factory.mktemp("ccodec"))


@pytest.mark.parametrize("typename", bench.HOT_TYPES)
def test_the_probe_decodes_the_same_message(probe, typename: str) -> None:  # noqa: ANN001
    msg = bench.sample(typename)
    data = msg.serialize()
    got = probe.decode(bench.program(typename), data)
    assert type(got) is type(msg)
    assert got == msg == type(msg).deserialize(data)


@pytest.mark.parametrize("typename", bench.HOT_TYPES)
def test_the_probe_refuses_truncated_and_foreign_samples(probe, typename: str) -> None:  # noqa: ANN001
    msg = bench.sample(typename)
    data = msg.serialize()
    ops = bench.program(typename)
    for cut in range(4, len(data)):  # each type's last field is fixed-size or a count
        with pytest.raises((ValueError, struct.error)):  # the generated codec refuses too
            type(msg).deserialize(data[:cut])
        with pytest.raises(ValueError):
            probe.decode(ops, data[:cut])
    with pytest.raises(ValueError, match="XCDR1"):
        probe.decode(ops, b"\x00\x00" + data[2:])  # big-endian header


def test_the_probe_refuses_a_count_beyond_the_sample(probe) -> None:  # noqa: ANN001
    msg = bench.sample("sensor_msgs/msg/JointState")
    data = msg.serialize()
    # name's count follows the stamp (8 bytes) and the frame id (4 + n + 1, aligned 4)
    off = 4 + 8 + 4 + len(msg.header.frame_id) + 1
    off += -(off - 4) % 4
    assert int.from_bytes(data[off:off + 4], "little") == len(msg.name)
    bad = data[:off] + (2**31).to_bytes(4, "little") + data[off + 4:]
    with pytest.raises(ValueError, match="sequence length"):
        probe.decode(bench.program("sensor_msgs/msg/JointState"), bad)


def test_a_field_kind_the_probe_does_not_read_builds_no_program() -> None:
    with pytest.raises(NotImplementedError):
        bench.program("sensor_msgs/msg/Image")  # uint8[] data, uint32, string, ...
