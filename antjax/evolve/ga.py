"""The generational GA of SPEC §3, generic over the controller protocol.

``GA.init(key) -> (GAState, metrics)`` draws and scores the initial population;
``GA.step(state) -> (GAState, metrics)`` breeds the next generation (elitism, tournament
selection, crossover, mutation) and scores it. Both are pure functions of arrays and keys; a
``GA`` bundles the static parts (controller, world params, configs), so ``jax.jit(ga.step)``
compiles once for a whole run and can also be ``lax.scan``-ned over several generations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp

from antjax.config import EvaluationConfig, GAConfig
from antjax.controllers.protocol import Controller
from antjax.evolve.evaluate import evaluate, scenario_keys
from antjax.world.state import WorldParams

SCENARIO_STREAM = 1  # fold_in tag of the training-scenario keys (fixed scenarios)


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class GAState:
    """Everything a run needs to continue: the population and its scores, keys, champion."""

    population: Any  # genome pytree, leading axis P
    fitness: jax.Array  # float32[P] mean training fitness of each individual
    key: jax.Array  # PRNG key for the next generation
    scenarios: jax.Array  # PRNG keys [S] of the training scenarios in use
    generation: jax.Array  # int32[] generations bred so far (0 = the initial population)
    best: Any  # genome of the best individual seen so far
    best_fitness: jax.Array  # float32[] its training fitness


def _take(tree, i):
    return jax.tree_util.tree_map(lambda a: a[i], tree)


def tournament(key, fitness, size: int, n: int):
    """int32[n]: winners of ``n`` tournaments of ``size`` uniform picks (ties: first pick)."""
    picks = jax.random.randint(key, (n, size), 0, fitness.shape[0])
    return jnp.take_along_axis(picks, jnp.argmax(fitness[picks], axis=1)[:, None], 1)[:, 0]


def update_best(population, fitness, best, best_fitness):
    """The best genome seen so far and its fitness, given a newly scored population
    (``best`` None: the population's best)."""
    i = jnp.argmax(fitness)
    if best is None:
        return _take(population, i), fitness[i]
    better = fitness[i] > best_fitness
    best = jax.tree_util.tree_map(lambda new, old: jnp.where(better, new, old),
                                  _take(population, i), best)
    return best, jnp.maximum(fitness[i], best_fitness)


def generation_metrics(controller: Controller, state, scores: dict) -> dict:
    """Per-generation record of SPEC §3 (all scalars) for any state with ``population``,
    ``fitness``, ``generation`` and ``best_fitness``; ``scores`` are the mean episode
    metrics [P] of the population."""
    fitness = state.fitness
    i = jnp.argmax(fitness)
    sizes = jax.vmap(controller.describe)(state.population)
    out = {"generation": state.generation, "best_fitness": fitness[i],
           "mean_fitness": jnp.mean(fitness), "median_fitness": jnp.median(fitness),
           "best_ever_fitness": state.best_fitness}
    out |= {f"best_{k}": v[i] for k, v in sizes.items()}
    out |= {f"mean_{k}": jnp.mean(v.astype(jnp.float32)) for k, v in sizes.items()}
    out |= {f"best_{k}": v[i] for k, v in scores.items() if k != "fitness"}
    return out


@dataclass(frozen=True)
class GA:
    """A GA for one controller kind on one world (all static, hashable)."""

    controller: Controller
    params: WorldParams
    ga: GAConfig
    evaluation: EvaluationConfig

    def score(self, population, scenarios) -> dict:
        """Mean episode metrics [P] of a population on scenario keys [S]."""
        return evaluate(self.controller, self.params, population, scenarios,
                        self.evaluation.batch_size, self.evaluation.robot_counts,
                        self.evaluation.engine)

    def init(self, key) -> tuple[GAState, dict]:
        """The initial population (pre-grown, SPEC §2.5), scored, and its metrics."""
        k_pop, k_next = jax.random.split(key)
        scenarios = scenario_keys(jax.random.fold_in(key, SCENARIO_STREAM),
                                  self.evaluation.scenarios)
        population = jax.vmap(self.controller.init)(
            jax.random.split(k_pop, self.ga.population))
        return self._scored(population, scenarios, k_next, jnp.zeros((), jnp.int32), None, None)

    def _scored(self, population, scenarios, key, generation, best, best_fitness):
        scores = self.score(population, scenarios)
        best, best_fitness = update_best(population, scores["fitness"], best, best_fitness)
        state = GAState(population=population, fitness=scores["fitness"], key=key,
                        scenarios=scenarios, generation=generation, best=best,
                        best_fitness=best_fitness)
        return state, generation_metrics(self.controller, state, scores)

    def breed(self, key, population, fitness):
        """The next population: the ``elite`` best unchanged, then offspring of tournament
        winners, crossed over with probability ``p_crossover`` and always mutated."""
        p, elite = self.ga.population, self.ga.elite
        n = p - elite
        k_a, k_b, k_cross, k_do, k_mut = jax.random.split(key, 5)
        size = self.ga.tournament_size
        a = _take(population, tournament(k_a, fitness, size, n))
        b = _take(population, tournament(k_b, fitness, size, n))
        crossed = jax.vmap(self.controller.crossover)(jax.random.split(k_cross, n), a, b)
        do_cross = jax.random.bernoulli(k_do, self.ga.p_crossover, (n,))
        parents = jax.tree_util.tree_map(
            lambda c, x: jnp.where(do_cross.reshape((n,) + (1,) * (x.ndim - 1)), c, x),
            crossed, a)
        children = jax.vmap(self.controller.mutate)(jax.random.split(k_mut, n), parents)
        elites = _take(population, jnp.argsort(-fitness, stable=True)[:elite])
        return jax.tree_util.tree_map(lambda e, c: jnp.concatenate([e, c]), elites, children)

    def step(self, state: GAState) -> tuple[GAState, dict]:
        """One generation: breed from ``state`` and score the new population."""
        k_breed, k_scen, k_next = jax.random.split(state.key, 3)
        population = self.breed(k_breed, state.population, state.fitness)
        scenarios = state.scenarios
        if self.evaluation.resample:
            scenarios = scenario_keys(k_scen, self.evaluation.scenarios)
        return self._scored(population, scenarios, k_next, state.generation + 1, state.best,
                            state.best_fitness)
