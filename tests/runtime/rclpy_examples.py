"""Running rclpy programs as child processes: ros2/examples (from the fetched mirror,
never copied into the project) and the project's own programs in rclpy_programs/.

Used by test_rclpy_programs.py (runtime only) and tests/interop/test_rclpy_examples.py
(the same programs on real rclpy).
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

HERE = Path(__file__).resolve().parent
PROGRAMS = HERE / "rclpy_programs"
MIRROR = Path(os.environ.get("NH_ROS2_EXAMPLES_MIRROR", "/work/.mirror/ros2+examples/repo"))
BRANCH = "jazzy"
SHIM = [sys.executable, "-m", "nh_dds_runtime.rclpy_shim"]
_STAMP = re.compile(r"^\[(\w+)\] \[\d+\.\d+\] ")


def mirror_missing() -> str | None:
    """Why the stock examples cannot run here (None if they can)."""
    if not MIRROR.exists():
        return (f"no ros2/examples mirror at {MIRROR} (fetch github:ros2/examples, or set "
                "NH_ROS2_EXAMPLES_MIRROR): stock examples not run; rclpy_programs/ cover the API")
    proc = subprocess.run(["git", "--git-dir", str(MIRROR), "rev-parse", "--verify", BRANCH],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        return f"the ros2/examples mirror at {MIRROR} has no {BRANCH} branch"
    return None


def extract_examples(dest: Path) -> Path:
    """Write ros2/examples' rclpy programs (jazzy) under ``dest``; returns dest/rclpy."""
    git = ["git", "--git-dir", str(MIRROR)]
    names = subprocess.run([*git, "ls-tree", "-r", "--name-only", BRANCH, "rclpy"],
                           capture_output=True, text=True, check=True).stdout.split()
    for name in names:
        if not name.endswith(".py") or "/test/" in name or name.endswith("setup.py"):
            continue
        text = subprocess.run([*git, "show", f"{BRANCH}:{name}"], capture_output=True,
                              text=True, check=True).stdout
        target = dest / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text)
    return dest / "rclpy"


def normalize(text: str) -> list[str]:
    """Log lines without their timestamps (``[INFO] [name]: ...``), blank lines dropped."""
    return [_STAMP.sub(r"[\1] ", line.rstrip()) for line in text.splitlines() if line.strip()]


def stamps(text: str, needle: str) -> list[float]:
    """The timestamps of the log lines containing ``needle``."""
    out = []
    for line in text.splitlines():
        match = re.match(r"^\[\w+\] \[(\d+\.\d+)\] ", line)
        if match and needle in line:
            out.append(float(match.group(1)))
    return out


class Program:
    """A running child whose merged stdout/stderr is collected by a thread."""

    def __init__(self, cmd: list[str], env: dict[str, str], cwd: Path | None = None) -> None:
        self.cmd = cmd
        self.proc = subprocess.Popen(cmd, env=env, cwd=cwd, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True)
        self._chunks: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self._chunks.append(line)

    @property
    def output(self) -> str:
        return "".join(self._chunks)

    def wait_for(self, predicate: Callable[[str], bool] | str, timeout: float = 30.0) -> bool:
        test = (lambda out: predicate in out) if isinstance(predicate, str) else predicate
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if test(self.output):
                return True
            if self.proc.poll() is not None:
                self._reader.join(timeout=5)
                return test(self.output)
            time.sleep(0.05)
        return test(self.output)

    def interrupt(self, timeout: float = 15.0) -> str:
        """SIGINT (Ctrl-C), as one stops these examples; then the whole output."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        return self.finish(timeout)

    def finish(self, timeout: float = 30.0) -> str:
        try:
            self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=10)
        self._reader.join(timeout=5)
        return self.output

    def describe(self) -> str:
        return f"{' '.join(map(str, self.cmd))} (exit {self.proc.returncode}):\n{self.output}"
