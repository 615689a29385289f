"""The contract of every search algorithm (GA, ES, NEAT): ask → score → tell.

evosax's shape, with the scoring step made explicit so that one evaluator serves all::

    population, pending = algorithm.ask_init(key)        # generation 0: drawn, not scored
    population, pending = algorithm.ask(state)           # later generations: bred / sampled
    scores = algorithm.score(population, pending.scenarios)   # mean episode metrics [P]
    state, metrics = algorithm.tell(pending, population, scores)

``score`` is one function for every algorithm: :func:`antjax.evolve.evaluate.evaluate` of the
algorithm's controller on its world with its scoring record (``Algorithm.scoring``: the
evaluation settings, engine resolved once; common scenarios, chunked by ``batch_size``,
hybrid ``robot_counts``). ``ask`` / ``tell`` are pure functions of arrays and keys for GA and
ES (so the loop compiles each once with ``jax.jit``); NEAT keeps neat-python's bookkeeping on
the host (its ``compiled()`` jits ``score`` only). ``init`` and ``step`` compose the three, for
``jax.jit(algorithm.step)`` or ``lax.scan`` over generations. The one loop around them (metrics,
progress, checkpoints, signals) is :class:`antjax.evolve.loop.Run`.

A *pending* state is the state between ask and tell: its keys, scenarios and generation are
those of the population being scored; ``population`` and ``fitness`` are None until ``tell``;
``best`` and ``best_fitness`` are the best so far (generation 0's: ``no_best``).
A *scored* state has ``population``, ``fitness [P]``, ``scenarios``, ``generation`` (int32[],
generations bred so far), ``best`` (the best genome seen so far) and ``best_fitness``.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P

from antjax import exact
from antjax.controllers.protocol import Policy
from antjax.evolve.checkpoint import CheckpointStore
from antjax.evolve.evaluate import evaluate
from antjax.evolve.scoring import Scoring, for_controller
from antjax.program_cache import Program


def _take(tree, i):
    return jax.tree_util.tree_map(lambda a: a[i], tree)


def no_best(genome):
    """(best genome, its fitness) before anything is scored: ``genome``, any genome of the
    population's structure, as a placeholder with fitness −∞, which every scored individual
    beats. Generation 0's pending state then has the structure of every later one, so
    ``tell`` compiles once for the whole run."""
    return genome, jnp.float32(-jnp.inf)


def update_best(population, fitness, best, best_fitness):
    """The best genome seen so far and its fitness, given a newly scored population (before
    the first: ``no_best``)."""
    i = jnp.argmax(fitness)
    better = fitness[i] > best_fitness
    best = jax.tree_util.tree_map(lambda new, old: jnp.where(better, new, old),
                                  _take(population, i), best)
    return best, jnp.maximum(fitness[i], best_fitness)


def generation_metrics(controller: Policy, state, scores: dict) -> dict:
    """Per-generation record of SPEC §3 (all scalars) for any state with ``population``,
    ``fitness``, ``generation`` and ``best_fitness``; ``scores`` are the mean episode
    metrics [P] of the population."""
    fitness = state.fitness
    i = jnp.argmax(fitness)
    sizes = jax.vmap(controller.describe)(state.population)
    out = {"generation": state.generation, "best_fitness": fitness[i],
           "mean_fitness": exact.mean_last(fitness), "median_fitness": jnp.median(fitness),
           "best_ever_fitness": state.best_fitness}
    out |= {f"best_{k}": v[i] for k, v in sizes.items()}
    out |= {f"mean_{k}": jnp.mean(v.astype(jnp.float32)) for k, v in sizes.items()}
    out |= {f"best_{k}": v[i] for k, v in scores.items() if k != "fitness"}
    return out


def shard_population(state):
    """Shard the population axis over all devices (replicated when P does not divide)."""
    devices = jax.devices()
    p = state.fitness.shape[0]
    if len(devices) == 1 or p % len(devices):
        return state
    by_pop = NamedSharding(Mesh(np.array(devices), ("pop",)), P("pop"))

    def placed(x):
        """``x`` (held whole by this process) as a global array sharded by ``by_pop``: each
        process places its own devices' slices (several processes: ``jax.distributed``)."""
        x = np.asarray(x)
        return jax.make_array_from_callback(x.shape, by_pop, lambda index: x[index])

    return dataclasses.replace(state, population=jax.tree_util.tree_map(placed, state.population),
                               fitness=placed(state.fitness))


class Calls(NamedTuple):
    """An algorithm's four calls as the loop runs them (compiled where they can be)."""

    ask_init: Any
    ask: Any
    score: Any
    tell: Any


class Algorithm:
    """Base of the search algorithms: ``score``, ``tell``, ``init``, ``step`` and the loop's
    hooks written once. Subclasses are frozen dataclasses with (at least) ``controller``,
    ``params`` (WorldParams) and ``evaluation`` (EvaluationConfig) and define ``ask_init``
    and ``ask``."""

    controller: Policy
    params: Any
    evaluation: Any

    def ask_init(self, key) -> tuple[Any, Any]:
        """(initial population [P], pending state)."""
        raise NotImplementedError

    def ask(self, state) -> tuple[Any, Any]:
        """(next population [P], pending state) from a scored state."""
        raise NotImplementedError

    def population_shape(self, key):
        """The initial population's leaves as ``jax.ShapeDtypeStruct`` (for ``--dry-run``):
        traced abstractly, nothing computed."""
        return jax.eval_shape(self.ask_init, key)[0]

    @functools.cached_property
    def scoring(self) -> Scoring:
        """The scoring record (``antjax.evolve.scoring``): ``evaluation`` with its engine
        resolved for this controller's phenotypes, once per algorithm."""
        return for_controller(self.evaluation, self.controller)

    def score(self, population, scenarios) -> dict:
        """Mean episode metrics [P] of a population on scenario keys [S]."""
        return evaluate(self.controller, self.params, population, scenarios, self.scoring)

    def tell(self, state, population, scores: dict):
        """(scored state, generation metrics): ``population`` and its fitness written into
        the pending ``state``, the best genome so far updated."""
        fitness = scores["fitness"]
        best, best_fitness = update_best(population, fitness, state.best, state.best_fitness)
        state = dataclasses.replace(state, population=population, fitness=fitness, best=best,
                                    best_fitness=best_fitness)
        return state, generation_metrics(self.controller, state, scores)

    def init(self, key):
        """(scored initial state, its metrics)."""
        population, state = self.ask_init(key)
        return self.tell(state, population, self.score(population, state.scenarios))

    def step(self, state):
        """One generation, ``tell ∘ score ∘ ask``: (scored state, its metrics)."""
        population, state = self.ask(state)
        return self.tell(state, population, self.score(population, state.scenarios))

    # -- hooks of the loop ----------------------------------------------------------------

    def compiled(self) -> Calls:
        """The calls the loop makes, each compiled once for the whole run, their traced
        programs kept on disk for the next process (``antjax.program_cache``)."""
        return Calls(*(Program(f) for f in (self.ask_init, self.ask, self.score, self.tell)))

    def place(self, state):
        """A scored state placed on the devices for the loop (population axis sharded)."""
        return shard_population(state)

    def checkpoints(self, directory, keep: int):
        """The store of this algorithm's checkpoints (orbax, restored against :meth:`like`)."""
        return CheckpointStore(directory, keep=keep)

    def like(self):
        """Abstract scored state (shapes, dtypes) to restore checkpoints against: the pending
        initial state (``no_best`` gives it the structure of every later one) holding its
        population and a fitness [P] of the best fitness's dtype, as ``tell`` writes them,
        so that no scoring is traced."""
        population, pending = jax.eval_shape(self.ask_init, jax.random.key(0))
        p = jax.tree_util.tree_leaves(population)[0].shape[0]
        fitness = jax.ShapeDtypeStruct((p,), pending.best_fitness.dtype)
        return dataclasses.replace(pending, population=population, fitness=fitness)

    def best_like(self):
        """Abstract best genome (the structure, shapes and dtypes of ``state.best``): what a
        run's exported champion is read against."""
        return self.like().best
