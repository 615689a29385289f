"""Random draws from one PRNG call, shared by the world, the tissue and the controllers.

Every operator draws all its randomness as one block of uniforms (``uniforms``: one threefry
call keeps compile times short) and turns slices of it into integers (``randint_u``) or normals
(``normal_u``). ``prefixed`` / ``unprefixed`` let a composite operator draw once for its parts.

``random_bits`` is ``jax.random.bits`` for uint32 words written as one elementwise expression:
the same bits (JAX's default threefry-2x32, counter-based), but XLA fuses it into a single
loop, where the CPU lowering of JAX's own ``threefry2x32`` primitive is a rolled loop whose
state goes through memory five times (3–5× slower at the sizes a generation draws, see
docs/performance.md).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

_ROTATIONS = ((13, 15, 26, 6), (17, 29, 16, 24))  # threefry-2x32's rotations, by round parity
_PARITY = np.uint32(0x1BD11BDA)  # threefry's key-schedule constant


def _rotate_left(x: jax.Array, d: int) -> jax.Array:
    return (x << np.uint32(d)) | (x >> np.uint32(32 - d))


def threefry2x32(k0, k1, x0: jax.Array, x1: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Threefry-2x32 (20 rounds) of the counter pairs (x0, x1) under key (k0, k1): uint32
    arrays in and out, the function of JAX's ``threefry2x32`` primitive."""
    ks = (k0, k1, k0 ^ k1 ^ _PARITY)
    x0, x1 = x0 + ks[0], x1 + ks[1]
    for i in range(5):
        for r in _ROTATIONS[i % 2]:
            x0 = x0 + x1
            x1 = x0 ^ _rotate_left(x1, r)
        x0, x1 = x0 + ks[(i + 1) % 3], x1 + ks[(i + 2) % 3] + np.uint32(i + 1)
    return x0, x1


def _fused_applies(x: jax.Array) -> bool:
    """Whether ``random_bits`` may stand in for ``jax.random.bits`` on key ``x``: a threefry
    key (typed, or raw uint32[2] key data) under JAX's partitionable threefry (the default
    since JAX 0.5; the other setting numbers its counters differently)."""
    if jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key):
        return (jax.random.key_impl(x) == "threefry2x32"
                and jax.config.jax_threefry_partitionable)
    return x.dtype == jnp.uint32 and x.shape == (2,) and jax.config.jax_threefry_partitionable


def random_bits(key: jax.Array, n: int) -> jax.Array:
    """uint32[n]: ``jax.random.bits(key, (n,), jnp.uint32)``, bit for bit, as one fused
    elementwise program (JAX's own path for other key kinds or settings)."""
    x = jnp.asarray(key)
    if n >= 1 << 32 or not _fused_applies(x):
        return jax.random.bits(x, (n,), jnp.uint32)
    k = jax.random.key_data(x) if jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key) else x
    counters = jnp.arange(n, dtype=jnp.uint32)  # the high words of the 64-bit counters are 0
    hi, lo = threefry2x32(k[0], k[1], jnp.zeros_like(counters), counters)
    return hi ^ lo


def uniforms(key: jax.Array, shapes: dict[str, tuple[int, ...]]) -> dict[str, jax.Array]:
    """Many independent draws from ONE PRNG call: name -> float32 uniform in (0, 1).

    Values are ``(m + 0.5) / 2**24`` for 24 random bits m: never 0 or 1.
    """
    sizes = {name: int(np.prod(shape, dtype=np.int64)) for name, shape in shapes.items()}
    bits = random_bits(key, max(1, sum(sizes.values())))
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
