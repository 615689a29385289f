"""Choosing the scoring engine: who runs the episodes of an evaluation (``evaluation.engine``).

- ``"jax"``: the world's ``lax.scan`` over timesteps, vmapped over population × scenarios —
  the engine for accelerators (GPU, TPU).
- ``"native"``: numba kernels on the CPU (``antjax.engine.native``), both cores, behind
  ``jax.pure_callback``; bit-identical results (no RNG of its own; SPEC §6.8 makes the tissue's
  arithmetic exact, and FC / PC / NEAT read their weights on exact grids). Covers ANT, FC,
  PC and NEAT, with or without co-evolved cues, and the hand-designed baselines.
- ``"auto"`` (default): native when JAX runs on one CPU device and numba imports, JAX
  otherwise; a controller the native engine does not cover is scored by JAX. With
  several devices (``--xla_force_host_platform_device_count``, multi-device sharding of the
  population) auto takes JAX, which shards: the native engine runs inside one device's
  callback, so the other devices would wait for it at the generation's collectives (and XLA
  aborts a collective that waits over 40 s, e.g. behind numba's first compilation).

Both take the same inputs (developed genomes, start states, per-step robot-order keys) and
return the same integer episode totals (``antjax.world.metrics.COUNTS``).
"""

from __future__ import annotations

import functools
import sys

import jax

ENGINES = ("auto", "jax", "native")


@functools.cache
def native_available() -> str | None:
    """None when the native engine imports, else why not (one line)."""
    try:
        import antjax.engine.native  # noqa: F401
    except ImportError as err:  # numba missing or broken on this machine
        return f"{type(err).__name__}: {err}"
    return None


@functools.cache
def _warn_fallback(reason: str) -> None:
    print(f"warning: native engine unavailable ({reason}); scoring with the JAX engine",
          file=sys.stderr)


def resolve(engine: str, supported: bool) -> str:
    """``"jax"`` or ``"native"`` for ``evaluation.engine`` = ``engine``; ``supported``: whether
    the native engine has the controller's control step."""
    if engine not in ENGINES:
        raise ValueError(f"evaluation.engine = {engine!r} is not allowed: must be one of "
                         f"{ENGINES}")
    if engine == "jax":
        return "jax"
    missing = native_available()
    if engine == "native":
        if missing is not None:
            raise ValueError(f"evaluation.engine = 'native' is not available here: {missing}")
        if not supported:
            raise ValueError("evaluation.engine = 'native' does not cover this controller "
                             "(ANT, FC, PC, NEAT and the baselines only); use 'auto' or 'jax'")
        return "native"
    if jax.default_backend() != "cpu" or jax.device_count() > 1 or not supported:
        return "jax"
    if missing is not None:
        _warn_fallback(missing)
        return "jax"
    return "native"


def native_supports(controller) -> bool:
    """Whether the native engine has ``controller``'s control step: its kind names one
    (``Policy.native_kind``: ANT, FC, PC and NEAT, with or without co-evolved cues)."""
    return controller.native_kind is not None
