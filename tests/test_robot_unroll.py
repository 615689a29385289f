"""The world step's robot loop (``world.step.robot_unroll``): every unrolling gives the same
bits — batched episodes from busy starts with both behaviour-order paths, and a GA's scores
with ``evaluation.robot_unroll`` — the backend picks the default, and bad values are refused.

The parity tests against the NumPy reference and the native engine run with this CPU's
default (a rolled loop), so these tests are what ties the accelerators' unrolled loop to them.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from invariants import assert_trees_equal

from antjax.config import WorldConfig, load_run
from antjax.evolve.registry import make_algorithm
from antjax.world.sim import reset, step_keys
from antjax.world.state import WorldParams
from antjax.world.step import robot_unroll, step

N_ROBOTS = 5  # not a multiple of 4: the unrolled loop's remainder iteration runs too
UNROLLS = (1, 4)  # 4: one unrolled iteration and a remainder


def _episodes(params, unroll, behaviour_order, n_worlds=6):
    """Final states [W] of W worlds after ``params.timesteps`` steps of dense random bits."""
    def one(key):
        k_reset, k_bits, k_run = jax.random.split(key, 3)
        bits = jax.random.bernoulli(k_bits, 0.7, (params.timesteps, N_ROBOTS,
                                                  params.n_behaviours))
        _, order_keys = step_keys(k_run, params.timesteps)

        def body(s, x):
            b, k = x
            return step(params, s, b, key=k, behaviour_order=behaviour_order,
                        unroll=unroll), None

        return jax.lax.scan(body, reset(params, k_reset), (bits, order_keys))[0]

    return jax.jit(jax.vmap(one))(jax.random.split(jax.random.key(11), n_worlds))


@pytest.mark.parametrize("behaviours", ["basis", "primitives"])
def test_every_unrolling_gives_the_same_episodes(behaviours):
    params = WorldParams.from_config(WorldConfig(
        n_robots=N_ROBOTS, behaviours=behaviours, width=12, height=12, dump_origin=(4, 4),
        dump_size=4, n_resources=50, timesteps=25))
    order = None if behaviours == "basis" else jnp.arange(params.n_behaviours)[::-1]
    first, *rest = [_episodes(params, u, order) for u in UNROLLS]
    assert int(first.delivered.sum()) > 0 and int(first.handoffs.sum()) > 0
    for u, other in zip(UNROLLS[1:], rest, strict=True):
        assert_trees_equal(first, other, f"robot loop unrolled {u} vs rolled")


def test_scores_do_not_depend_on_evaluation_robot_unroll():
    """A JAX-engine generation scored with the loop rolled and unrolled: the same bits."""
    base = ['evaluation.engine="jax"', 'controller="fc"', "ga.population=3",
            "evaluation.scenarios=2", "world.timesteps=30", "evaluation.batch_size=0"]
    scores = []
    for unroll in (1, 4):
        alg = make_algorithm(load_run(None, [*base, f"evaluation.robot_unroll={unroll}"]))
        population, pending = alg.ask_init(jax.random.key(3))
        scores.append(jax.jit(alg.score)(population, pending.scenarios))
    assert float(np.asarray(scores[0]["attempted"]).sum()) > 0  # robots moved
    assert_trees_equal(scores[0], scores[1], "robot_unroll 1 vs 4")


@pytest.mark.parametrize(("backend", "expected"), [("cpu", 1), ("gpu", 4), ("tpu", 4)])
def test_the_backend_picks_the_default(monkeypatch, backend, expected):
    monkeypatch.setattr(jax, "default_backend", lambda: backend)
    assert robot_unroll(16) == expected
    assert robot_unroll(2) == min(2, expected)  # never more than the robots
    assert robot_unroll(16, 8) == 8 and robot_unroll(3, 8) == 3


@pytest.mark.parametrize("value", ["0", "256", '"fast"', "2.5", "true"])
def test_bad_robot_unroll_is_refused(value):
    with pytest.raises(ValueError, match=r"^evaluation.robot_unroll = .* is not allowed: must "
                                         r'be an integer in \[1, 255\] or "auto"$'):
        load_run(None, [f"evaluation.robot_unroll={value}"])
