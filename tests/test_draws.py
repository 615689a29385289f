"""``antjax.draws``: the one block of random bits every operator draws is ``jax.random.bits``'
own, whichever way it is computed (the fused Threefry or JAX's primitive)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from antjax.draws import random_bits, threefry_key, uniforms

KEYS = {"typed": lambda seed: jax.random.key(seed),
        "raw uint32[2]": lambda seed: jax.random.PRNGKey(seed)}


@pytest.mark.parametrize("kind", sorted(KEYS))
@pytest.mark.parametrize("n", [1, 2, 7, 1000])
def test_random_bits_are_jax_random_bits(kind, n):
    """Bit for bit, eagerly, under jit, and under vmap over a batch of keys (as a population's
    operators draw them), for both key kinds the library meets."""
    key = KEYS[kind](n)
    assert threefry_key(key) is not None  # the fused path, not the fallback
    want = np.asarray(jax.random.bits(key, (n,), jnp.uint32))
    np.testing.assert_array_equal(np.asarray(random_bits(key, n)), want)
    np.testing.assert_array_equal(np.asarray(jax.jit(random_bits, static_argnums=1)(key, n)),
                                  want)
    keys = jax.random.split(key, 5)
    batched = jax.jit(jax.vmap(lambda k: random_bits(k, n)))(keys)
    np.testing.assert_array_equal(
        np.asarray(batched), np.asarray(jax.vmap(lambda k: jax.random.bits(k, (n,)))(keys)))


def test_another_prng_falls_back_to_jax_random_bits():
    key = jax.random.key(3, impl="rbg")
    assert threefry_key(key) is None
    np.testing.assert_array_equal(np.asarray(random_bits(key, 9)),
                                  np.asarray(jax.random.bits(key, (9,), jnp.uint32)))


def test_uniforms_are_24_bit_slices_of_one_block_of_bits():
    """Each name's uniforms are (m + 0.5) / 2**24 for the top 24 bits m of its slice of one
    ``jax.random.bits`` block, in the order the names are given."""
    key = jax.random.key(5)
    shapes = {"a": (3, 2), "b": (), "c": (4,)}
    got = uniforms(key, shapes)
    bits = np.asarray(jax.random.bits(key, (11,), jnp.uint32))
    u = ((bits >> 8).astype(np.float64) + 0.5) / 2 ** 24
    np.testing.assert_array_equal(np.asarray(got["a"]), u[:6].reshape(3, 2).astype(np.float32))
    np.testing.assert_array_equal(np.asarray(got["b"]), u[6].astype(np.float32))
    np.testing.assert_array_equal(np.asarray(got["c"]), u[7:].astype(np.float32))
