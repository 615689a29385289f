"""numba's on-disk cache for the engine's kernels, stamped with one digest of their sources.

numba stamps a cached function with the content hash of its own file only, so a kernel that
calls or inlines functions of another file, or compiles in a constant taken from another
module, would load stale machine code after that file changed. The kernels are split by
concern over this package's files and take their constants from the modules that own them
(``SOURCES``), so every kernel is cached under one stamp: the sha256 of all of those files.
Any edit to any of them recompiles every kernel once; nothing is copied and checked at import.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
from pathlib import Path

import numba
from numba.core import caching

# The modules (outside this package) whose numbers or functions the kernels compile in.
# tests/test_kernel_cache.py checks that these are exactly the antjax modules the files import.
SOURCES = ("antjax.encoding", "antjax.world.behaviours", "antjax.world.layout",
           "antjax.world.scripted", "antjax.world.state", "antjax.world.step",
           "antjax.controllers.ant", "antjax.controllers.fixed", "antjax.controllers.neat")


def source_files() -> list[Path]:
    """The files of the stamp: this package's modules, then ``SOURCES``' (in that order)."""
    own = sorted(Path(__file__).parent.glob("*.py"))
    return own + [Path(importlib.util.find_spec(name).origin) for name in SOURCES]


def digest_of(files: list[Path]) -> str:
    """sha256 (hex) over the names and bytes of ``files``, in order."""
    h = hashlib.sha256()
    for path in files:
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


@functools.cache
def digest() -> str:
    """``digest_of(source_files())``: every kernel's stamp (computed once per process)."""
    return digest_of(source_files())


def _stamped(locator: type) -> type:
    """numba's cache locator ``locator`` with ``digest()`` as the source stamp."""
    return type(f"Digest{locator.__name__}", (locator,), {"get_source_stamp": lambda _: digest()})


class _DigestImpl(caching.CompileResultCacheImpl):
    _locator_classes = [_stamped(c) for c in caching.CompileResultCacheImpl._locator_classes]


class _DigestCache(caching.FunctionCache):
    _impl_class = _DigestImpl


def kernel(*, parallel: bool = False, inline: str = "never"):
    """``numba.njit`` with the engine's digest-stamped on-disk cache (what ``cache=True``
    does, with ``digest()`` instead of the function's own file's hash)."""

    def compile_(fn):
        dispatcher = numba.njit(parallel=parallel, inline=inline)(fn)
        dispatcher._cache = _DigestCache(dispatcher.py_func)  # numba's enable_caching
        return dispatcher

    return compile_
