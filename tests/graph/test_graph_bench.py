"""The graph benchmark's parts run and report sane figures (so the bench does not rot;
its numbers are checked by nobody but the reader: the machine is shared)."""

from __future__ import annotations

import os

from nh_bringup import graph_bench


def test_machine_floor_measures_a_500hz_loop_and_stalls() -> None:
    m = graph_bench.machine_floor(seconds=0.3)
    assert 140 <= m["sleep_loop_periods"] <= 160  # 0.3 s at 500 Hz, whatever the misses
    assert 0 <= m["sleep_loop_missed_fraction"] < 1
    assert 0 < m["cpu_per_wake_us"] < 2000
    assert m["stalls_over_1ms_per_s"] >= 0 and m["stall_max_ms"] >= 0


def test_relay_and_timer_node_run_as_processes(domain_id: int) -> None:
    one_cpu = {min(os.sched_getaffinity(0))}
    relay = graph_bench.relay_benchmark(loops=200, domain_id=domain_id, cpus=one_cpu)
    assert relay["loops"] == 200 and relay["loops_per_s"] > 50
    cpu = graph_bench.timer_node_cpu(hz=100.0, seconds=1.0, domain_id=domain_id)
    assert 0 < cpu < 1


def test_report_lists_every_figure() -> None:
    graph = {"steps_per_s": 800.0, "real_time_factor": 1.6,
             "cpu_fraction_per_node": {"plant": 0.3}, "cpu_fraction_total": 0.3}
    realtime = {**graph, "latency_ms": {"p50": 1.0, "p99": 1.5},
                "period_ms": {"mean": 2.0, "jitter_p99": 0.5}, "missed_deadlines": 5,
                "missed_deadline_fraction": 0.001, "late_commands": 7,
                "late_command_fraction": 0.0014}
    result = {"machine": {"sleep_loop_missed_fraction": 0.05, "cpu_per_wake_us": 100.0,
                          "stalls_over_1ms_per_s": 4.0, "stall_max_ms": 12.0},
              "relay_three_hop": {"loops_per_s": 2000.0}, "relay_one_cpu": {"loops_per_s": 4000.0},
              "timer_node_100hz_cpu": 0.03, "lockstep": graph, "realtime": realtime,
              "lockstep_vs_relay": 0.4}
    rows = dict(graph_bench.report_rows(result))
    assert rows["machine: bare 500 Hz sleep loop"].startswith("5.00% missed deadlines")
    assert rows["lockstep graph"].startswith("800 steps/s = 1.60x real time")
    assert rows["missed deadlines"] == "5 (0.10%)"
    assert "4000" in rows["raw DDS three-hop relay"]
    assert graph_bench.format_report(result).count("\n") == len(rows) - 1
