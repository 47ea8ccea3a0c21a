"""Loggers: rcutils console format, levels from --log-level, once/throttle/skip_first."""

from __future__ import annotations

import re

from nh_dds_runtime.seam import Node

from nh_dds_runtime import logger as logging_mod


def test_format_levels_and_call_site_filters(ros, capsys, monkeypatch) -> None:
    monkeypatch.delenv("RCUTILS_CONSOLE_OUTPUT_FORMAT", raising=False)
    monkeypatch.setenv("RCUTILS_COLORIZED_OUTPUT", "0")
    node = Node("chatty", namespace="/robot")
    log = node.get_logger()
    assert log.name == "robot.chatty"
    log.info("hello")
    log.debug("hidden at INFO")
    for i in range(5):
        log.warn(f"throttled {i}", throttle_duration_sec=60.0)
        log.error(f"once {i}", once=True)
        log.info(f"skip {i}", skip_first=True)
    log.warning("alias")
    lines = capsys.readouterr().err.splitlines()
    assert re.fullmatch(r"\[INFO\] \[\d+\.\d{9}\] \[robot\.chatty\]: hello", lines[0])
    body = [line.split("]: ", 1)[1] for line in lines]
    assert "hidden at INFO" not in body
    assert [b for b in body if b.startswith("throttled")] == ["throttled 0"]
    assert [b for b in body if b.startswith("once")] == ["once 0"]
    assert [b for b in body if b.startswith("skip")] == ["skip 1", "skip 2", "skip 3", "skip 4"]
    assert "[WARN]" in lines[-1] and body[-1] == "alias"


def test_log_level_arguments(ros, capsys, monkeypatch) -> None:
    monkeypatch.setenv("RCUTILS_CONSOLE_OUTPUT_FORMAT", "{severity} {name}: {message}")
    ros.try_shutdown()
    ros.init(args=["prog", "--ros-args", "--log-level", "debug",
                   "--log-level", "quiet:=error"])
    try:
        Node("loud").get_logger().debug("debug visible")
        quiet = Node("quiet").get_logger()
        quiet.warn("suppressed")
        quiet.error("shown")
        quiet.get_child("part").warn("child inherits")
        err = capsys.readouterr().err.splitlines()
        assert err == ["DEBUG loud: debug visible", "ERROR quiet: shown"]
    finally:
        logging_mod.configure(default_level=20)
        logging_mod.set_logger_level("quiet", 0)
