"""Rate limit for Cyclone DDS's own log lines (a node process's file descriptor 2).

Cyclone DDS writes its warnings straight to the C ``stderr`` -- e.g. one line per
malformed RTPS packet (``recv: malformed packet received from vendor ...``): a hostile
sender makes ~1000 lines per node in 8 s. Its XML ``Tracing`` settings do not govern
that output, and the pip library does not export ``dds_set_log_sink``; the only
in-process control is the global log mask (all warnings or none). So a node process
moves Python's ``sys.stderr`` to a copy of the original descriptor and puts a pipe on
descriptor 2, which only C code (Cyclone, rcutils on real rclpy) still writes to; a
thread forwards every line, except that lines in Cyclone's format
(``<sec>.<usec> [<domain>] <thread>: <message>``) of one kind (the message with its
numbers blanked) pass at most once a second, with the count of the suppressed ones.

The pipe's write end is non-blocking: if the forwarding thread ever fell behind, C code
would lose log lines, never block on them (a receive thread stalled on its log would
stall the middleware). At exit descriptor 2 is restored and the last suppression counts
are reported. ``NH_DDS_LOG_FILTER=0`` turns this off.
"""

from __future__ import annotations

import atexit
import os
import re
import sys
import threading
import time

__all__ = ["install", "suppressed"]

PERIOD = 1.0  # seconds between two lines of one kind
_HEADER = re.compile(rb"^\s*\d+\.\d{6} \[[^\]]*\]\s+[^:]{0,40}: ")
_NUMBERS = re.compile(rb"0x[0-9a-fA-F]+|[0-9a-fA-F]{6,}|\d+")
_state: dict = {}


def suppressed() -> int | None:
    """Cyclone log lines suppressed so far in this process (None: filter not installed)."""
    return _state.get("total") if _state else None


def install() -> bool:
    """Install the filter once per process (Linux, descriptor 2 open); True if active."""
    if _state or os.environ.get("NH_DDS_LOG_FILTER", "1") == "0" or os.name != "posix":
        return bool(_state)
    try:
        sys.stderr.flush()
        saved = os.dup(2)
        read_end, write_end = os.pipe()
        os.set_blocking(write_end, False)
        os.dup2(write_end, 2)
        os.close(write_end)
    except (OSError, ValueError, AttributeError):
        return False
    sys.stderr = open(saved, "w", buffering=1, encoding="utf-8",  # noqa: SIM115
                      errors="backslashreplace", closefd=False)
    _state.update(saved=saved, total=0, kinds={})
    thread = threading.Thread(target=_pump, args=(read_end, saved), name="dds_log_filter",
                              daemon=True)
    _state["thread"] = thread
    thread.start()
    atexit.register(_restore)
    return True


def _write(fd: int, data: bytes) -> None:
    try:
        while data:
            data = data[os.write(fd, data):]
    except OSError:
        pass  # the log file's disk is full, or it is closed


def _line(raw: bytes, out: int) -> None:
    match = _HEADER.match(raw)
    if match is None:
        _write(out, raw + b"\n")
        return
    # One kind: the first words with numbers blanked ("malformed packet received from").
    kind = b" ".join(_NUMBERS.sub(b"#", raw[match.end():]).split()[:4])
    now = time.monotonic()
    kinds = _state["kinds"]
    entry = kinds.setdefault(kind, [-float("inf"), 0])  # last emitted, suppressed since
    if now - entry[0] < PERIOD:
        entry[1] += 1
        _state["total"] += 1
        return
    tail = (f" ({entry[1]} more like it since the last report, rate-limited to one a "
            f"second)".encode() if entry[1] else b"")
    entry[0], entry[1] = now, 0
    if len(kinds) > 1000:  # bounded memory: forget the kinds quiet for a while
        for key in [k for k, e in kinds.items() if now - e[0] > 60.0 and not e[1]]:
            del kinds[key]
    _write(out, raw + tail + b"\n")


def _pump(read_end: int, out: int) -> None:
    pending = b""
    while True:
        try:
            chunk = os.read(read_end, 65536)
        except OSError:
            return
        if not chunk:
            break
        pending += chunk
        *lines, pending = pending.split(b"\n")
        for raw in lines:
            _line(raw, out)
        if len(pending) > 65536:  # a line without end: pass it on as is
            _write(out, pending)
            pending = b""
    if pending:
        _write(out, pending + b"\n")


def _restore() -> None:
    """At exit: descriptor 2 back to the original (EOF for the pump), last counts."""
    try:
        os.dup2(_state["saved"], 2)
    except OSError:
        return
    _state["thread"].join(timeout=0.5)
    left = sum(e[1] for e in _state["kinds"].values())
    if left:
        _write(_state["saved"], f"[dds_log_filter] {left} Cyclone DDS log lines suppressed "
               f"since their last report ({_state['total']} in all)\n".encode())
