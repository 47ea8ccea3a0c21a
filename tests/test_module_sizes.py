"""No module under src/ over 500 lines without a reason written at its top (issue #13).

A module longer than ``LIMIT`` lines (``wc -l``) must say why it is one module: a
paragraph starting with ``Size:`` in its module docstring (one or two concrete
sentences, e.g. "one walker of the MCAP grammar that must stay independent of the
writer"). Otherwise split it into modules named for what they do.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
LIMIT = 500


def _line_count(path: Path) -> int:
    return path.read_bytes().count(b"\n")  # as wc -l counts


def _has_size_reason(path: Path) -> bool:
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    return any(line.strip().startswith("Size:") for line in doc.splitlines())


LONG_MODULES = sorted(p for p in SRC.rglob("*.py") if _line_count(p) > LIMIT)


def test_src_has_modules() -> None:
    """The walk sees the packages (an empty src/ would pass every check below)."""
    assert any(SRC.rglob("*.py"))


@pytest.mark.parametrize("path", LONG_MODULES, ids=lambda p: str(p.relative_to(SRC)))
def test_long_module_says_why(path: Path) -> None:
    assert _has_size_reason(path), (
        f"{path.relative_to(SRC.parent)} has {_line_count(path)} lines (> {LIMIT}) and no "
        "'Size:' paragraph in its module docstring: split it into modules named for what "
        "they do, or say in one or two sentences why it is one module")


def test_size_reason_is_detected(tmp_path: Path) -> None:
    """The check reads the module docstring, not a comment or a later string."""
    ok = tmp_path / "ok.py"
    ok.write_text('"""A module.\n\nSize: one walker of the grammar.\n"""\n')
    comment = tmp_path / "comment.py"
    comment.write_text('"""A module."""\n# Size: not in the docstring\n')
    assert _has_size_reason(ok)
    assert not _has_size_reason(comment)
