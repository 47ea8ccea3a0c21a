"""Truncated and corrupted bags: the damage is reported, everything readable is analysed."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from mcap.reader import make_reader
from nh_analysis.__main__ import main as analyze
from nh_analysis.run_data import load_run
from nh_bag.reader import open_bag
from synthetic_bag import kinematic_run, run_metadata, write_bag


@pytest.fixture(scope="module")
def chunky_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """300 samples in many small chunks."""
    path = tmp_path_factory.mktemp("chunky") / "chunky.mcap"
    return write_bag(path, "two_wheel", kinematic_run("two_wheel"), run_metadata("two_wheel",
                     0.02), chunk_size=8 * 1024)


def _cut(src: Path, dst: Path, size: int) -> Path:
    dst.write_bytes(src.read_bytes()[:size])
    return dst


def _analyse(path: Path, tmp_path: Path, capsys, figures: bool = False) -> tuple[str, dict]:
    js = tmp_path / f"{path.stem}.json"
    extra = ["--out", str(tmp_path / f"{path.stem}_fig")] if figures else ["--no-figures"]
    analyze([str(path), "--json", str(js), *extra])
    return capsys.readouterr().out, json.loads(js.read_text())["runs"][0]


@pytest.mark.parametrize("fraction", [0.3, 0.6, 0.9, 0.9999])
def test_truncated_bag_is_reported_and_analysed(chunky_bag: Path, tmp_path: Path, capsys,
                                                fraction: float) -> None:
    size = chunky_bag.stat().st_size
    cut = _cut(chunky_bag, tmp_path / f"cut{int(fraction * 1e4)}.mcap", int(size * fraction))
    with open_bag(cut) as bag:
        damage = list(bag.damage)
        counts = bag.counts()
    assert damage and damage[0].kind == "truncated"
    text, m = _analyse(cut, tmp_path, capsys, figures=fraction == 0.3)
    assert "DAMAGED BAG" in text
    for d in damage:  # the BagDamage list, verbatim
        assert f"[{d.kind}] at byte {d.offset}: {d.detail}" in text
    assert [d["detail"] for d in m["data"]["damage"]] == [d.detail for d in damage]
    pairs = min(counts["/joint_states"], counts["/odom"])
    states = m["timing"]["states"]
    assert pairs - 1 <= states <= pairs and states > 0
    if fraction < 0.7:
        assert states < 300  # data chunks were lost, not just the summary
    assert m["convergence"]["final_time_s"] == pytest.approx((states - 1) * 0.02)
    assert m["run"]["system"] == "two_wheel"
    if fraction == 0.3:  # a partial run still gets its 3 + 1 + 1 figures
        assert len(list((tmp_path / f"{cut.stem}_fig").glob("*.png"))) == 5


def test_bag_cut_inside_the_header_recovers_nothing(chunky_bag: Path, tmp_path: Path,
                                                    capsys) -> None:
    cut = _cut(chunky_bag, tmp_path / "tiny.mcap", 5)
    text, m = _analyse(cut, tmp_path, capsys)
    assert "DAMAGED BAG" in text and "recovered nothing" in text
    assert m["timing"]["states"] == 0 and m["run"]["system"] == "unknown"
    assert m["convergence"]["final_distance"] is None


def test_corrupted_chunk_is_skipped_and_the_rest_analysed(chunky_bag: Path,
                                                          tmp_path: Path, capsys) -> None:
    data = bytearray(chunky_bag.read_bytes())
    # zero 64 bytes in the middle of the middle chunk's compressed records (located with
    # the independent mcap reader, so the hit does not depend on the bag's content)
    with chunky_bag.open("rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    chunk = chunks[len(chunks) // 2]
    mid = chunk.chunk_start_offset + chunk.chunk_length // 2
    data[mid:mid + 64] = bytes(64)
    bad = tmp_path / "corrupt.mcap"
    bad.write_bytes(bytes(data))
    run = load_run(bad)
    assert run.damage and any(d.kind in ("chunk_crc", "chunk", "framing") for d in run.damage)
    text, m = _analyse(bad, tmp_path, capsys)
    assert "DAMAGED BAG" in text
    states = m["timing"]["states"]
    assert 200 < states < 300  # one small chunk lost, the states after it still there
    assert run.states.stamp_ns[-1] == round(299 * 0.02 * 1e9)


@pytest.mark.parametrize("fraction", [0.4, 0.8])
def test_truncated_graph_bag(graph_bag: Path, tmp_path: Path, capsys, fraction: float) -> None:
    """A real recorder bag (chunks closed every 0.1 s) cut short."""
    size = graph_bag.stat().st_size
    cut = _cut(graph_bag, tmp_path / f"graph{int(fraction * 10)}.mcap", int(size * fraction))
    text, m = _analyse(cut, tmp_path, capsys)
    assert "DAMAGED BAG" in text and "[truncated]" in text
    assert 0 < m["timing"]["states"] < 1001
    assert m["run"]["tracker"]["law"] == "adaptive"  # run parameters survived (file start)
