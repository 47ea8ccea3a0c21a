"""``thread_priority`` and ``cpu_affinity`` (ros2_control's names) reach every thread.

A real plant process in realtime mode runs with SCHED_FIFO on all of its
threads (the DDS receive threads too) and is pinned to the CPUs asked for; in
lockstep the priority is not applied (a lockstep graph never sleeps, FIFO
would starve the machine). Needs the privilege to raise priorities (root or
an rtprio limit); the pinning part needs Linux.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from dds_domains import node_env
from nh_bringup.graph_config import CONFIG_DIR, GraphRun
from nh_node_tools.node_tools import _for_every_thread
from scheduling_probe import can_use_fifo

LINUX = sys.platform.startswith("linux") and os.path.isdir("/proc/self/task")


def _threads(pid: int) -> list[int]:
    return [int(t) for t in os.listdir(f"/proc/{pid}/task")]


def _start_plant(tmp_path: Path, domain_id: int, mode: str) -> tuple[subprocess.Popen, Path]:
    log = tmp_path / f"plant_{mode}.log"
    args = ["--ros-args", "--params-file", str(CONFIG_DIR / "two_wheel.yaml"),
            "-p", f"plant:mode:={mode}", "-p", "plant:expected_subscribers:=0",
            "-p", "plant:thread_priority:=7", "-p", "plant:cpu_affinity:=[0]",
            "-p", "plant:t_final:=30.0"]
    proc = subprocess.Popen([sys.executable, "-m", "nh_plant.plant_node", *args],
                            stdout=log.open("w"), stderr=subprocess.STDOUT,
                            env=node_env(domain_id))
    return proc, log


def _wait_for(log: Path, text: str, timeout: float = 20.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if text in log.read_text():
            return
        time.sleep(0.1)
    raise AssertionError(f"{text!r} not in the log:\n{log.read_text()[-2000:]}")


@pytest.mark.skipif(not (LINUX and can_use_fifo()), reason="may not raise thread priorities here")
def test_realtime_node_runs_fifo_and_pinned_on_every_thread(tmp_path, domain_id: int) -> None:
    proc, log = _start_plant(tmp_path, domain_id, "realtime")
    try:
        _wait_for(log, "SCHED_FIFO priority 7 on all threads")
        threads = _threads(proc.pid)
        assert len(threads) >= 3  # Python and Cyclone's own threads
        for tid in threads:
            assert os.sched_getscheduler(tid) == os.SCHED_FIFO, tid
            assert os.sched_getparam(tid).sched_priority == 7, tid
            assert os.sched_getaffinity(tid) == {0}, tid
    finally:
        proc.terminate()
        proc.wait(timeout=20)


@pytest.mark.skipif(not LINUX, reason="thread scheduling is read from /proc")
def test_lockstep_node_is_pinned_but_keeps_normal_priority(tmp_path, domain_id: int) -> None:
    proc, log = _start_plant(tmp_path, domain_id, "lockstep")
    try:
        _wait_for(log, "all threads pinned to CPUs [0]")
        time.sleep(0.5)
        assert "SCHED_FIFO" not in log.read_text()
        assert "thread_priority 7 not applied: it is for realtime mode only" in log.read_text()
        for tid in _threads(proc.pid):
            assert os.sched_getscheduler(tid) == os.SCHED_OTHER, tid
            assert os.sched_getaffinity(tid) == {0}, tid
    finally:
        proc.terminate()
        proc.wait(timeout=20)


@pytest.mark.skipif(not LINUX, reason="needs /proc/self/task")
def test_every_thread_helper_reports_refusal() -> None:
    def refuse(tid: int) -> None:
        raise PermissionError

    assert "not permitted" in _for_every_thread(refuse)
    seen: list[int] = []
    assert _for_every_thread(seen.append) is None
    assert set(seen) == set(_threads(os.getpid()))


def test_graph_overrides_can_address_one_node(tmp_path) -> None:
    run = GraphRun(system="car", run_dir=tmp_path, params_file=CONFIG_DIR / "car.yaml",
                   overrides=["system:=car", "plant:thread_priority:=60", "k:=50.0",
                              "adaptive_tracker:cpu_affinity:=[1]"])
    plant = run.node_args("plant", tmp_path / "p.json")
    tracker = run.node_args("adaptive_tracker", tmp_path / "t.json")
    assert "plant:thread_priority:=60" in plant and "plant:k:=50.0" in plant
    assert not any("cpu_affinity" in a for a in plant)
    assert "adaptive_tracker:cpu_affinity:=[1]" in tracker
    assert not any("thread_priority" in a for a in tracker)
    assert "adaptive_tracker:system:=car" in tracker


def test_node_parameters_follow_node_addressed_overrides() -> None:
    """The in-process mirror of the graph's parameters honours ``node:name:=value``."""
    from nh_bringup.params import node_parameters

    nodes = node_parameters(CONFIG_DIR / "car.yaml",
                            ["mode:=realtime", "plant:t_final:=3.0", "k:=5.0"])
    assert nodes["plant"]["t_final"] == 3.0 and "t_final" not in nodes["adaptive_tracker"]
    assert all(n["mode"] == "realtime" for n in nodes.values())
    assert nodes["adaptive_tracker"]["k"] == 5.0
