"""OpenAI-ES: fitness shaping, the update climbs a known objective, runs resume exactly."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from antjax.config import load_run
from antjax.evolve.es import ESState, _floats, centred_ranks
from antjax.evolve.registry import make_algorithm

TINY = ["algorithm=es", "ga.population=8", "evaluation.scenarios=2", "world.timesteps=20"]


def test_centred_ranks():
    r = np.asarray(centred_ranks(jnp.array([3.0, -1.0, 10.0, 0.5])))
    np.testing.assert_allclose(r, [1 / 6, -0.5, 0.5, -1 / 6], rtol=1e-6)


def _distance(genome, target):
    return sum(float(jnp.sum((x - target) ** 2))
               for x in jax.tree_util.tree_leaves(_floats(genome)))


def test_update_climbs_a_quadratic():
    """With fitness −‖θ − 0.3‖² over the float genes, θ moves towards 0.3 every update."""
    es = make_algorithm(load_run(None, TINY + ["ga.population=64", "es.learning_rate=0.05"]))
    mean = es.controller.init(jax.random.key(0))
    state = ESState(mean=mean, opt_state=es.optimizer.init(_floats(mean)),
                    population=es._sample(jax.random.key(1), mean), fitness=None,
                    key=jax.random.key(2), scenarios=None, generation=jnp.int32(0),
                    best=None, best_fitness=None)
    target = 0.3

    def objective(pop):
        leaves = jax.tree_util.tree_leaves(_floats(pop))
        return -sum(jnp.sum((x - target) ** 2, axis=tuple(range(1, x.ndim))) for x in leaves)

    update = jax.jit(es.update)
    distances = [_distance(state.mean, target)]
    for i in range(5):
        state = dataclasses.replace(state, fitness=objective(state.population))
        mean, opt_state = update(state)
        population = es._sample(jax.random.key(i + 10), mean)
        state = dataclasses.replace(state, mean=mean, opt_state=opt_state,
                                    population=population)
        distances.append(_distance(mean, target))
    assert all(b < a for a, b in zip(distances, distances[1:], strict=False)), distances


def test_es_population_is_antithetic_and_keeps_structure():
    es = make_algorithm(load_run(None, TINY))
    state, metrics = jax.jit(es.init)(jax.random.key(1))
    for m, pop in zip(jax.tree_util.tree_leaves(state.mean),
                      jax.tree_util.tree_leaves(state.population), strict=True):
        if jnp.issubdtype(m.dtype, jnp.floating):
            plus, minus = pop[:4] - m, pop[4:] - m
            inside = (jnp.abs(pop[:4]) < 1) & (jnp.abs(pop[4:]) < 1)
            np.testing.assert_allclose(np.where(inside, plus + minus, 0), 0, atol=1e-6)
        else:
            assert (pop == m).all()  # topology and codes are not searched
    assert int(metrics["generation"]) == 0


def test_es_run_resumes_exactly(tmp_path):
    from antjax.evolve import run as runs

    cfg = load_run(None, TINY + ["ga.checkpoint_every=2"])
    a = runs.start(cfg, tmp_path / "a", 4, progress=None)
    runs.start(cfg, tmp_path / "b", 2, progress=None)
    b = runs.resume(tmp_path / "b", 4, progress=None)
    for x, y in zip(jax.tree_util.tree_leaves(a.mean), jax.tree_util.tree_leaves(b.mean),
                    strict=True):
        np.testing.assert_array_equal(np.asarray(x), np.asarray(y))
    assert (tmp_path / "a" / "metrics.jsonl").read_text().count("\n") == 5


def test_es_over_fc_improves_fitness():
    """The ES peer on the FC network, on a tiny world with a fixed seed: golden values of
    FC + ES, P 32, 6 scenarios, 150 steps, key 0, 12 generations (measured 2026-12, CPU, again
    after issue 14's fixed-order evaluation means; they change with the FC arithmetic, the ES /
    scenario RNG streams or the means: rerun and paste)."""
    es = make_algorithm(load_run(None, ["controller=fc", "algorithm=es", "ga.population=32",
                                 "evaluation.scenarios=6", "world.timesteps=150"]))
    state, first = jax.jit(es.init)(jax.random.key(0))
    step = jax.jit(es.step)
    for _ in range(12):
        state, last = step(state)
    got = (float(first["mean_fitness"]), float(last["mean_fitness"]), float(state.best_fitness))
    assert got == pytest.approx((0.0024305558763444424, 0.02447916939854622,
                                 0.21666668355464935), abs=1e-7), got
