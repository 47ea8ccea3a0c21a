"""A full disk: the run directory on a 2 MiB tmpfs (needs root to mount; skipped otherwise).

The recorded lockstep graph fills it within seconds. Expected (README failure table):
the recorder stops writing with exit code 4 (EXIT_DISK_FULL) and the bag stays readable
up to its last complete chunk; the graph runner stops the graph and names the cause in
one line (disk full, which path); every summary is complete JSON or absent (atomic
writes: never a 0-byte or partial file, no temp file left) and a summary that could not
be written is reported; no traceback anywhere.
"""

from __future__ import annotations

import json
import os
import subprocess
import threading
import time

import pytest
from nh_bag.reader import open_bag
from nh_bringup.graph_config import CONFIG_DIR, GraphRun
from nh_bringup.graph_supervisor import run_graph


@pytest.fixture
def small_disk(tmp_path):
    """A 2 MiB tmpfs, unmounted afterwards."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mnt)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def _free(path) -> int:
    st = os.statvfs(path)
    return st.f_bavail * st.f_frsize


def test_full_disk_stops_the_graph_cleanly_naming_the_cause(small_disk, domain_id, capfd):
    run_dir = small_disk / "run"
    run = GraphRun(system="two_wheel", run_dir=run_dir,
                   params_file=CONFIG_DIR / "two_wheel.yaml",
                   overrides=["system:=two_wheel", "mode:=lockstep", "t_final:=600.0"],
                   record=True, quiet=True, timeout=240.0, domain_id=domain_id)
    # When did the disk stop taking data? (free space no longer falling)
    last_change = [time.monotonic()]
    stop = threading.Event()

    def watch() -> None:
        free = _free(small_disk)
        while not stop.wait(0.01):
            now = _free(small_disk)
            if now != free:
                free, last_change[0] = now, time.monotonic()

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    try:
        code, summary = run_graph(run)
    finally:
        stop.set()
        watcher.join()
    ended = time.monotonic()
    err = capfd.readouterr().err
    print(f"\ngraph: exit {code}; '{summary.get('failure')}'; stopped "
          f"{ended - last_change[0]:.2f} s after the disk stopped taking data; "
          f"{_free(small_disk)} bytes free")
    assert code == 1
    failure = summary.get("failure", "")
    assert failure.startswith("disk full: node 'recorder' could not write "), failure
    assert str(run_dir / "bag") in failure
    failed = [line for line in err.splitlines() if "FAILED" in line]
    assert failed == [f"[graph] FAILED: {failure}"], err
    assert "Traceback" not in err, err
    assert summary["nodes"]["recorder"]["exit_code"] == 4
    for name in ("plant", "kinematic_stabilizer", "adaptive_tracker"):
        assert summary["nodes"][name]["exit_code"] in (0, 130, -2), summary["nodes"][name]
    # Summaries: complete or absent (and then reported); no partial files, no temp files.
    for path in run_dir.iterdir():
        assert not path.name.endswith(".tmp"), f"temporary file left: {path.name}"
        if path.name.endswith(".json"):
            assert path.stat().st_size > 0, f"{path.name} is empty"
            json.loads(path.read_text())  # complete JSON
    for name, entry in summary["nodes"].items():
        assert "node" in entry or "no summary written" in entry.get("summary_error", ""), (
            name, entry)
    if not (run_dir / "summary.json").exists():
        assert "[graph] summary " in err and "not written: disk full" in err, err
    for log in run_dir.glob("*.log"):
        assert "Traceback" not in log.read_text(errors="replace"), log.name
    # The bag: readable up to its last complete chunk.
    with open_bag(run_dir / "bag") as bag:
        counts = bag.counts()
        recorded = sum(counts.values())
        print(f"bag: {recorded} messages readable in {bag.chunk_count} chunks; "
              f"{bag.damage_report()}")
        assert recorded > 1000 and counts.get("/joint_states", 0) > 100
        assert sum(1 for _ in bag.messages()) == recorded
