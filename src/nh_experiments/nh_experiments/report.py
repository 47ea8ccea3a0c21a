"""Output of the experiments: machine info, markdown tables, JSON.

JSON: numpy values become Python numbers; non-finite numbers (inf: "never
settled" or "failed") become ``null``.  Markdown cells of median/worst pairs
read ``median / worst``; ``never`` is an infinite settling time, ``fail`` a
failed start.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import platform
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np


def machine_info() -> dict[str, Any]:
    """CPU model, cores, load, Python/numpy versions, git commit, time (UTC)."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    # git finds the enclosing checkout from this file's directory (src/<pkg>/<pkg>/); an
    # installed copy has none: "unknown"
    root = Path(__file__).resolve().parent
    commit, dirty = "unknown", None
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                                text=True, timeout=10, check=True).stdout.strip()
        status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                                cwd=root, capture_output=True, text=True, timeout=10).stdout
        dirty = bool(status.strip())
    except (OSError, subprocess.SubprocessError):
        pass
    try:
        load = list(os.getloadavg())
    except OSError:
        load = None
    return {
        "cpu_model": cpu,
        "logical_cores": os.cpu_count(),
        "load_average_1_5_15": load,
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "platform": platform.platform(),
        "git_commit": commit,
        "git_dirty": dirty,
        "utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    }


def jsonable(obj: Any) -> Any:
    """``obj`` with numpy values converted and non-finite floats as None."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        val = float(obj)
        return val if math.isfinite(val) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def write_json(path: Path, obj: Any) -> None:
    """Write ``jsonable(obj)`` with indentation (strict JSON: no NaN/Infinity)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(jsonable(obj), indent=1, allow_nan=False) + "\n", encoding="utf-8")


def num(x: float | None, digits: int = 3) -> str:
    """Compact number: ``never`` for inf/None, scientific notation when small or large."""
    if x is None or (isinstance(x, float) and math.isinf(x)):
        return "never"
    if isinstance(x, float) and math.isnan(x):
        return "nan"
    ax = abs(x)
    if ax != 0 and (ax < 1e-2 or ax >= 1e5):
        return f"{x:.{max(digits - 1, 1)}e}"
    return f"{x:.{digits}g}"


def pair(d: dict[str, float] | None, digits: int = 3, failed: bool = False) -> str:
    """``median / worst`` cell; ``fail`` for an infinite worst caused by failed starts."""
    if d is None:
        return "-"
    worst = d["worst"]
    w = "fail" if failed and (worst is None or math.isinf(worst)) else num(worst, digits)
    return f"{num(d['median'], digits)} / {w}"


def table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A GitHub markdown table."""
    out = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(out)


__all__ = ["jsonable", "machine_info", "num", "pair", "table", "write_json"]
