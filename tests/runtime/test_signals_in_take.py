"""Signal handlers never run inside the binding's take (nh_dds_runtime.signals).

cyclonedds' ``ddspy_take`` builds each sample's SampleInfo in Python; an exception a
signal handler raises there (KeyboardInterrupt from Ctrl-C, or the nodes' SIGTERM)
becomes a NULL that the binding dereferences. That was the rare SIGSEGV of a node
stopped while it was taking samples (CI, twice). ``signal_taker.py`` takes samples in a
loop while a timer signal fires every 200 us and its handler raises.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _taker(mode: str, domain_id: int, seconds: float = 2.0) -> subprocess.Popen:
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain_id), "PYTHONUNBUFFERED": "1",
           "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    return subprocess.Popen([sys.executable, str(HERE / "signal_taker.py"), mode,
                             str(seconds)], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def _survived(out: str) -> tuple[int, int]:
    line = [ln for ln in out.splitlines() if ln.startswith("survived ")]
    assert line, out[-3000:]
    calls, takes = map(int, line[-1].split()[1:])
    return calls, takes


def test_the_binding_still_crashes_on_an_exception_inside_its_take(domain_id) -> None:
    """cyclonedds 11.0.1 as pinned: a handler raising inside ``ddspy_take`` kills the
    process. If this stops failing, the binding checks its results now and the deferral
    below may go (keep it while older bindings are supported)."""
    proc = _taker("raw", domain_id)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == -signal.SIGSEGV, (
        f"exit {proc.returncode}: the binding survived exceptions inside its take\n{out[-2000:]}")


def test_deferred_handlers_wait_for_the_take_and_then_raise(domain_id) -> None:
    proc = _taker("deferred", domain_id)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0, out[-3000:]
    calls, takes = _survived(out)
    # hundreds of raises, each after a take had returned (the same loop crashed above),
    # and the loop kept taking (counted per returned take, not per round a tick spared:
    # on a slow machine every round is ticked; seen: 1354 raises, 0 spared rounds)
    assert calls > 100 and takes > 100, (calls, takes)


def test_ctrl_c_while_taking_stops_the_program_cleanly(domain_id) -> None:
    """The runtime's own SIGINT handler (chained to KeyboardInterrupt) is deferrable."""
    for _ in range(3):
        proc = _taker("sigint", domain_id)
        assert proc.stdout is not None
        first = proc.stdout.readline()
        assert first.strip() == "taking", first + proc.communicate(timeout=60)[0]
        time.sleep(0.05)  # somewhere in the take loop (it takes most of the time)
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=60)
        assert proc.returncode == 0, out[-3000:]
        _survived(out)


def _callback_program(mode: str, domain_id: int) -> subprocess.Popen:
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain_id), "PYTHONUNBUFFERED": "1",
           "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    return subprocess.Popen([sys.executable, str(HERE / "signal_callback.py"), mode],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)


def _read_until(proc: subprocess.Popen, wanted: str) -> None:
    assert proc.stdout is not None
    seen = []
    for line in proc.stdout:
        seen.append(line)
        if line.strip() == wanted:
            return
    raise AssertionError(f"never printed {wanted!r}: {''.join(seen)[-2000:]}")


def _stopped(out: str) -> tuple[int, int, int]:
    line = [ln for ln in out.splitlines() if ln.startswith("stopped ")]
    assert line, out[-3000:]
    interrupted, steps, finished = map(int, line[-1].split()[1:])
    return interrupted, steps, finished


def test_ctrl_c_during_a_callback_waits_for_it_to_return(domain_id) -> None:
    """The callback finishes its step (the count after its work) before KeyboardInterrupt:
    a node's summary counts what it published (the recording check's race, seen once)."""
    proc = _callback_program("finish", domain_id)
    _read_until(proc, "in callback")
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0, out[-3000:]
    assert _stopped(out) == (1, 1, 1), out[-3000:]


def test_a_second_ctrl_c_interrupts_a_callback_that_does_not_return(domain_id) -> None:
    proc = _callback_program("stuck", domain_id)
    _read_until(proc, "in callback")
    proc.send_signal(signal.SIGINT)
    _read_until(proc, "signal waiting")
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0, out[-3000:]
    assert _stopped(out) == (1, 0, 0), out[-3000:]
