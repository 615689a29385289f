"""Random draws from one PRNG call, shared by the world, the tissue and the controllers.

Every operator draws all its randomness as one block of uniforms (``uniforms``: one threefry
call keeps compile times short) and turns slices of it into integers (``randint_u``) or normals
(``normal_u``). ``prefixed`` / ``unprefixed`` let a composite operator draw once for its parts.

The block's bits are ``jax.random.bits``' own (``random_bits``), computed with the Threefry hash
written out elementwise (``threefry2x32``) where the key is the partitionable Threefry's: XLA
runs it as one fused kernel per half of the block, where JAX's CPU lowering of its primitive is
a rolled loop of small kernels, each a pass over the whole block (a paper generation's
breeding, ``ask``: 0.034–0.037 s → 0.015–0.018 s on a 2-core AMD EPYC). Same bits on every
backend (tests/test_draws.py, and every golden run).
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
    bits = random_bits(key, max(1, sum(sizes.values())))
    u = ((bits >> 8).astype(jnp.float32) + 0.5) * (1.0 / (1 << 24))
    out, start = {}, 0
    for name, shape in shapes.items():
        out[name] = u[start:start + sizes[name]].reshape(shape)
        start += sizes[name]
    return out


THREEFRY_ROTATIONS = ((13, 15, 26, 6), (17, 29, 16, 24))


def threefry2x32(k1, k2, x1, x2):
    """The Threefry-2x32 hash (20 rounds) of counters (x1, x2) under key (k1, k2), uint32.

    The same function as JAX's ``threefry2x32`` primitive, written out elementwise so that it
    fuses into one kernel (JAX's CPU lowering is a rolled loop of small kernels).
    """
    rotl = lambda x, d: (x << np.uint32(d)) | (x >> np.uint32(32 - d))  # noqa: E731
    ks = (k1, k2, k1 ^ k2 ^ np.uint32(0x1BD11BDA))
    x1, x2 = x1 + ks[0], x2 + ks[1]
    for i in range(5):
        for r in THREEFRY_ROTATIONS[i % 2]:
            x1 = x1 + x2
            x2 = rotl(x2, r) ^ x1
        x1, x2 = x1 + ks[(i + 1) % 3], x2 + ks[(i + 2) % 3] + np.uint32(i + 1)
    return x1, x2


def threefry_key(key):
    """(uint32[2] key data, function wrapping uint32[..., 2] data as keys of the same kind)
    when ``key``'s splits and bits are the partitionable Threefry's, else None."""
    key = jnp.asarray(key)
    if not jax.config.jax_threefry_partitionable:
        return None
    if jax.dtypes.issubdtype(key.dtype, jax.dtypes.prng_key):
        impl = jax.random.key_impl(key)
        if str(impl) != "threefry2x32" or key.shape:
            return None
        return jax.random.key_data(key), lambda d: jax.random.wrap_key_data(d, impl=impl)
    if key.dtype == jnp.uint32 and key.shape == (2,) and \
            str(jax.config.jax_default_prng_impl) == "threefry2x32":
        return key, lambda d: d
    return None


def random_bits(key: jax.Array, n: int) -> jax.Array:
    """uint32[n]: ``jax.random.bits(key, (n,), jnp.uint32)``, bit for bit. Where
    ``threefry_key`` applies it is the fused ``threefry2x32`` of counters (0, i), xor of the
    two words, computed in two halves by a loop: the loop's result is a buffer, so XLA cannot
    copy the 20-round hash into each consumer of the block (it does when the hash is fused
    freely, and the tissue's growth loop then compiles for minutes)."""
    fast = threefry_key(key) if n < 2 ** 31 else None
    if fast is None:
        return jax.random.bits(key, (n,), jnp.uint32)
    data, _ = fast
    half = -(-n // 2)

    def block(j, out):
        i = (j * half).astype(jnp.uint32) + jnp.arange(half, dtype=jnp.uint32)
        hi, lo = threefry2x32(data[0], data[1], jnp.zeros_like(i), i)
        return jax.lax.dynamic_update_slice(out, hi ^ lo, (j * half,))

    return jax.lax.fori_loop(0, 2, block, jnp.zeros(2 * half, jnp.uint32))[:n]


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
