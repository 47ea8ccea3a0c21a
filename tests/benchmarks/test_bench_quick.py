"""The benchmark harness runs end to end in its reduced (--quick) form (so it does not rot)."""

from __future__ import annotations

import json

import bench


def test_bench_quick_writes_every_section(tmp_path) -> None:
    """On the numpy engine: the quick batches are small, where each compiled
    configuration would cost its compile (tests/experiments hold the engines equal; the
    perf section still times the compiled one)."""
    lines: list[str] = []
    bench.run(list(bench.SECTIONS), quick=True, out=tmp_path, log=lines.append,
              engine="numpy")
    for name in bench.SECTIONS:
        data = json.loads((tmp_path / f"{name}.json").read_text())
        assert data["section"] == name and data["quick"] is True
        assert data["machine"]["cpu_model"] and data["machine"]["numpy"]
        assert data["machine"]["git_commit"]
        assert "|---|" in (tmp_path / f"{name}.md").read_text() or name == "plots"
    md = (tmp_path / "bench.md").read_text()
    assert all(f"section `{n}`" in md for n in bench.SECTIONS)
    repro = json.loads((tmp_path / "reproduction.json").read_text())["data"]
    assert set(repro) == set(bench.SYSTEMS)
    row = repro["two_wheel"]["rows"][0]
    assert {"settle_0.1", "rho_final", "effort_peak", "effort_rms", "offset_final"} <= set(row)
    for png in ("reproduction_rho.png", "comparison_two_wheel.png",
                "comparison_two_wheel_disturbed.png"):
        assert (tmp_path / png).stat().st_size > 10_000
    perf = json.loads((tmp_path / "perf.json").read_text())["data"]
    # (How long it takes is a figure of the machine, not a test: it is in the log lines.)
    assert perf["batch"]["two_wheel"][-1]["system_steps_per_s_wall"] > 0
    # the per-call table carries its machine floor: the yardstick timed in the same passes
    assert all(perf["calls"][s]["yardstick"]["median_us"] > 0 for s in perf["calls"])
    assert "yardstick" in (tmp_path / "perf.md").read_text()
    engine = perf["engines"]["two_wheel"]  # None without numba (the report says so)
    assert engine is None or (engine["compiled"] > 0 and engine["max_abs_difference"] < 1e-9)
    assert ("compiled engine" if engine is None else "compiled, 1 thread") in (
        tmp_path / "perf.md").read_text()
    # the compiled cores (core: compiled) timed per call and at start-up, one system quick
    startup = perf["core_startup"]  # None without numba
    if startup is not None:
        assert perf["calls"]["two_wheel"]["CompiledPlant.step"]["median_us"] > 0
        assert "CompiledStabilizer.compute" not in perf["calls"]["car"]
        assert startup["load"]["two_wheel"]["from_cache"] == [True, True]
        assert "stabilizer: load" in (tmp_path / "perf.md").read_text()


def test_sections_can_be_selected_and_added(tmp_path) -> None:
    calls = []

    def _extra(ctx: bench.BenchContext) -> bench.SectionOutput:
        calls.append(ctx.quick)
        return bench.SectionOutput("| a |\n|---|\n| 1 |", {"a": 1})

    bench.register(bench.Section("extra_test", "Extra", _extra))
    try:
        assert bench.main(["--quick", "--only", "extra_test", "--out", str(tmp_path)]) == 0
    finally:
        bench.SECTIONS.pop("extra_test")
    assert calls == [True]
    assert json.loads((tmp_path / "extra_test.json").read_text())["data"] == {"a": 1}
    assert "Extra" in (tmp_path / "bench.md").read_text()


def test_the_bench_engine_reaches_the_method_and_baseline_runs(monkeypatch) -> None:
    from nh_experiments import baselines, reproduction

    seen: dict[str, str] = {}
    monkeypatch.setattr(reproduction, "run_method", lambda *a, engine: seen.setdefault(
        "method", engine))
    monkeypatch.setattr(baselines, "run_baselines", lambda *a, engine: seen.setdefault(
        "baselines", engine))
    monkeypatch.setattr(baselines, "run_heavy", lambda *a, engine: seen.setdefault(
        "heavy", engine))
    ctx = bench.BenchContext(quick=True, out=None, engine="compiled")
    ctx.baselines("two_wheel")
    ctx.heavy("car")
    assert seen == {"method": "compiled", "baselines": "compiled", "heavy": "compiled"}
