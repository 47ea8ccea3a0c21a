"""rclpy-style talker/listener node code runs on the runtime with -p, params file and -r."""

from __future__ import annotations

import signal
import textwrap

from runtime_helpers import child_env, start_helper


def test_talker_listener_with_params_and_remap(domain_id, tmp_path) -> None:
    params = tmp_path / "talker.yaml"
    params.write_text(textwrap.dedent("""
        talker:
          ros__parameters:
            limits:
              effort: 7.5
            joints: [left_wheel, right_wheel]
            prefix: from_file
    """))
    env = child_env(domain_id)
    talker = start_helper("talker_node.py", [
        "--ros-args", "--params-file", str(params), "-p", "prefix:=hi", "-p", "rate_hz:=40",
        "-r", "chatter:=/conversation",
    ], env)
    listener = start_helper("listener_node.py", [
        "--ros-args", "-r", "chatter:=/conversation", "-p", "expected:=4",
    ], env)
    try:
        out, err = listener.communicate(timeout=30)
    finally:
        talker.send_signal(signal.SIGINT)
        t_out, t_err = talker.communicate(timeout=15)
    assert listener.returncode == 0, err
    assert "listening on /conversation" in out
    heard = [line for line in out.splitlines() if line.startswith("heard: ")]
    assert len(heard) == 4, out
    # -p given after --params-file wins; nested YAML keys flatten to dotted names
    for line in heard:
        assert line.startswith("heard: hi "), line
        assert line.endswith("effort=7.5 joints=left_wheel,right_wheel"), line
    assert talker.returncode == 0, t_err
    assert "talking on /conversation at 40.0 Hz" in t_err  # rcutils log line on stderr
    assert "talker: clean shutdown" in t_out
