"""The native kernels' on-disk cache is stamped with one digest of every source they compile in
(``antjax.engine.kernels.cache``), so an edit to any of them recompiles every kernel."""

from __future__ import annotations

import ast
import shutil
from pathlib import Path

import numba
import pytest

from antjax.engine import kernels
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
