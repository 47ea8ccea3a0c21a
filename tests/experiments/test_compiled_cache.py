"""The compiled engine's caches: a process keeps each compiled loop by the config less
its argument fields, and the generated module is a file named by the hash of its text
whose machine code numba keeps beside it, so a new process loads rather than compiles;
a cache that cannot be read is rebuilt, never trusted.

numba is an optional extra; the checks that compile skip without it."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from nh_adaptive_tracker.tracker import TrackerGains
from nh_experiments.batch import simulate_batch
from nh_experiments.closed_loop import ClosedLoop
from nh_experiments.runs import base_config

from nh_compiled import module_cache, specializer
from nh_experiments import compiled

try:
    import numba
except ImportError:
    numba = None
needs_numba = pytest.mark.skipif(numba is None, reason="numba (optional extra) not installed")


class _Scaled:
    """A method reading a constant (what the cache file's name must follow)."""

    def __init__(self, scale: float) -> None:
        self.scale = scale

    def apply(self, a, xp):
        return xp.sin(a) * self.scale


def _build(cache: Path | None, scale: float = 2.0) -> tuple[module_cache.CompiledModule, str]:
    spec = specializer.Specializer()
    name = spec.function(_Scaled(scale).apply)
    return spec.build("cache test", cache), name


@pytest.fixture(autouse=True)
def _forget_built_modules() -> Iterator[None]:
    """Each test imports its modules afresh from its own directory."""
    before = set(sys.modules)
    yield
    for name in set(sys.modules) - before:
        if name.startswith("nh_specialized_"):
            del sys.modules[name]


def _as_a_new_process(module: module_cache.CompiledModule) -> None:
    """Forget the imported module: the next build imports it again, as a new process
    would (numba's in-memory dispatchers go with it)."""
    sys.modules.pop(module.name, None)


@needs_numba
def test_a_new_import_loads_the_machine_code_a_compile_left(tmp_path: Path) -> None:
    first, name = _build(tmp_path)
    assert first.path == tmp_path / f"{first.name}.py" and first.path.read_text() == first.text
    assert first.ready(name, (0.25,))(0.25) == math.sin(0.25) * 2.0
    assert first.loaded_from_cache is False
    _as_a_new_process(first)
    second, _ = _build(tmp_path)
    assert second.path == first.path and second.module is not first.module
    assert second.ready(name, (0.25,))(0.25) == math.sin(0.25) * 2.0
    assert second.loaded_from_cache is True
    # another constant is another text, so another file: never the old machine code
    other, _ = _build(tmp_path, scale=3.0)
    assert other.path != first.path and "3.0" in other.text
    assert other.ready(name, (0.25,))(0.25) == math.sin(0.25) * 3.0
    assert other.loaded_from_cache is False


@needs_numba
def test_a_cache_that_cannot_be_read_is_rebuilt_with_a_warning(tmp_path: Path) -> None:
    first, name = _build(tmp_path)
    first.ready(name, (0.25,))
    index = sorted((tmp_path / "__pycache__").glob(f"{first.name}.*.nbi"))
    assert index, "numba left no cache index"
    for f in index:
        f.write_bytes(f.read_bytes()[:20])  # truncated, as by a full disk or a kill
    _as_a_new_process(first)
    second, _ = _build(tmp_path)
    with pytest.warns(RuntimeWarning, match="cannot be read.*compiling afresh"):
        fn = second.ready(name, (0.25,))
    assert fn(0.25) == math.sin(0.25) * 2.0 and second.loaded_from_cache is False
    _as_a_new_process(second)
    third, _ = _build(tmp_path)  # and the rebuilt cache serves the next one
    third.ready(name, (0.25,))
    assert third.loaded_from_cache is True

    # a truncated module file is written whole again before it is imported
    _as_a_new_process(third)
    third.path.write_text(third.text[:40])
    fourth, _ = _build(tmp_path)
    assert fourth.path.read_text() == fourth.text
    assert fourth.ready(name, (0.25,))(0.25) == math.sin(0.25) * 2.0


@needs_numba
def test_entries_unused_for_a_month_are_pruned_when_a_new_one_is_written(tmp_path) -> None:
    day = 24 * 3600.0
    cached = tmp_path / "__pycache__"
    cached.mkdir()

    def entry(name: str, age_days: float) -> list[Path]:
        files = [tmp_path / f"{name}.py", cached / f"{name}.apply-3.py311.nbi",
                 cached / f"{name}.apply-3.py311.1.nbc"]
        for f in files:
            f.write_text("x")
            os.utime(f, (f.stat().st_atime, time.time() - age_days * day))
        return files

    stale = entry("nh_specialized_" + "a" * 24, 40)
    recent = entry("nh_specialized_" + "b" * 24, 10)
    unrelated = tmp_path / "notes.txt"
    unrelated.write_text("mine")
    os.utime(unrelated, (0, 0))
    first, name = _build(tmp_path)  # a new entry: the stale one goes
    assert not any(f.exists() for f in stale)
    assert all(f.exists() for f in recent) and unrelated.exists() and first.path.exists()
    # loading an entry renews its age; pruning never takes the entry being written
    os.utime(first.path, (0, time.time() - 40 * day))
    _as_a_new_process(first)
    again, _ = _build(tmp_path)
    assert time.time() - again.path.stat().st_mtime < day
    assert module_cache.prune_cache(tmp_path, keep=again.name, now=time.time() + 60 * day) == [
        "nh_specialized_" + "b" * 24]
    assert again.path.exists() and again.ready(name, (0.25,))(0.25) == math.sin(0.25) * 2.0


@needs_numba
def test_an_entry_pruned_by_another_process_while_loading_is_written_again(
        tmp_path: Path, monkeypatch) -> None:
    first, name = _build(tmp_path)
    first.ready(name, (0.25,))
    _as_a_new_process(first)
    touched = []

    def pruned_meanwhile(path: Path) -> None:  # another process's prune, just then
        touched.append(path)
        if len(touched) == 1:
            path.unlink()
            for f in (path.parent / "__pycache__").glob(f"{path.stem}.*"):
                f.unlink()

    monkeypatch.setattr(module_cache, "_touch", pruned_meanwhile)
    second, _ = _build(tmp_path)
    assert touched == [first.path]  # the entry was there, then gone before the import
    assert second.path.read_text() == second.text
    assert second.ready(name, (0.25,))(0.25) == math.sin(0.25) * 2.0
    assert second.loaded_from_cache is False  # its machine code went with it


@needs_numba
def test_without_a_cache_directory_the_module_lives_in_memory() -> None:
    module, name = _build(None)
    assert module.path is None and module.name not in sys.modules
    assert module.ready(name, (0.25,))(0.25) == math.sin(0.25) * 2.0
    assert module.loaded_from_cache is False


def test_cache_dir_follows_the_environment(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv(module_cache.CACHE_ENV, str(tmp_path / "c"))
    assert module_cache.cache_dir() == tmp_path / "c" / "compiled"
    assert module_cache.cache_dir().is_dir()
    monkeypatch.setenv(module_cache.CACHE_ENV, "off")
    assert module_cache.cache_dir() is None
    monkeypatch.delenv(module_cache.CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert module_cache.cache_dir() == tmp_path / "xdg" / "nh" / "compiled"
    (tmp_path / "file").write_text("")  # a directory that cannot be made: said, in memory
    monkeypatch.setenv(module_cache.CACHE_ENV, str(tmp_path / "file"))
    with pytest.warns(RuntimeWarning, match="not kept between processes"):
        assert module_cache.cache_dir() is None


def _loop_text(cfg) -> str:  # noqa: ANN001 - ClosedLoopConfig
    spec = specializer.Specializer()
    spec.define(compiled._sample_loop_source(ClosedLoop(cfg), spec))
    return spec.text("t")


def test_argument_fields_are_arguments_and_the_rest_keys_the_loop() -> None:
    """Configs that differ only in ARGUMENT_FIELDS share a key and generate the same
    text (so those fields really are arguments); a baked field changes both."""
    cfg = base_config("two_wheel", 1.0)
    moved = replace(cfg, x0=cfg.x0 + 0.1, t_final=2.0, dt=0.001, substeps=2,
                    gains=TrackerGains(k=3.0, sigma=0.5, beta=1.0), eps=0.01,
                    effort_limit=5.0, disturbance_bias=0.1, disturbance_std=0.2, seed=7,
                    record_every=5)
    assert {f for f in compiled.ARGUMENT_FIELDS if getattr(cfg, f) is not getattr(moved, f)
            } >= compiled.ARGUMENT_FIELDS - {"engine"}
    assert compiled._cache_key(moved) == compiled._cache_key(cfg)
    assert _loop_text(moved) == _loop_text(cfg)
    for baked in (replace(cfg, goal=np.array([0.1, 0.0, 0.0])),
                  replace(cfg, law="smooth_time_varying"),
                  replace(cfg, time_scale=2.0)):
        assert compiled._cache_key(baked) != compiled._cache_key(cfg)
        assert _loop_text(baked) != _loop_text(cfg)


_RUN = textwrap.dedent("""
    import json, sys
    import numpy as np
    from dataclasses import replace
    from nh_experiments import compiled
    from nh_experiments.batch import simulate_batch
    from nh_experiments.runs import base_config
    cfg = replace(base_config("two_wheel", 0.2), engine="compiled")
    res = simulate_batch(cfg, np.array(json.loads(sys.argv[1])))
    print(json.dumps({"x": res.x_final.tolist(),
                      "from_cache": compiled.compiled_sample_loop(cfg).loaded_from_cache}))
""")


@needs_numba
def test_a_second_process_loads_the_closed_loop_and_gets_the_same_result(tmp_path) -> None:
    starts = [[0.5, 0.3, 0.2], [-0.2, 0.4, -0.3]]
    env = {**os.environ, module_cache.CACHE_ENV: str(tmp_path)}
    runs = []
    for _ in range(2):
        proc = subprocess.run([sys.executable, "-c", _RUN, json.dumps(starts)], env=env,
                              capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stderr[-2000:]
        runs.append(json.loads(proc.stdout.splitlines()[-1]))
    assert [r["from_cache"] for r in runs] == [False, True]
    ref = simulate_batch(base_config("two_wheel", 0.2), np.array(starts))  # numpy engine
    for r in runs:
        np.testing.assert_allclose(r["x"], ref.x_final, rtol=0, atol=1e-12)
    assert runs[0]["x"] == runs[1]["x"]
