"""The native kernels' on-disk cache is stamped with one digest of every source they compile in
(``antjax.engine.kernels.cache``), so an edit to any of them recompiles every kernel; and
processes that start together compile the kernels once (``native._compile_once``)."""

from __future__ import annotations

import ast
import fcntl
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numba
import pytest
from native_world import probe_call

from antjax.engine import kernels, native
from antjax.engine.kernels import cache, control, designer, driver, world

PACKAGE = Path(kernels.__file__).parent
KERNEL_MODULES = (control, designer, driver, world)


def _antjax_imports(path: Path) -> set[str]:
    """The antjax modules a file imports (``from antjax.x import y`` as ``antjax.x``, or as
    ``antjax.x.y`` when that is a module)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("antjax"):
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                names.add(sub if _is_module(sub) else node.module)
        elif isinstance(node, ast.Import):
            names |= {a.name for a in node.names if a.name.startswith("antjax")}
    return names


def _is_module(name: str) -> bool:
    import importlib.util

    try:
        return importlib.util.find_spec(name) is not None
    except ModuleNotFoundError:
        return False


def test_the_stamp_holds_exactly_the_modules_the_kernel_files_import():
    imported = set().union(*(_antjax_imports(p) for p in PACKAGE.glob("*.py")))
    outside = {m for m in imported if not m.startswith(kernels.__name__)}
    assert outside == set(cache.SOURCES)


def test_every_kernel_is_cached_under_the_digest():
    dispatchers = [v for m in KERNEL_MODULES for v in vars(m).values()
                   if isinstance(v, numba.core.registry.CPUDispatcher)]
    assert {d.py_func.__name__ for d in dispatchers} >= {"episodes", "sense", "act", "ant_bits",
                                                          "designer_bits", "memo_slot"}
    for d in dispatchers:
        assert d._cache._impl.locator.get_source_stamp() == cache.digest(), d.py_func.__name__


def test_the_digest_covers_the_package_and_every_source():
    files = cache.source_files()
    assert {p.name for p in files} >= {"driver.py", "world.py", "control.py", "designer.py",
                                       "cache.py", "encoding.py", "scripted.py"}
    assert len(files) == len(set(files)) == len(list(PACKAGE.glob("*.py"))) + len(cache.SOURCES)


@pytest.mark.parametrize("which", [0, -1])
def test_an_edit_to_any_source_changes_the_digest(tmp_path, which):
    """One byte more in the package's first file or in the last module of ``SOURCES`` (where
    the kernels take constants from) gives another stamp; the same bytes give the same one."""
    copies = []
    for k, path in enumerate(cache.source_files()):
        copies.append(tmp_path / f"{k}" / path.name)
        copies[-1].parent.mkdir()
        shutil.copy(path, copies[-1])
    before = cache.digest_of(copies)
    assert before == cache.digest()
    with copies[which].open("a") as f:
        f.write("\n")
    assert cache.digest_of(copies) != before


class _Kernel:
    """A stand-in for ``driver.episodes``: records each call's scenario count and whether
    another open file could take the compile lock meanwhile."""

    def __init__(self, cache_path: Path):
        self.signatures, self._cache = [], SimpleNamespace(_cache_path=str(cache_path))
        self.calls = []

    def __call__(self, *args):
        with open(native.compile_lock_path()) as other:
            try:
                fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)
                locked = False
            except BlockingIOError:
                locked = True
        self.calls.append((args[9].shape[0], locked))  # start buffers [S, L]


def test_the_first_call_compiles_on_no_scenarios_under_the_lock(tmp_path, monkeypatch):
    """A process's first kernel call is preceded by the same call on none of its scenarios
    while it holds the lock beside numba's cache (where other processes wait); once the
    kernels are compiled or loaded (a signature), calls go straight to them."""
    kernel = _Kernel(tmp_path / "cache")
    monkeypatch.setattr(driver, "episodes", kernel)
    probe_call()
    assert kernel.calls == [(0, True), (1, False)]
    kernel.signatures.append("compiled")
    probe_call()
    assert kernel.calls[2:] == [(1, False)]


def test_the_empty_call_compiles_the_kernel_the_real_call_runs():
    """The call on no scenarios has the real call's argument types: one compiled kernel."""
    probe_call()
    assert len(driver.episodes.signatures) == 1


@pytest.mark.slow  # two fresh compilations' worth of waiting (~40 s)
def test_processes_started_together_compile_the_kernels_once(tmp_path):
    """Two processes on an empty numba cache: one compiles, the other loads what it wrote."""
    code = ("import json, sys; sys.path.insert(0, {tests!r}); import native_world; "
            "native_world.probe_call(); from antjax.engine.kernels import driver; "
            "s = driver.episodes.stats; "
            "print(json.dumps([sum(s.cache_misses.values()), sum(s.cache_hits.values())]))")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    children = [subprocess.Popen([sys.executable, "-c", code.format(tests=str(Path(__file__)
                                                                          .parent))],
                                 env=env, stdout=subprocess.PIPE, text=True) for _ in range(2)]
    counts = sorted(json.loads(c.communicate(timeout=600)[0].splitlines()[-1]) for c in children)
    assert counts == [[0, 1], [1, 0]]  # (compiled, loaded): one each
