"""``antjax.draws.random_bits``: JAX's own random bits, bit for bit, by a fused expression."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from antjax.draws import random_bits, threefry2x32, uniforms


def test_threefry_known_answer():
    """Random123's published known-answer vectors for threefry2x32 with 20 rounds (the
    ones JAX's own tests use): an independent check of the rounds and the key schedule."""
    u32 = np.uint32
    cases = [((0, 0), (0, 0), (0x6B200159, 0x99BA4EFE)),
             ((0xFFFFFFFF, 0xFFFFFFFF), (0xFFFFFFFF, 0xFFFFFFFF), (0x1CB996FC, 0xBB002BE7)),
             ((0x13198A2E, 0x03707344), (0x243F6A88, 0x85A308D3), (0xC4923A9C, 0x483DF7A0))]
    for key, count, want in cases:
        got = threefry2x32(u32(key[0]), u32(key[1]), jnp.asarray([count[0]], jnp.uint32),
                           jnp.asarray([count[1]], jnp.uint32))
        assert (int(got[0][0]), int(got[1][0])) == want


@pytest.mark.parametrize("n", [1, 2, 7, 1000, 40_001])
def test_random_bits_equal_jax_bits(n):
    for seed in (0, 1, 2**31 + 5):
        key = jax.random.key(seed)
        want = jax.random.bits(key, (n,), jnp.uint32)
        np.testing.assert_array_equal(random_bits(key, n), want)
        np.testing.assert_array_equal(random_bits(jax.random.key_data(key), n), want)
        np.testing.assert_array_equal(jax.jit(random_bits, static_argnums=1)(key, n), want)


def test_random_bits_under_vmap_and_split_keys():
    keys = jax.random.split(jax.random.key(3), 17)
    got = jax.vmap(lambda k: random_bits(k, 5))(keys)
    want = jax.vmap(lambda k: jax.random.bits(k, (5,), jnp.uint32))(keys)
    np.testing.assert_array_equal(got, want)


def test_other_key_kinds_use_jax_itself():
    key = jax.random.key(0, impl="rbg")
    np.testing.assert_array_equal(random_bits(key, 9), jax.random.bits(key, (9,), jnp.uint32))


def test_uniforms_are_open_and_on_24_bits():
    u = uniforms(jax.random.key(0), {"a": (3, 4), "b": (5,)})
    assert u["a"].shape == (3, 4) and u["b"].shape == (5,)
    flat = np.concatenate([np.ravel(u["a"]), u["b"]])
    assert np.all((flat > 0) & (flat < 1))
    np.testing.assert_array_equal((flat * 2**24 - 0.5) % 1, 0)
