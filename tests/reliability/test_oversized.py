"""Oversized samples from a separate process cost the graph nothing but a rejection.

The realtime graph (plant, stabilizer, tracker: three processes) runs; ``hostile_publisher.py
oversize`` -- a fourth process whose Cyclone has no sample size limit -- publishes on
/joint_states, alternately, a JointState with 1e6 joint names (19.6 MB) and one with 8 MB
position arrays, ten of them at (at most) two a second. Every runtime process's Cyclone
is configured with ``Internal/MaxSampleSize`` (``nh_dds_runtime.network.MAX_SAMPLE_SIZE``,
1 MiB): the receive path drops such a sample from its declared size, before reassembling
its fragments, so nothing is delivered or decoded. Checked: Cyclone's ``dropping oversize``
warning in the nodes' logs, no stall, no decode error, and rho falling as without it.
"""

from __future__ import annotations

import re

from test_hostile_inputs import _rho, _run


def _dds_wall(log: str, needle: str) -> float | None:
    """The wall time of the first Cyclone log line (``<s.us> [thread] ...``) with ``needle``."""
    for line in log.splitlines():
        m = re.match(r"(\d+\.\d+) \[", line)
        if m and needle in line:
            return float(m[1])
    return None


def test_oversized_samples_are_dropped_before_decoding(domain_id, tmp_path):
    graph, mon, times = _run(tmp_path, domain_id, "oversize", 5.0)
    plant = graph.summary_of("plant", "command_timeouts", "zero_effort_steps",
                             "longest_command_gap_ms")
    trk = graph.summary_of("adaptive_tracker", "max_rss_mb")
    stab = graph.summary_of("kinematic_stabilizer", "max_rss_mb")
    sent = times["done"]
    dropped = {n: _dds_wall(graph.log(n), "dropping oversize")
               for n in ("kinematic_stabilizer", "adaptive_tracker")}
    react = {n: (w - times["start"]) if w else None for n, w in dropped.items()}
    rho = _rho(mon, times["start"], times["start"] + 5.0)
    walls = [r.wall for r in mon.states if times["start"] <= r.wall <= times["start"] + 5.0]
    gap = max((b - a for a, b in zip(walls, walls[1:], strict=False)), default=float("inf"))
    print(f"\n{sent:.0f} oversized samples: first Cyclone drop {react} s after the first "
          f"was sent; plant {plant['command_timeouts']} command timeouts, "
          f"{plant['zero_effort_steps']} zero-effort steps; peak RSS tracker "
          f"{trk['max_rss_mb']:.0f} MB, stabilizer {stab['max_rss_mb']:.0f} MB; rho "
          f"{rho[0]:.3g} -> {rho[-1]:.3g}; longest gap between commands at the plant "
          f"{plant['longest_command_gap_ms']:.1f} ms, between plant states at the monitor "
          f"{gap:.3f} s")
    assert sent == 10  # the whole attack went out (a count: a loaded machine only slows it)
    assert all(v is not None and v < 1.0 for v in react.values()), react
    # Before, the graph stalled for seconds. How long the controllers fell silent, as
    # the plant saw it: its longest wait between two valid commands (45 ms on a quiet
    # machine; 246 ms, three 0.2 s command timeouts, at load average 5 beside a second
    # test run: the burst's 14,000 fragments a sample still pass every subscriber's
    # receive thread before the drop, so under load a short timeout is the machine's,
    # a stall of seconds is not). The monitor's gap between states is printed, not
    # asserted: it subscribes to /joint_states too and drains the same bursts in the
    # test's own process (1.9 s beside a second test worker, with the plant's longest
    # command gap < 0.2 s).
    assert plant["longest_command_gap_ms"] < 1000, (gap, plant)
    # Nothing oversized reached a node's decoder (a delivered 1e6-name JointState would
    # be > 100 MB of strings). Peak RSS (VmHWM) is printed above, not asserted: 52-59 MB.
    assert stab.get("decode_errors", 0) == 0 and trk.get("decode_errors", 0) == 0
    assert rho and rho[-1] < 0.8 * rho[0], (rho[0], rho[-1])
    log = graph.log("adaptive_tracker") + graph.log("kinematic_stabilizer")
    assert "Traceback" not in log
