"""Summaries on disk (``nh_node_tools.files``) and the graph runner's summary figures.

- a summary is written atomically (temp file + rename): a reader never sees a partial
  file, a failure is one line (returned and logged), never an exception;
- a reader waits for the finished file while its writer runs;
- the graph summary's distance to the goal wraps headings, as the experiments do (the
  issue's 93.9 rad heading is 93.9 - 30 pi = -0.35 rad from the goal);
- the garbage collector's figures (``GcPauses``): start-up objects frozen, every later
  collection counted and timed (the nodes' summaries carry them,
  tests/graph/test_composition.py), and the graph summary's line counts each process's
  collector once.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import threading
import time
from types import SimpleNamespace

from nh_bringup.graph_config import GraphRun
from nh_bringup.graph_processes import Child
from nh_bringup.graph_summary import collect_summary, format_summary
from nh_node_tools.files import read_summary, write_json_atomic, write_summary


def test_summary_write_is_atomic_and_failures_are_reported(tmp_path) -> None:
    target = tmp_path / "node.summary.json"
    write_json_atomic(target, {"a": 1})
    assert json.loads(target.read_text()) == {"a": 1}
    lines: list[str] = []
    missing = tmp_path / "no_such_dir" / "x.json"
    why = write_summary(missing, {"a": 2}, lines.append)
    assert why is not None and lines == [why] and "not written" in why
    assert not missing.exists()
    assert [p.name for p in tmp_path.iterdir()] == [target.name]  # no temp file left


def test_a_reader_waits_for_the_finished_summary(tmp_path) -> None:
    target = tmp_path / "late.summary.json"
    writer = threading.Timer(0.5, write_json_atomic, (target, {"done": True}))
    writer.start()
    started = time.monotonic()
    assert read_summary(target, wait=5.0) == {"done": True}
    assert 0.4 < time.monotonic() - started < 5.0
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    # The writer's process is gone and nothing was written: no waiting, None.
    assert read_summary(tmp_path / "never.json", wait=30.0,
                        running=lambda: proc.poll() is None) is None


def test_graph_summary_wraps_the_heading(tmp_path) -> None:
    plant = {"node": "plant", "x_final": [0.01, -0.02, 93.9], "goal": [0.0, 0.0, 0.0]}
    path = tmp_path / "plant.summary.json"
    path.write_text(json.dumps(plant))
    child = Child("plant", SimpleNamespace(poll=lambda: 0), tmp_path / "plant.log",
                  {"plant": path}, exit_code=0)
    run = GraphRun(system="two_wheel", run_dir=tmp_path, params_file=tmp_path / "x.yaml",
                   record=False)
    summary = collect_summary(run, [child], 1.0)
    heading = summary["final_error"][2]
    assert abs(heading - (93.9 - 30 * math.pi)) < 1e-9 and abs(heading) < math.pi


def test_graph_summary_counts_each_collector_once() -> None:
    gc = {"gc_collections": 6, "gc_longest_pause_ms": 0.21, "gc_total_pause_ms": 0.8,
          "gc_frozen_objects": 64553}
    nodes = {"plant": {"process": "plant", **gc, "gc_collections": 1,
                       "gc_longest_pause_ms": 0.11},
             "kinematic_stabilizer": {"process": "controllers", **gc},
             "adaptive_tracker": {"process": "controllers", **gc},
             "recorder": {"process": "recorder"}}
    text = format_summary({"system": "two_wheel", "nodes": nodes})
    assert ("gc pauses         longest 0.21 ms (controllers), 7 collections in 2 "
            "process(es)") in text, text
    assert "gc pauses" not in format_summary({"system": "two_wheel", "nodes": {}})


# In a child process: freezing pytest's own objects would outlive this test.
_GC_PROGRAM = """
import gc, json
from nh_node_tools.process_stats import GC_PAUSES, process_stats
before = "gc_collections" in process_stats()
start_up = [[i] for i in range(50_000)]  # tracked objects alive at start-up
GC_PAUSES.start()
frozen = gc.get_freeze_count()
loop = [[i] for i in range(1000)]
gc.collect(0)
gc.collect(1)
print(json.dumps({"before": before, "frozen": frozen, **process_stats()}))
"""


def test_start_up_objects_are_frozen_and_collections_timed() -> None:
    out = subprocess.run([sys.executable, "-c", _GC_PROGRAM], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    stats = json.loads(out.stdout)
    assert stats["before"] is False  # no figures before the watch starts
    assert stats["frozen"] >= 50_000 and stats["gc_frozen_objects"] == stats["frozen"]
    assert stats["gc_collections"] >= 2  # the two asked for (and any automatic one)
    assert 0.0 < stats["gc_longest_pause_ms"] <= stats["gc_total_pause_ms"]


_RSS_PROGRAM = """
import json, subprocess, sys
held = bytearray(300 * 2**20)
held[::4096] = b"x" * len(held[::4096])  # resident, not only reserved
child = "import json; from nh_node_tools.process_stats import process_stats as s; " \\
        "print(json.dumps(s()))"
out = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True)
print(json.dumps({"parent": len(held) / 2**20, "child": json.loads(out.stdout)}))
"""


def test_peak_rss_is_the_process_own_not_its_parents() -> None:
    """A node started by a large process (a test worker, a bench) reports its own peak:
    getrusage's ru_maxrss keeps the parent's across exec (a 52 MB tracker read 832 MB
    beside a second test worker), VmHWM does not."""
    out = subprocess.run([sys.executable, "-c", _RSS_PROGRAM], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)
    child = got["child"]["max_rss_mb"]
    assert 5 < child < 200, got  # a Python with nh_node_tools, not the 300 MB it came from


def test_active_cpu_spans_the_first_to_the_last_mark(monkeypatch) -> None:
    """The steady-state CPU figure: neither start-up before the first mark nor the idle
    tail after the last (a controller outliving the plant, a container shutting down)
    dilutes it; the tail's own CPU is counted (read at the end, not per mark)."""
    from nh_node_tools import process_stats

    clock = SimpleNamespace(cpu=2.0, wall=100.0)  # 2 s of start-up CPU before the work
    monkeypatch.setattr(process_stats.time, "process_time", lambda: clock.cpu)
    monkeypatch.setattr(process_stats.time, "monotonic", lambda: clock.wall)
    active = process_stats.ActiveCpu()
    assert active.fraction() is None
    active.mark()
    assert active.fraction() is None  # one mark: no window yet
    for _ in range(10):  # 10 s of work at 0.3 cores
        clock.cpu += 0.3
        clock.wall += 1.0
        active.mark()
    clock.cpu += 0.01  # then 5 s idle, 10 ms of CPU (shutdown)
    clock.wall += 5.0
    assert math.isclose(active.fraction(), 3.01 / 10.0)  # not 3.01 / 15 (diluted)
