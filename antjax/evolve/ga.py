"""The generational GA of SPEC §3, generic over the controller protocol.

An :class:`antjax.evolve.algorithm.Algorithm`: ``GA.ask_init(key)`` draws the initial
population, ``GA.ask(state)`` breeds the next one (elitism, tournament selection, crossover,
mutation), ``score`` / ``tell`` are the shared ones. ``GA.init(key) -> (GAState, metrics)`` and
``GA.step(state) -> (GAState, metrics)`` compose them. All are pure functions of arrays and
keys; a ``GA`` bundles the static parts (controller, world params, configs), so
``jax.jit(ga.step)`` compiles once for a whole run and can also be ``lax.scan``-ned over
several generations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp

from antjax.config import EvaluationConfig, GAConfig
from antjax.controllers.protocol import Controller
from antjax.evolve.algorithm import Algorithm, _take, no_best
from antjax.world.scenarios import resampled_keys, training_keys
from antjax.world.state import WorldParams


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class GAState:
    """Everything a run needs to continue: the population and its scores, keys, champion
    (pending, between ``ask`` and ``tell``: ``population`` and ``fitness`` None)."""

    population: Any  # genome pytree, leading axis P
    fitness: jax.Array  # float32[P] mean training fitness of each individual
    key: jax.Array  # PRNG key for the next generation
    scenarios: jax.Array  # PRNG keys [S] of the training scenarios in use
    generation: jax.Array  # int32[] generations bred so far (0 = the initial population)
    best: Any  # genome of the best individual seen so far
    best_fitness: jax.Array  # float32[] its training fitness


def tournament(key, fitness, size: int, n: int):
    """int32[n]: winners of ``n`` tournaments of ``size`` uniform picks (ties: first pick)."""
    picks = jax.random.randint(key, (n, size), 0, fitness.shape[0])
    return jnp.take_along_axis(picks, jnp.argmax(fitness[picks], axis=1)[:, None], 1)[:, 0]


@dataclass(frozen=True)
class GA(Algorithm):
    """A GA for one controller kind on one world (all static, hashable)."""

    controller: Controller
    params: WorldParams
    ga: GAConfig
    evaluation: EvaluationConfig

    def ask_init(self, key) -> tuple[Any, GAState]:
        """The initial population (pre-grown, SPEC §2.5) and its pending state."""
        k_pop, k_next = jax.random.split(key)
        scenarios = training_keys(key, self.evaluation.scenarios)
        population = jax.vmap(self.controller.init)(
            jax.random.split(k_pop, self.ga.population))
        best, best_fitness = no_best(_take(population, 0))
        return population, GAState(population=None, fitness=None, key=k_next,
                                   scenarios=scenarios, generation=jnp.zeros((), jnp.int32),
                                   best=best, best_fitness=best_fitness)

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

    def ask(self, state: GAState) -> tuple[Any, GAState]:
        """The next population, bred from ``state``, and its pending state."""
        k_breed, k_scen, k_next = jax.random.split(state.key, 3)
        population = self.breed(k_breed, state.population, state.fitness)
        scenarios = state.scenarios
        if self.evaluation.resample:
            scenarios = resampled_keys(k_scen, self.evaluation.scenarios)
        return population, GAState(population=None, fitness=None, key=k_next,
                                   scenarios=scenarios, generation=state.generation + 1,
                                   best=state.best, best_fitness=state.best_fitness)
