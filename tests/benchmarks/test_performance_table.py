"""The README's performance table is the rendering of the committed results, and its
verdicts follow the targets (``benchmarks/targets.py``, ``benchmarks/performance_table.py``)."""

from __future__ import annotations

import performance_table as pt
import pytest
import targets
from targets import Target


def test_readme_table_is_rendered_from_the_committed_results() -> None:
    rendered = pt.render(*pt.load())
    current = pt.readme_block(pt.README.read_text())
    assert current == rendered, (
        "README.md's performance table is not what results/graph.json and results/perf.json "
        "give: run ./nh python benchmarks/performance_table.py --write")


@pytest.mark.parametrize(("target", "value", "met"), [
    (Target("a", 3000, "", at_least=True), 3000, True),
    (Target("a", 3000, "", at_least=True), 2999.9, False),
    (Target("b", 0.3, "cores"), 0.3, False),  # strict: "< 0.3"
    (Target("b", 0.3, "cores"), 0.2999, True),
    (Target("c", 10, "us", inclusive=True), 10, True),
    (Target("c", 10, "us", inclusive=True), 10.01, False),
    (Target("d", 0.1, "%", scale=100), 0.0009, True),  # stored as a fraction
    (Target("d", 0.1, "%", scale=100), 0.0011, False),
    (Target("d", 0.1, "%", scale=100), None, None),
])
def test_target_judges_its_bound(target: Target, value: float | None, met: bool | None) -> None:
    assert target.met(value) is met


def test_target_text_names_operator_bound_and_unit() -> None:
    assert Target("x", 3000, "", at_least=True, note="6x real time").text == (
        ">= 3000 (6x real time)")
    assert Target("x", 0.3, "cores").text == "< 0.3 cores"
    assert Target("x", 10, "us", inclusive=True).text == "<= 10 us"
    assert Target("x", 2e6, "system-steps/s", at_least=True).text == ">= 2e6 system-steps/s"
    assert Target("x", 70, "%", at_least=True, scale=100).text == ">= 70%"


def test_spread_verdict_counts_the_repeats_that_met() -> None:
    t = Target("x", 3000, "", at_least=True)
    assert pt._judge_spread(t, {"min": 2678, "median": 2999, "max": 3255, "n": 3}) == (
        "not met at the median (1 of 3 repeats)")
    assert pt._judge_spread(t, {"min": 3001, "median": 3100, "max": 3255, "n": 3}) == (
        "met at the median (3 of 3 repeats)")
    assert pt._judge_spread(t, {"min": 1, "median": 3100, "max": 4000, "n": 5}) == (
        "met at the median (5 repeats)")
    assert pt._judge_spread(t, {"min": None, "median": None, "max": None, "n": 0}) == (
        "not measured")


def test_per_item_verdict_names_what_misses() -> None:
    t = targets.PERF["stabilizer.compute"]
    assert pt._judge_each(t, {"two_wheel": 6.3, "car": 9.6}, "systems") == (
        "met for all 2 systems")
    assert pt._judge_each(t, {"two_wheel": 6.3, "car": 17.1, "space": 10.5}, "systems") == (
        "met for 1 of 3 systems (not: car, space)")


def test_the_graph_bench_prints_the_same_targets() -> None:
    import graph_bench

    labels = {c.label for c in graph_bench.configurations(with_rclpy=False)}
    assert {label for label, _ in targets.GRAPH} <= labels
    assert graph_bench.TARGETS == {key: t.text for key, t in targets.GRAPH.items()}


def test_check_mode_reports_a_stale_readme(tmp_path, monkeypatch, capsys) -> None:
    stale = tmp_path / "README.md"
    block = pt.render(*pt.load())
    stale.write_text("intro\n" + block.replace("steps/s", "steps per s", 1) + "\nrest\n")
    monkeypatch.setattr(pt, "README", stale)
    assert pt.main(["--check"]) == 1
    assert "performance_table.py --write" in capsys.readouterr().err
    assert pt.main(["--write"]) == 0
    assert stale.read_text() == "intro\n" + block + "\nrest\n"
    assert pt.main(["--check"]) == 0


def test_each_run_carries_its_floor_and_the_compiled_rows_say_so() -> None:
    """A figure is read against the machine it ran on: the graph rows end with the sleep
    loop run beside them, the perf rows with the yardstick; a compiled core's row is
    labelled as the parameter a user sets."""
    graph, perf = pt.load()
    figures = {row[0]: row[1] for row in pt.graph_rows(graph) + pt.perf_rows(perf)}
    floor = figures["the graph run's floor (500 Hz Python sleep loop beside each repeat)"]
    wake = [loop["cpu_per_wake_us"] for loop in graph["data"]["sleep_loops"]["normal"]]
    assert floor.startswith(f"{min(wake):.0f} / ") and "CPU per wake-up" in floor
    assert any(name.startswith("the perf run's yardstick") for name in figures)
    calls = perf["data"]["calls"]
    for key in targets.COMPILED_PER_CALL:
        target = targets.PER_CALL[key]
        compiled_row = target.figure + ", `core: compiled`"
        assert (compiled_row in figures) == all(key in calls[s] for s in calls), key
    python_rows = {targets.PER_CALL[k].figure for k in targets.PER_CALL
                   if k not in targets.COMPILED_PER_CALL}
    assert python_rows <= set(figures)


def test_the_compiled_three_process_ratio_is_judged_like_the_python_one() -> None:
    graph, _ = pt.load()
    data = {**graph["data"], "lockstep_vs_relay_compiled_spread": {
        "min": 0.52, "median": 0.61, "max": 0.74, "n": 3}}
    rows = {row[0]: row[1:] for row in pt.graph_rows({**graph, "data": data})}
    label = targets.RELAY_RATIO.figure + ", `core: compiled`"
    assert rows[label] == ["52 / 61 / 74 %", ">= 70%", "not met at the median (1 of 3 repeats)"]
    if "lockstep_vs_relay_compiled_spread" not in graph["data"]:  # a run before it was taken
        assert label not in {row[0] for row in pt.graph_rows(graph)}
