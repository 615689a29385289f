"""Nothing in the world or the evaluation may depend on float summation order, matmul
precision or a device's float32 transcendentals (issue 14): the fixed-order mean, the host
light table, and episode metrics under every ``jax.default_matmul_precision``."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from antjax import exact
from antjax.config import WorldConfig, load_run
from antjax.evolve import registry
from antjax.evolve.evaluate import evaluate
from antjax.world import sensors
from antjax.world.sim import reset
from antjax.world.state import WorldParams


def _pairwise(x: np.ndarray) -> np.float32:
    """NumPy float32 emulation of exact.sum_last's order on a 1-D array."""
    x = list(x.astype(np.float32))
    while len(x) > 1:
        h = len(x) // 2
        x = [np.float32(x[j] + x[j + h]) for j in range(h)] + x[2 * h:]
    return x[0]


def test_mean_adds_in_the_fixed_pairwise_order():
    tiny = np.float32(2.0 ** -24)
    x = np.array([1.0, tiny, tiny, tiny], np.float32)
    # left to right, each 1 + 2**-24 rounds back to 1; pairwise, 2**-24 + 2**-24 survives
    sequential = np.float32(np.float32(np.float32(x[0] + x[1]) + x[2]) + x[3])
    assert sequential == 1.0 and _pairwise(x) == np.float32(1.0 + 2.0 ** -23)
    assert float(jax.jit(exact.mean_last)(x)) == _pairwise(x) / 4  # 1/4 is exact


@pytest.mark.parametrize("n", [1, 2, 3, 5, 7, 8, 100, 101])
def test_mean_matches_the_emulation_under_jit_and_vmap(n):
    x = np.random.default_rng(n).random((3, n)).astype(np.float32) / 30
    want = [_pairwise(row) * (np.float32(1) / np.float32(n)) for row in x]
    np.testing.assert_array_equal(jax.jit(exact.mean_last)(x), want)
    np.testing.assert_array_equal(jax.vmap(exact.mean_last)(x), want)


@pytest.mark.parametrize("cfg", [WorldConfig(), WorldConfig(width=24, height=16, fov=90.0),
                                 WorldConfig(beacon_on=False), WorldConfig(fov=360.0,
                                                                           center_halfwidth=45.0)])
def test_host_light_table_equals_light_of(cfg):
    params = WorldParams.from_config(cfg)
    states = jax.vmap(lambda k: reset(params, k))(jax.random.split(jax.random.key(0), 300))
    # the table path (params known at trace time) and the in-place path (params traced)
    by_table = jax.jit(jax.vmap(lambda s: sensors.light(params, s)))(states)
    in_place = jax.jit(jax.vmap(sensors.light, in_axes=(None, 0)))(params, states)
    for a, b in zip(by_table, in_place, strict=True):
        np.testing.assert_array_equal(a, b)
    assert sensors.host_light_table(params).shape == (4, 2 * cfg.height + 1, 2 * cfg.width + 1)
    lp = np.asarray(by_table[0])
    assert (lp == sensors.LP_CENTER).all() if not cfg.beacon_on else len(set(lp.ravel())) == 3


@pytest.mark.parametrize("controller", ["ant", "fc"])
def test_matmul_precision_does_not_change_episode_metrics(controller):
    """On a GPU (scripts/device_check.sh) bfloat16 and TF32 really change the matmuls, and
    the metrics must not move. XLA's CPU backend computes all three in float32, so on a CPU one
    reduced precision stands for both (each is one more compile of the whole rollout)."""
    run = load_run(None, [f"controller={controller}", "ga.population=4",
                          "evaluation.scenarios=3", "world.timesteps=60",
                          'evaluation.engine="jax"'])
    alg = registry.make_algorithm(run)
    pop = jax.jit(jax.vmap(alg.controller.init))(jax.random.split(jax.random.key(2), 4))
    keys = jax.random.split(jax.random.key(3), 3)
    out = {}
    reduced = ["bfloat16"] if jax.default_backend() == "cpu" else ["bfloat16", "tensorfloat32"]
    for precision in (*reduced, "float32"):
        with jax.default_matmul_precision(precision):
            out[precision] = jax.jit(lambda g: evaluate(alg.controller, alg.params, g,
                                                        keys))(pop)  # the JAX engine
    assert float(jnp.max(out["float32"]["attempted"])) > 0
    for precision in reduced:
        for k in out["float32"]:
            np.testing.assert_array_equal(out[precision][k], out["float32"][k])
