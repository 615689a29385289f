"""Random draws from one PRNG call, shared by the world, the tissue and the controllers.

Every operator draws all its randomness as one block of uniforms (``uniforms``: one threefry
call keeps compile times short) and turns slices of it into integers (``randint_u``) or normals
(``normal_u``). ``prefixed`` / ``unprefixed`` let a composite operator draw once for its parts.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np


def uniforms(key: jax.Array, shapes: dict[str, tuple[int, ...]]) -> dict[str, jax.Array]:
    """Many independent draws from ONE PRNG call: name -> float32 uniform in (0, 1).

    Values are ``(m + 0.5) / 2**24`` for 24 random bits m: never 0 or 1.
    """
    sizes = {name: int(np.prod(shape, dtype=np.int64)) for name, shape in shapes.items()}
    bits = jax.random.bits(key, (max(1, sum(sizes.values())),), jnp.uint32)
    u = ((bits >> 8).astype(jnp.float32) + 0.5) * (1.0 / (1 << 24))
    out, start = {}, 0
    for name, shape in shapes.items():
        out[name] = u[start:start + sizes[name]].reshape(shape)
        start += sizes[name]
    return out


def prefixed(prefix: str, shapes: dict) -> dict:
    """``shapes`` (or draws) with every name prefixed."""
    return {prefix + name: v for name, v in shapes.items()}


def unprefixed(prefix: str, draws: dict) -> dict:
    """The draws whose name starts with ``prefix``, prefix removed."""
    return {name[len(prefix):]: v for name, v in draws.items() if name.startswith(prefix)}


def randint_u(u: jax.Array, lo, hi) -> jax.Array:
    """int32 uniform in lo..hi−1 from uniforms ``u`` in (0, 1) (``hi`` may be traced)."""
    span = hi - lo
    return (lo + jnp.minimum((u * span).astype(jnp.int32), span - 1)).astype(jnp.int32)


def normal_u(u: jax.Array) -> jax.Array:
    """Standard normal from uniforms in (0, 1) (inverse CDF)."""
    return np.float32(np.sqrt(2.0)) * jax.lax.erf_inv(2.0 * u - 1.0)
