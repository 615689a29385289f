"""OpenAI-ES (Salimans et al. 2017) over a controller's real-valued genes, with optax.

The peer a researcher would try first today: a search distribution N(θ, σ²I) over the float
leaves of one genome (weights, thresholds, …); integer and boolean leaves (topology masks,
activation codes, tags) are fixed to those of the initial genome. Each generation draws P/2
antithetic pairs θ ± σε, scores all P on the common training scenarios with the same
evaluator as the GA, shapes fitness by centred ranks, and steps θ with an optax optimizer
(Adam) along the estimated gradient. Floats are clipped to the genome's range [lo, hi] after
each update. ``ES`` is an :class:`antjax.evolve.algorithm.Algorithm` like the GA (``ask``:
update θ, then sample around it; ``score`` / ``tell`` shared), so runs, checkpoints and resume
work unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import optax

from antjax.config import ESConfig, EvaluationConfig, GAConfig
from antjax.controllers.protocol import Controller
from antjax.evolve.algorithm import Algorithm, no_best
from antjax.world.scenarios import resampled_keys, training_keys
from antjax.world.state import WorldParams


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class ESState:
    """The search distribution, its optimizer, and the last scored population (pending,
    between ``ask`` and ``tell``: ``population`` and ``fitness`` None)."""

    mean: Any  # genome: centre θ of the search distribution
    opt_state: Any  # optax state of θ's float leaves
    population: Any  # genomes [P] scored last generation
    fitness: jax.Array  # float32[P]
    key: jax.Array
    scenarios: jax.Array  # training scenario keys [S]
    generation: jax.Array  # int32[]
    best: Any  # best genome seen so far
    best_fitness: jax.Array


def _is_float(x) -> bool:
    return jnp.issubdtype(x.dtype, jnp.floating)


def _floats(genome):
    """The float leaves of a genome (others replaced by None, so they are not optimised)."""
    return jax.tree_util.tree_map(lambda x: x if _is_float(x) else None, genome)


def _with_floats(genome, floats):
    """``genome`` with its float leaves taken from ``floats``."""
    return jax.tree_util.tree_map(lambda g, f: g if f is None else f, genome, floats,
                                  is_leaf=lambda x: x is None)


def centred_ranks(x):
    """float32[P] ranks of ``x`` scaled to [−½, ½] (fitness shaping)."""
    ranks = jnp.argsort(jnp.argsort(x)).astype(jnp.float32)
    return ranks / jnp.maximum(x.shape[0] - 1, 1) - 0.5


@dataclass(frozen=True)
class ES(Algorithm):
    """OpenAI-ES for one controller kind on one world (all static, hashable)."""

    controller: Controller
    params: WorldParams
    ga: GAConfig  # population size
    evaluation: EvaluationConfig
    es: ESConfig

    @property
    def optimizer(self):
        return optax.adam(self.es.learning_rate)

    def _sample(self, key, mean):
        """P genomes: antithetic pairs θ ± σε over the float leaves (P even), clipped."""
        half = self.ga.population // 2
        leaves, treedef = jax.tree_util.tree_flatten(_floats(mean))
        keys = jax.random.split(key, len(leaves))
        eps = [jax.random.normal(k, (half,) + x.shape, x.dtype) for k, x in zip(keys, leaves,
                                                                               strict=True)]
        sigma, (lo, hi) = self.es.sigma, self.es.clip
        pop = [jnp.clip(jnp.concatenate([x + sigma * e, x - sigma * e]), lo, hi)
               for x, e in zip(leaves, eps, strict=True)]
        floats = jax.tree_util.tree_unflatten(treedef, pop)
        p = self.ga.population
        return _with_floats(
            jax.tree_util.tree_map(lambda g: jnp.broadcast_to(g, (p,) + g.shape), mean), floats)

    def _pending(self, mean, opt_state, key, scenarios, generation, best, best_fitness):
        """(population sampled around ``mean``, the pending state that scores it)."""
        k_sample, k_next = jax.random.split(key)
        population = self._sample(k_sample, mean)
        return population, ESState(mean=mean, opt_state=opt_state, population=None,
                                   fitness=None, key=k_next, scenarios=scenarios,
                                   generation=generation, best=best, best_fitness=best_fitness)

    def ask_init(self, key):
        """θ from the controller's ``init``; the first population sampled around it."""
        k_mean, k_next = jax.random.split(key)
        mean = self.controller.init(k_mean)
        scenarios = training_keys(key, self.evaluation.scenarios)
        opt_state = self.optimizer.init(_floats(mean))
        return self._pending(mean, opt_state, k_next, scenarios, jnp.zeros((), jnp.int32),
                             *no_best(mean))

    def update(self, state: ESState):
        """(θ', optimizer state') from the last population's scores: the centred-rank
        antithetic gradient estimate, one optax step, clipped."""
        half = self.ga.population // 2
        shaped = centred_ranks(state.fitness)
        weights = shaped[:half] - shaped[half:]  # antithetic difference per pair
        floats = _floats(state.mean)
        # The perturbations actually applied (after clipping), pair by pair.
        eps = jax.tree_util.tree_map(
            lambda pop: (pop[:half] - pop[half:]) / (2 * self.es.sigma),
            _floats(state.population))
        # Ascent direction on fitness; optax minimises, so pass its negative.
        grad = jax.tree_util.tree_map(
            lambda e: -jnp.tensordot(weights, e, axes=1) / (half * self.es.sigma), eps)
        updates, opt_state = self.optimizer.update(grad, state.opt_state, floats)
        lo, hi = self.es.clip
        new_floats = jax.tree_util.tree_map(lambda x, u: jnp.clip(x + u, lo, hi), floats,
                                            updates)
        return _with_floats(state.mean, new_floats), opt_state

    def ask(self, state: ESState):
        """One update of θ from the scored ``state``, then a new population sampled around
        it."""
        k_scen, k_next = jax.random.split(state.key)
        mean, opt_state = self.update(state)
        scenarios = state.scenarios
        if self.evaluation.resample:
            scenarios = resampled_keys(k_scen, self.evaluation.scenarios)
        return self._pending(mean, opt_state, k_next, scenarios, state.generation + 1,
                             state.best, state.best_fitness)
