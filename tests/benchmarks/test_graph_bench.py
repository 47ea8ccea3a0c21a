"""The graph benchmark's parts run and report sane figures (so the bench does not rot;
its numbers are checked by nobody but the reader: the machine is shared)."""

from __future__ import annotations

import os

import graph_bench
import pytest
from scheduling_probe import can_use_fifo


def test_machine_floor_measures_a_500hz_loop_and_splits_gaps() -> None:
    m = graph_bench.machine_floor(seconds=0.3)
    assert 150 <= m["sleep_loop_periods"] <= 160  # 0.3 s at 500 Hz, whatever the misses
    assert 0 <= m["sleep_loop_late_fraction"] < 1 and 0 <= m["sleep_loop_missed_fraction"] < 1
    assert 0 < m["cpu_per_wake_us"] < 5000
    assert m["stalls_over_1ms_per_s"] == m["gaps_preempted_per_s"] + m["gaps_vcpu_stopped_per_s"]
    assert m["stall_max_ms"] >= 0


def test_sleep_loop_runs_under_fifo_where_allowed() -> None:
    for priority in (0, 50):
        m = graph_bench.sleep_loop(seconds=0.3, priority=priority)
        assert 150 <= m["periods"] <= 160 and 0 <= m["missed"] <= m["periods"], m
        assert 0 < m["cpu_per_wake_us"] < 5000, m
        assert m["fifo"] is bool(priority and can_use_fifo()), m


def test_relay_and_timer_node_run_as_processes(domain_id: int) -> None:
    one_cpu = {min(os.sched_getaffinity(0))}
    relay = graph_bench.relay_benchmark(loops=200, domain_id=domain_id, cpus=one_cpu)
    assert relay["loops"] == 200 and relay["loops_per_s"] > 50
    # the graph's topics: the loop closes only if every role got each of its inputs
    graph = graph_bench.relay_benchmark(loops=200, domain_id=domain_id, topology="graph")
    assert graph["loops"] == 200 and graph["loops_per_s"] > 50
    cpu = graph_bench.timer_node_cpu(hz=100.0, seconds=1.0, domain_id=domain_id)
    assert 0 < cpu < 1


@pytest.mark.parametrize(("plant_apart", "intra_process", "processes"), [
    (False, True, ["container_plant+kinematic_stabilizer+adaptive_tracker"]),
    (True, True, ["plant", "container_kinematic_stabilizer+adaptive_tracker"]),  # robot layout
    (False, False, ["container_plant+kinematic_stabilizer+adaptive_tracker"]),  # over DDS
])
def test_one_composed_graph_configuration_runs(domain_id: int, plant_apart: bool,
                                                intra_process: bool,
                                                processes: list[str]) -> None:
    config = graph_bench.GraphConfig("dds", True, "realtime", plant_apart=plant_apart,
                                     intra_process=intra_process)
    assert ("over DDS" in config.label) is not intra_process
    run = graph_bench.graph_benchmark(config, 1.0, domain_id)
    assert run["exit_code"] == 0 and run["steps"] >= 400, run
    assert sorted(run["cpu_fraction_per_process"]) == sorted(processes), run
    handed_over = run["samples_in_process"]["adaptive_tracker"]  # v_d, in-process or not
    assert (handed_over is not None and handed_over > 0) is intra_process, run
    assert run["latency_ms"]["p50"] > 0


def test_report_lists_every_configuration_with_its_targets() -> None:
    configs = graph_bench.configurations(with_rclpy=False)
    assert {c.label for c in configs} >= {label for label, _ in graph_bench.TARGETS}
    assert len({c.label for c in configs}) == len(configs)  # each its own row
    figures = {"steps_per_s": 800.0, "cpu_total": 0.3, "latency_p50_ms": 1.0,
               "latency_p99_ms": 1.5, "missed_fraction": 0.001, "late_fraction": 0.002}
    table = {c.label: {k: graph_bench.spread([v, 2 * v, 3 * v]) for k, v in figures.items()}
             for c in configs}
    result = {"machine": {"sleep_loop_late_fraction": 0.05, "cpu_per_wake_us": 100.0,
                          "gaps_preempted_per_s": 3.0, "gaps_vcpu_stopped_per_s": 1.0,
                          "stall_max_ms": 12.0},
              "relay_three_hop": {"loops_per_s": 2000.0}, "relay_one_cpu": {"loops_per_s": 4000.0},
              "timer_node_100hz_cpu": 0.03, "rclpy": "no Jazzy", "table": table,
              "lockstep_vs_relay": 0.4, "seconds": 20.0,
              "relay_graph_topics": {"loops_per_s": 2500.0}, "lockstep_vs_graph_relay": 0.32,
              "sleep_loops": {"normal": [{"missed_fraction": 0.002, "late_fraction": 0.003,
                                          "cpu_per_wake_us": 40.0, "fifo": False}],
                              "SCHED_FIFO 50": [{"missed_fraction": 0.0004, "late_fraction": 0.0,
                                                 "cpu_per_wake_us": 35.0, "fifo": False}]}}
    rows = dict(graph_bench.report_rows(result))
    assert rows["machine: 500 Hz absolute-deadline sleep loop"].startswith("5.00% of periods")
    assert rows["lockstep, dds, composed: steps_per_s"] == (
        "800 / 1600 / 2400 (target >= 3000 (6x real time))")
    assert rows["realtime, dds, composed, SCHED_FIFO 50: missed_fraction"].startswith(
        "0.10 / 0.20 / 0.30%")
    assert rows["real rclpy"] == "not measured: no Jazzy"
    assert rows["3-process dds lockstep vs that relay"] == "32%"
    assert rows["machine: 500 Hz sleep loop, SCHED_FIFO 50, 1 x 20 s beside the graph runs"] == (
        "missed 0.04 / 0.04 / 0.04%, > 1 ms late 0.00 / 0.00 / 0.00%, 35 us CPU per wake-up "
        "(FIFO refused)")
    assert graph_bench.format_report(result).count("\n") == len(rows) - 1
    assert graph_bench.spread([3.0, None, 1.0, 2.0]) == {"min": 1.0, "median": 2.0, "max": 3.0,
                                                         "n": 3}


def test_relays_and_ratios_are_reported_repeat_by_repeat() -> None:
    """With relays in every repeat, the rows show their spread and the lockstep/relay
    ratio taken pair by pair (the same repeat's lockstep run over its relay)."""
    relay = {"loops_per_s": 2000.0, "spread": graph_bench.spread([1800.0, 2000.0, 3500.0])}
    result = {"machine": {"sleep_loop_late_fraction": 0.0, "cpu_per_wake_us": 50.0,
                          "gaps_preempted_per_s": 0.0, "gaps_vcpu_stopped_per_s": 0.0,
                          "stall_max_ms": 0.0},
              "relay_three_hop": relay, "relay_one_cpu": {"loops_per_s": 4000.0},
              "timer_node_100hz_cpu": 0.02, "rclpy": "no Jazzy", "table": {}, "seconds": 1.0,
              "lockstep_vs_relay": 0.5,
              "lockstep_vs_relay_spread": graph_bench.spread([0.34, 0.5, 0.61]),
              "lockstep_vs_relay_compiled_spread": graph_bench.spread([0.4, 0.55, 0.72])}
    rows = dict(graph_bench.report_rows(result))
    assert rows["3-process dds lockstep vs relay, core compiled"] == "40 / 55 / 72% (target >= 70%)"
    assert rows["raw three-hop relay"].startswith("1800 / 2000 / 3500 loops/s dds")
    assert rows["3-process dds lockstep vs relay"] == "34 / 50 / 61% (target >= 70%)"


def test_the_relay_ratio_pairs_each_lockstep_run_with_its_own_repeats_relay() -> None:
    lockstep = [{"steps_per_s": 800.0}, {"steps_per_s": 1000.0}, {"steps_per_s": 1500.0}]
    relays = [{"loops_per_s": 2000.0}, {"loops_per_s": 4000.0}, {"loops_per_s": 2500.0}]
    assert graph_bench.lockstep_over_relay(lockstep, relays) == graph_bench.spread(
        [0.4, 0.25, 0.6])
    # a relay that measured nothing gives no ratio (not a division by zero)
    assert graph_bench.lockstep_over_relay(lockstep[:1], [{"loops_per_s": 0.0}])["n"] == 0
