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
import os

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
