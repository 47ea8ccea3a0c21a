"""README "Using it on a ROS 2 Jazzy machine", followed word for word on a real Jazzy.

The first bash block of that section is run as written: ``cd ros2_ws``, the
``colcon build`` line, ``source install/setup.bash`` and the three ``ros2 run``
lines. The ``ros2 run`` lines block in a user's terminals; here each is started
as a background job in its own process group (the only addition), the test
waits until the plant has simulated two seconds (``/clock`` through real
``ros2 topic echo``), then stops them with Ctrl-C as a user would and reads the
plant's closing log line. Then the block's container line runs the same way.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SECTION = "## Using it on a ROS 2 Jazzy machine"


def readme_blocks() -> list[list[str]]:
    """The bash blocks of the README section, as lists of command lines."""
    text = (ROOT / "README.md").read_text()
    section = text[text.index(SECTION):]
    section = section[:section.index("\n## ", len(SECTION))]
    blocks = re.findall(r"```bash\n(.*?)```", section, flags=re.S)
    return [[line for line in b.splitlines() if line.strip()] for b in blocks]


def _script(lines: list[str], logdir: Path) -> str:
    """The block as a bash script: ``ros2 run`` lines become background jobs."""
    out = ["set -e"]
    for i, line in enumerate(lines):
        if line.startswith("ros2 run "):
            out.append(f"setsid {line} > {logdir}/run{i}.log 2>&1 &")
            out.append(f"echo $! > {logdir}/run{i}.pid")
        else:
            out.append(line)
    out.append("wait")
    return "\n".join(out) + "\n"


def _sim_seconds(ros2, timeout: float = 20.0) -> float:
    proc = ros2.run("ros2 topic echo --once --no-daemon --field clock.sec /clock",
                    timeout=timeout, check=False)
    found = re.findall(r"^(\d+)$", proc.stdout, flags=re.M)
    return float(found[0]) if found else -1.0


def _run_block(ros2, lines: list[str], logdir: Path) -> dict[str, str]:
    """Run a block until the plant has simulated 2 s, Ctrl-C it, return the logs."""
    logdir.mkdir(parents=True, exist_ok=True)
    # The user's shell: a sourced Jazzy, the backend left to the seam (real rclpy first).
    env = ros2.env(backend="auto")
    script = logdir / "block.sh"
    script.write_text(_script(lines, logdir))
    shell = subprocess.Popen(["bash", str(script)], cwd=ROOT, env=env, text=True,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    runs = [i for i, line in enumerate(lines) if line.startswith("ros2 run ")]
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and shell.poll() is None and _sim_seconds(ros2) < 2:
            pass
        if shell.poll() is not None or time.monotonic() >= deadline:
            tails = "\n".join(f"--- {lines[i]}\n{(logdir / f'run{i}.log').read_text()[-3000:]}"
                              for i in runs if (logdir / f"run{i}.log").exists())
            shell_out = shell.stdout.read() if shell.poll() is not None else ""
            raise AssertionError(f"the plant never reached 2 s of simulated time (block "
                                 f"exited: {shell.poll()})\n{shell_out}\n{tails}")
    finally:
        for i in runs:
            pid_file = logdir / f"run{i}.pid"
            if pid_file.exists():
                try:
                    os.killpg(int(pid_file.read_text()), signal.SIGINT)
                except ProcessLookupError:
                    pass
        try:
            shell.wait(timeout=60)
        finally:
            if shell.poll() is None:
                shell.kill()
    return {lines[i]: (logdir / f"run{i}.log").read_text() for i in runs}


def _plant_stopped(log: str) -> tuple[int, np.ndarray]:
    found = re.search(r"plant: stopped after (\d+) steps .*x=\[([^\]]*)\]", log)
    assert found, log
    return int(found.group(1)), np.array([float(v) for v in found.group(2).split(",")])


def test_readme_ros_section_word_for_word(ros2, tmp_path) -> None:
    blocks = readme_blocks()
    assert len(blocks) >= 2, blocks
    separate, container = blocks[0], blocks[1]
    assert separate[0] == "cd ros2_ws" and separate[1].startswith("colcon build")
    logs = _run_block(ros2, separate, tmp_path / "separate")
    plant_log = next(log for line, log in logs.items() if "plant_node" in line)
    steps, x = _plant_stopped(plant_log)
    assert steps >= 1000 and np.all(np.isfinite(x)), plant_log
    for line, log in logs.items():
        assert "Traceback" not in log, f"{line}\n{log}"
    # The container line of the second block, from the workspace the first one built.
    prefix = ["cd ros2_ws", "source install/setup.bash"]
    logs = _run_block(ros2, prefix + container, tmp_path / "container")
    (log,) = logs.values()
    steps, x = _plant_stopped(log)
    assert steps >= 1000 and np.all(np.isfinite(x)), log
    assert "Traceback" not in log, log


@pytest.mark.parametrize("block", [0, 1])
def test_readme_ros_blocks_parse(block: int) -> None:
    """The section keeps the shape the word-for-word test relies on."""
    lines = readme_blocks()[block]
    assert any(line.startswith("ros2 run ") for line in lines), lines
