"""``ros2 run PKG EXE [args]`` for this machine: runs a package's console script.

Reads the ``console_scripts`` entry points of ``src/PKG/setup.py`` (the same
ones colcon installs into ``lib/PKG``), so there is one list of executables.
"""

from __future__ import annotations

import ast
import importlib
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parents[2]


def console_scripts(pkg: str) -> dict[str, str]:
    """Executable name -> ``module:function`` for one package."""
    setup = SRC / pkg / "setup.py"
    if not setup.exists():
        raise SystemExit(f"ros2run: package {pkg!r} not found under {SRC}")
    for node in ast.walk(ast.parse(setup.read_text())):
        if isinstance(node, ast.keyword) and node.arg == "entry_points":
            entries = ast.literal_eval(node.value).get("console_scripts", [])
            return dict((part.strip() for part in e.split("=", 1)) for e in entries)
    return {}


def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if len(argv) < 2:
        raise SystemExit("usage: ./nh run PKG EXECUTABLE [--ros-args ...]")
    pkg, exe, rest = argv[0], argv[1], argv[2:]
    scripts = console_scripts(pkg)
    if exe not in scripts:
        raise SystemExit(f"ros2run: no executable {exe!r} in {pkg} (have {sorted(scripts)})")
    module, func = scripts[exe].split(":")
    sys.argv = [exe, *rest]
    getattr(importlib.import_module(module), func)()


if __name__ == "__main__":
    main()
