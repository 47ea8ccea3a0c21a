"""A node process that crashes in C code says where: every thread's Python stack is in
its log (faulthandler on the real stderr, which the DDS log filter leaves to Python);
a live node prints the same on SIGUSR1 and goes on."""

from __future__ import annotations

import os
import selectors
import signal
import subprocess
import sys
import time


def _start_stabilizer(domain_id: int) -> subprocess.Popen:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), PYTHONUNBUFFERED="1")
    return subprocess.Popen(
        [sys.executable, "-m", "nh_kinematic_stabilizer.stabilizer_node", "--ros-args",
         "-p", "system:=two_wheel"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env)


def _read_until(proc: subprocess.Popen, text: bytes, seen: bytes = b"") -> bytes:
    """The node's output until ``text`` appears (an event; the deadline bounds a hang)."""
    with selectors.DefaultSelector() as sel:
        sel.register(proc.stdout, selectors.EVENT_READ)
        deadline = time.monotonic() + 60.0
        while text not in seen and time.monotonic() < deadline:
            if sel.select(timeout=1.0):
                chunk = os.read(proc.stdout.fileno(), 65536)
                if not chunk:
                    break
                seen += chunk
    assert text in seen, f"{text!r} not printed within 60 s: {seen[-2000:]!r}"
    return seen


def test_sigusr1_prints_every_threads_stack_and_the_node_goes_on(domain_id: int) -> None:
    proc = _start_stabilizer(domain_id)
    try:
        seen = _read_until(proc, b"stabilizer: two_wheel")
        proc.send_signal(signal.SIGUSR1)
        seen = _read_until(proc, b"most recent call first", seen)
        assert b"Thread 0x" in seen, seen[-3000:]
        assert proc.poll() is None, "SIGUSR1 stopped the node"
    finally:
        proc.terminate()
        proc.communicate(timeout=60)


def test_a_segfault_prints_every_threads_stack(domain_id: int) -> None:
    proc = _start_stabilizer(domain_id)
    seen = b""
    try:
        seen = _read_until(proc, b"stabilizer: two_wheel")
        proc.send_signal(signal.SIGSEGV)
        rest, _ = proc.communicate(timeout=60)
        seen += rest
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    text = seen.decode(errors="replace")
    assert proc.returncode == -signal.SIGSEGV, (proc.returncode, text[-2000:])
    assert "Fatal Python error: Segmentation fault" in text, text[-2000:]
    # every thread's stack; the main thread may be anywhere after its start-up line
    assert "Current thread" in text and "most recent call first" in text, text[-3000:]
