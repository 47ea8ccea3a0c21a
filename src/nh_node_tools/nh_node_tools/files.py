"""Files the nodes and the graph runner write: summaries written atomically, disk full named.

- :func:`write_summary`: a JSON summary is written to a temporary file in the same
  directory, flushed to disk and renamed over the target (``os.replace``), so a reader
  sees either the previous state (no file) or the complete summary, never a partial or
  0-byte one. A failure (disk full, read-only, file-size limit) is reported as one line
  and returned, never raised: a node that cannot write its summary still shuts down
  cleanly.
- :func:`read_summary`: a reader waits (bounded) for the finished file instead of
  racing the writer.
- :data:`EXIT_DISK_FULL`: the exit code of a node that stops because its disk is full
  (the recorder); the graph runner names the cause in one line.

ROS-free: the graph runner imports it without a ROS backend.
"""

from __future__ import annotations

import errno
import json
import os
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["EXIT_DISK_FULL", "describe_os_error", "is_disk_full", "read_summary",
           "write_json_atomic", "write_summary"]

#: A node stopped because it could not write (no space left, quota, file-size limit).
EXIT_DISK_FULL = 4
_DISK_FULL = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG}


def is_disk_full(exc: BaseException) -> bool:
    """Whether ``exc`` says the disk (or the process's file-size limit) is full."""
    return isinstance(exc, OSError) and exc.errno in _DISK_FULL


def describe_os_error(exc: OSError) -> str:
    """One phrase: ``disk full (No space left on device)``, ``Permission denied``, ..."""
    why = exc.strerror or str(exc)
    return f"disk full ({why})" if is_disk_full(exc) else why


def write_json_atomic(path: str | os.PathLike, data: Any) -> None:
    """``data`` as JSON at ``path`` via temp file + fsync + rename; raises OSError (the
    temporary file is removed)."""
    target = Path(path)
    text = json.dumps(data, indent=2)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        os.fchmod(fd, 0o666 & ~_UMASK)  # as open() would create it (mkstemp uses 0600)
        with os.fdopen(fd, "w") as out:
            out.write(text)
            out.flush()
            os.fsync(out.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _umask()  # read once, at import (os.umask is process-wide)


def _stderr(line: str) -> None:
    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass  # stderr itself is on the full disk, or closed


def write_summary(path: str | os.PathLike, data: Any,
                  log: Callable[[str], Any] | None = None) -> str | None:
    """Write a summary atomically; None when written, else the one-line reason, which
    also goes to ``log`` (a node logger's error) or stderr."""
    try:
        write_json_atomic(path, data)
    except OSError as exc:
        line = f"summary {path} not written: {describe_os_error(exc)}"
        (log or _stderr)(line)
        return line
    return None


def read_summary(path: str | os.PathLike, wait: float = 0.0,
                 running: Callable[[], bool] | None = None) -> dict[str, Any] | None:
    """The summary at ``path``, or None if there is none.

    Waits up to ``wait`` seconds for the file while ``running()`` (the writer's process
    is alive; default: always) -- the writer renames a complete file into place, so
    what appears is finished. A file that is not valid JSON (an older, non-atomic
    writer) gives ``{"summary_error": ...}``.
    """
    target = Path(path)
    deadline = time.monotonic() + wait
    while not target.exists():
        if time.monotonic() >= deadline or (running is not None and not running()):
            if target.exists():
                break
            return None
        time.sleep(0.05)
    try:
        value = json.loads(target.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        return {"summary_error": f"{target}: {exc}"}
    return value if isinstance(value, dict) else {"summary_error": f"{target}: not an object"}
