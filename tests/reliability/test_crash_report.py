"""A node process that crashes in C code says where: every thread's Python stack is in
its log (faulthandler on the real stderr, which the DDS log filter leaves to Python)."""

from __future__ import annotations

import os
import selectors
import signal
import subprocess
import sys
import time


def test_a_segfault_prints_every_threads_stack(domain_id: int) -> None:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "nh_kinematic_stabilizer.stabilizer_node", "--ros-args",
         "-p", "system:=two_wheel"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env)
    seen = b""
    try:
        # wait for the node's start-up line (an event; the deadline only bounds a hang)
        sel = selectors.DefaultSelector()
        sel.register(proc.stdout, selectors.EVENT_READ)
        deadline = time.monotonic() + 60.0
        while b"stabilizer: two_wheel" not in seen and time.monotonic() < deadline:
            if sel.select(timeout=1.0):
                chunk = os.read(proc.stdout.fileno(), 65536)
                if not chunk:
                    break
                seen += chunk
        assert b"stabilizer: two_wheel" in seen, f"node did not start: {seen[-2000:]!r}"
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
