"""JAX's persistent compilation cache, on by default in the user's cache folder.

A run compiles the same programs every time it starts (the generation's ask, score and tell
for the run's shapes); with the cache a later process with the same shapes loads them from
disk instead of compiling them again. ``import antjax`` calls :func:`enable`, so every entry
point (the ``antjax`` command, the scripts, the notebook, a user's own script) shares one
cache per JAX version:

    $XDG_CACHE_HOME/antjax/jax-<jax version>     (~/.cache/antjax/jax-<jax version> if unset)

``ANTJAX_COMPILATION_CACHE`` chooses: unset, ``on``, ``1``, ``true`` or ``yes`` the folder above;
``off``, ``0``, ``false`` or ``no`` no cache; anything else is the folder to use. A cache that
JAX was already given (``JAX_COMPILATION_CACHE_DIR`` or ``jax.config``) is left as it is. The
cache never changes a result: it stores the compiled program of exactly the same computation
(JAX's key covers the program, the compile options, the device and the jax / jaxlib versions).
Nothing is cached inside a run or results folder.
"""

from __future__ import annotations

import os
from pathlib import Path

import jax

ENV = "ANTJAX_COMPILATION_CACHE"
_ON, _OFF = ("", "on", "1", "true", "yes"), ("off", "0", "false", "no")
# Cache every program that takes longer than this to compile (JAX's default is 1 s, which
# leaves out the generation's smaller programs and so costs a second process ~1 s).
MIN_COMPILE_TIME_S = 0.0


def default_folder(env=os.environ) -> Path:
    """``$XDG_CACHE_HOME`` (else ``~/.cache``) / antjax / jax-<version>."""
    base = env.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "antjax" / f"jax-{jax.__version__}"


def folder(env=os.environ) -> Path | None:
    """The cache folder ``ANTJAX_COMPILATION_CACHE`` asks for (None: off)."""
    value = env.get(ENV, "").strip()
    if value.lower() in _OFF:
        return None
    if value.lower() in _ON:
        return default_folder(env)
    return Path(value).expanduser()


def enable(env=os.environ) -> Path | None:
    """Point JAX's persistent cache at :func:`folder` unless JAX already has a cache folder;
    the folder in use (None: no cache). Call before the first compilation: JAX opens its cache
    once per process."""
    current = jax.config.jax_compilation_cache_dir
    if current:
        return Path(current)
    path = folder(env)
    if path is not None:
        jax.config.update("jax_compilation_cache_dir", str(path))
        jax.config.update("jax_persistent_cache_min_compile_time_secs", MIN_COMPILE_TIME_S)
    return path


def disable() -> None:
    """No persistent cache in this process (benchmarks of compile time). Call before the first
    compilation."""
    jax.config.update("jax_compilation_cache_dir", None)
    jax.config.update("jax_enable_compilation_cache", False)
