"""The :class:`~nh_compiled.specializer.Specializer`'s modules, loaded: in a cache
directory (:func:`cache_dir`) each is the file ``nh_specialized_<hash>.py`` (its text's
hash names it, so a changed constant is another file), written once, with numba's
machine code for it beside it in ``__pycache__``; a process that builds the same text
loads that code instead of compiling. Entries unused for :data:`CACHE_MAX_AGE_S` are
pruned when a new one is written. Without a directory the text runs in memory, uncached.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

#: environment variable naming the directory of compiled code kept between processes
CACHE_ENV = "NH_CACHE_DIR"


def numba_installed() -> bool:
    """Whether numba (an optional extra) can be imported, without importing it (~0.4 s)."""
    return importlib.util.find_spec("numba") is not None


def require_numba(purpose: str, alternative: str) -> ModuleType:
    """numba, or ImportError saying that ``purpose`` needs it and what runs without."""
    try:
        import numba
    except ImportError as exc:
        raise ImportError(
            f"{purpose} needs numba, an optional extra (pip install numba, as pinned in "
            f"requirements-bench.lock; ./nh bench and ./nh test install it); {alternative} "
            "needs nothing more") from exc
    return numba


def cache_dir() -> Path | None:
    """Where compiled code is kept between processes: ``$NH_CACHE_DIR/compiled``
    (default ``$XDG_CACHE_HOME/nh``, else ``~/.cache/nh``); ``NH_CACHE_DIR=off`` keeps
    it in this process only (as does a directory that cannot be made, with a
    warning)."""
    root = os.environ.get(CACHE_ENV, "")
    if root.lower() in ("off", "none", "0"):
        return None
    if not root:
        root = os.path.join(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache", "nh")
    path = Path(root) / "compiled"
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        warnings.warn(f"compiled code is not kept between processes: {exc}",
                      RuntimeWarning, stacklevel=3)
        return None
    return path


class CompiledModule:
    """A :class:`Specializer`'s module, loaded. With a cache directory it is the file
    ``nh_specialized_<hash>.py`` there (written once; the hash of its text names it, so
    a changed constant is another file) and numba saves each function's machine code in
    its ``__pycache__``: another process with the same code loads it instead of
    compiling (:meth:`ready`). Without one the text runs in memory, uncached."""

    def __init__(self, text: str, cache_dir: Path | None) -> None:
        self.text = text
        digest = hashlib.sha256(text.encode()).hexdigest()[:24]
        self.name = f"nh_specialized_{digest}"
        self.path = None if cache_dir is None else cache_dir / f"{self.name}.py"
        self.module = self._load()
        self.loaded_from_cache: bool | None = None  # known after ready()

    def _load(self) -> ModuleType:
        if self.path is None:
            module = ModuleType(self.name)
            code = self.text.replace("\nCACHE = True\n", "\nCACHE = False\n", 1)
            exec(compile(code, f"<{self.name}>", "exec"), module.__dict__)  # noqa: S102
            return module
        if self.name in sys.modules:  # this process has it (compiled or not yet)
            module = sys.modules[self.name]
            self.path = Path(module.__file__)  # the same text, maybe in another directory
            return module
        try:
            return self._import()
        except FileNotFoundError:
            # Another process pruned this entry (unused for a month) between our look
            # at it and the import: write it again, now fresh, so no prune takes it
            # twice (numba recompiles the machine code that went with it).
            sys.modules.pop(self.name, None)
            return self._import()

    def _import(self) -> ModuleType:
        assert self.path is not None
        if _write_once(self.path, self.text):  # a new entry: the stale ones go
            prune_cache(self.path.parent, keep=self.name)
        else:
            _touch(self.path)  # its age is the time since it was last used
        spec = importlib.util.spec_from_file_location(self.name, self.path)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        # numba's cached code names its module: importable while this process runs
        sys.modules[self.name] = module
        spec.loader.exec_module(module)
        return module

    def _cache_files(self) -> list[Path]:
        if self.path is None:
            return []
        return sorted((self.path.parent / "__pycache__").glob(f"{self.name}.*.nb[ic]"))

    def ready(self, name: str, args: tuple[Any, ...]) -> Callable[..., Any]:
        """Function ``name`` compiled for the types of ``args``: loaded from numba's
        cache if it holds them, else compiled (and saved there). A cache that cannot be
        read (a truncated file, another numba's) is removed with a warning and the
        function compiled afresh."""
        import numba

        signature = tuple(numba.typeof(a) for a in args)
        fn = getattr(self.module, name)
        try:
            fn.compile(signature)
        except Exception as exc:  # numba's cache load raises whatever its pickle does
            broken = self._cache_files()
            if not broken:
                raise
            warnings.warn(f"{self.path.parent / '__pycache__'}: numba's cache of "
                          f"{self.name} cannot be read ({type(exc).__name__}: {exc}); "
                          "removed, compiling afresh", RuntimeWarning, stacklevel=2)
            for f in broken:
                f.unlink(missing_ok=True)
            sys.modules.pop(self.name, None)
            self.module = self._load()
            fn = getattr(self.module, name)
            fn.compile(signature)
        self.loaded_from_cache = bool(fn.stats.cache_hits)
        return fn


def _write_once(path: Path, text: str) -> bool:
    """``path`` holding ``text``: left alone if it does (False), else written whole (a
    temporary file renamed over it: a process reading it never sees half of it; True).
    numba stamps its cache with a hash of the file, so a rewrite of the same text keeps
    the cache."""
    try:
        if path.read_text() == text:
            return False
    except (OSError, UnicodeDecodeError):
        pass
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)
    return True


#: a cached module (and its machine code) unused for this long is removed when a new one
#: is written: each is ~1.4 MB, and a sweep over baked constants (goals, law parameters)
#: leaves one per configuration
CACHE_MAX_AGE_S = 30 * 24 * 3600.0


def _touch(path: Path) -> None:
    try:
        os.utime(path)
    except OSError:  # a read-only cache is still a cache
        pass


def prune_cache(directory: Path, keep: str = "", max_age_s: float = CACHE_MAX_AGE_S,
                now: float | None = None) -> list[str]:
    """Remove the modules of ``directory`` last used more than ``max_age_s`` ago (their
    file's modification time, renewed at each load), with numba's files for them; never
    ``keep``. Returns the names removed. Files that vanish meanwhile (another process
    pruning) or cannot be removed are skipped."""
    cutoff = (time.time() if now is None else now) - max_age_s
    removed = []
    for module in directory.glob("nh_specialized_*.py"):
        name = module.stem
        try:
            if name == keep or module.stat().st_mtime >= cutoff:
                continue
            module.unlink()
        except OSError:
            continue
        for machine_code in (directory / "__pycache__").glob(f"{name}.*"):
            try:
                machine_code.unlink(missing_ok=True)
            except OSError:
                pass
        removed.append(name)
    return removed
