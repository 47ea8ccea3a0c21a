"""Fixtures for the analysis tests: one real lockstep graph bag.  synthetic_bag.py uses the
bag tests' synthetic traffic (bag_samples.py in nh_bag's test/), put on sys.path here."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from dds_domains import claim_domain, node_env

_BAG_TESTS = str(Path(__file__).resolve().parents[2] / "src" / "nh_bag" / "test")
if _BAG_TESTS not in sys.path:
    sys.path.insert(0, _BAG_TESTS)
GRAPH_T_FINAL = 2.0


@pytest.fixture(scope="session")
def graph_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real 2 s two-wheel lockstep run of the node graph, recorded (``./nh graph``),
    chunks closed every 0.1 s."""
    run_dir = tmp_path_factory.mktemp("graph")
    did, fd = claim_domain(os.getpid() % 200 + 101)
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "nh_bringup.graph", "--system", "two_wheel", "--t-final",
             str(GRAPH_T_FINAL), "--run-dir", str(run_dir), "--quiet", "--domain-id", str(did),
             "--timeout", "120",
             # a chunk every 0.1 s of wall time: many chunks however fast the run goes
             # (the cut tests need complete chunks before the cut)
             "-p", "recorder:flush_every:=0.1"],
            env=node_env(did), capture_output=True, text=True, timeout=180)
    finally:
        os.close(fd)
    bag = run_dir / "bag" / "bag_0.mcap"  # the file of the run's rosbag2 bag directory
    assert proc.returncode == 0 and bag.exists(), proc.stdout + proc.stderr
    return bag
