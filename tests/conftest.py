"""Shared fixtures.

``world_impl`` runs the hand-worked world tests (tests/test_reference_world.py) against every
implementation registered in :data:`WORLD_IMPLS`. An implementation is an object with

* ``observe(world, state) -> uint8[N, 41]``
* ``sensors(world, state) -> list[dict]`` (keys V, C, S, LP, LD, M as in the reference)
* ``step(world, state, bits, robot_order, behaviour_order) -> state``

taking the reference's world dicts (``antjax.reference.world.world_from_config``) and state
dicts (``make_state``) and returning state dicts with the same keys. To check another
implementation, register a zero-argument factory for such an object (e.g. an adapter that
converts the dicts to and from the JAX simulator's pytrees) under a new name below.
"""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from xla_compile import with_fast_compile

# Before any JAX work: the suite compiles with XLA's optimisation off (tests/xla_compile.py);
# subprocesses inherit it.
os.environ["XLA_FLAGS"] = with_fast_compile(os.environ.get("XLA_FLAGS", ""))

# The suite never writes into the user's compilation cache (antjax turns it on at import; the
# session fixture below gives the tests their own); subprocesses inherit this.
os.environ["ANTJAX_COMPILATION_CACHE"] = "off"

WORLD_IMPLS = {
    "reference": lambda: importlib.import_module("antjax.reference.world"),
    "jax": lambda: importlib.import_module("jax_world").JaxWorld,
    "native": lambda: importlib.import_module("native_world").NativeWorld,
}


@pytest.fixture(params=sorted(WORLD_IMPLS))
def world_impl(request):
    """One implementation of the world (observe, sensors, step), per registered name."""
    return WORLD_IMPLS[request.param]()


@pytest.fixture(scope="session", autouse=True)
def _compilation_cache(tmp_path_factory):
    """Share compiled programs between tests (many build identical runs and worlds), between
    pytest-xdist's worker processes (their temporary folders share a parent) and with every
    child process a test starts (killed runs, signals, the notebook's kernel, the sharded
    run), through JAX's own environment variables, which the children inherit."""
    import jax

    root = tmp_path_factory.getbasetemp()
    cache = (root.parent if os.environ.get("PYTEST_XDIST_WORKER") else root) / "jax-cache"
    cache.mkdir(exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", str(cache))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    os.environ.update(JAX_COMPILATION_CACHE_DIR=str(cache),
                      JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS="0",
                      JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES="0")


_KERNELS = pytest.StashKey[subprocess.Popen]()  # the kernels' compile (pytest_configure)


def pytest_configure(config):
    """With pytest-xdist's workers, compile the native kernels into numba's cache in a child of
    this (controlling, otherwise idle) process while the workers start and collect: without
    it the first worker to reach a native test compiles them (~25 s) while the other, if it
    reaches one too, waits on the compile lock (``native._compile_once``) with its core idle;
    with it a worker that reaches one early waits for the child, whose compile then has that
    core. Any failure shows in the native tests themselves, which compile when the cache is
    empty."""
    if getattr(config.option, "numprocesses", None) and not os.environ.get("PYTEST_XDIST_WORKER"):
        config.stash[_KERNELS] = subprocess.Popen(
            [sys.executable, "-c", "import native_world; native_world.probe_call()"],
            cwd=Path(__file__).parent, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def pytest_unconfigure(config):
    """Stop the kernels' compile if the session ended first (numba writes its cache files
    whole, and the lock goes with the process)."""
    child = config.stash.get(_KERNELS, None)
    if child is not None:
        child.kill()
        child.wait()


def pytest_collection_modifyitems(items):
    """The order pytest-xdist hands out whole test files (``--dist loadfile
    --no-loadscope-reorder``) to whichever worker is free: ``WHILE_THE_KERNELS_COMPILE`` first,
    then the rest heaviest first by tests/file_seconds.json (``scripts/suite_seconds.py``), so
    the long files start early and the short ones fill in at the end; a file the table does
    not name goes before the rest. Each file keeps its own order of tests."""
    seconds = json.loads((Path(__file__).parent / "file_seconds.json").read_text())

    def rank(item):
        name = item.path.name
        if name in WHILE_THE_KERNELS_COMPILE:
            return (0, WHILE_THE_KERNELS_COMPILE.index(name))
        return (1, -seconds.get(name, float("inf")))

    items.sort(key=rank)


# Test files that never call the native kernels, ~25–45 s each: the first two per worker keep
# both busy while ``pytest_configure``'s child compiles the kernels (a native test would wait).
WHILE_THE_KERNELS_COMPILE = ("test_variation.py", "test_world_parity.py", "test_world.py",
                             "test_tissue_parity.py")
