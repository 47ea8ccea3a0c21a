"""Figures of all four systems, and the analysis CLI on several bags (real and synthetic)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from nh_analysis.__main__ import main as analyze
from nh_analysis.figures import write_figures
from nh_analysis.run_data import load_run
from synthetic_bag import kinematic_run, run_metadata, write_bag

SYSTEMS = ("two_wheel", "car", "hopping", "space")
PNG = b"\x89PNG\r\n\x1a\n"
MIN_BYTES = 15_000  # an empty axes PNG is ~5 kB; a drawn figure is several times that


@pytest.fixture(scope="module")
def system_bags(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("systems")
    return {name: write_bag(root / f"{name}.mcap", name, kinematic_run(name),
                            run_metadata(name, 0.02)) for name in SYSTEMS}


def _check_png(path: Path) -> None:
    data = path.read_bytes()
    assert data[:8] == PNG, path
    assert len(data) > MIN_BYTES, f"{path.name}: only {len(data)} bytes"


def test_figures_for_every_system(system_bags: dict[str, Path], tmp_path: Path) -> None:
    runs = [load_run(p) for p in system_bags.values()]
    assert all(r.states.stamp_ns.size == 300 for r in runs)
    written = write_figures(runs, tmp_path, snapshots=6)
    # 3 per run + one phase portrait per system + one rho figure
    assert len(written) == 3 * 4 + 4 + 1 == len(list(tmp_path.glob("*.png")))
    names = {p.name for p in written}
    for system in SYSTEMS:
        assert {f"{system}_configuration.png", f"{system}_snapshots.png",
                f"{system}_effort_tracking.png", f"phase_{system}.png"} <= names
    assert "rho.png" in names
    for p in written:
        _check_png(p)


def test_cli_several_bags_table_json_and_figures(graph_bag: Path, system_bags: dict[str, Path],
                                                 tmp_path: Path, capsys) -> None:
    out = tmp_path / "fig"
    analyze([str(graph_bag), str(system_bags["car"]), "--out", str(out), "--json",
             str(tmp_path / "m.json"), "--distances", "0.5,0.05", "--snapshots", "5"])
    text = capsys.readouterr().out
    assert "== comparison" in text
    assert "stay <= 0.05 [s]" in text and "rho stay <= 0.5 [s]" in text
    doc = json.loads((tmp_path / "m.json").read_text())
    assert [m["run"]["system"] for m in doc["runs"]] == ["two_wheel", "car"]
    graph = doc["runs"][0]
    assert graph["timing"]["states"] == 1001 and graph["timing"]["unanswered_states"] == 0
    assert graph["timing"]["mode"] == "lockstep"
    assert graph["data"]["damaged"] is False
    assert [w["distance"] for w in graph["convergence"]["within"]] == [0.5, 0.05]
    pngs = sorted(out.glob("*.png"))
    assert len(pngs) == 3 * 2 + 2 + 1
    for p in pngs:
        _check_png(p)


def test_cli_rejects_a_file_that_is_not_a_bag(tmp_path: Path, capsys) -> None:
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"definitely not an mcap file")
    with pytest.raises(SystemExit) as exc:
        analyze([str(junk), "--no-figures"])
    assert exc.value.code == 2
    assert "not an MCAP file" in capsys.readouterr().err
