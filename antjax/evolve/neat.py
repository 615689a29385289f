"""NEAT runs: neat-python breeds on the host, the shared evaluator scores, the one loop runs.

:class:`NEAT` is an :class:`antjax.evolve.algorithm.Algorithm` whose state lives on the host
(neat-python's population, species, innovation tracker and its own ``random`` state):

- ``ask`` packs the population (sorted by genome id) into padded fixed-shape arrays
  (:func:`antjax.controllers.neat.pack`, with a capacity that only grows) and pads the
  population to a multiple of ``evaluation.batch_size``;
- ``score`` is the GA's: one jitted :func:`antjax.evolve.evaluate.evaluate` call on the same
  common training scenarios (``antjax.world.scenarios.training_keys``);
- ``tell`` gives every genome its fitness, writes the GA's per-generation record (plus
  ``species``, ``max_nodes``, ``max_conns``) and lets neat-python reproduce and speciate.

neat-python's global ``random`` is seeded from the run's seed and its state is kept by the
run (saved in checkpoints; the caller's ``random`` state is left untouched). The loop, metrics
log and checkpoint cadence are :class:`antjax.evolve.loop.Run`'s, as for the GA.

Checkpoints are the GA's store (:class:`antjax.evolve.checkpoint.CheckpointStore`: steps are
scored generations, integrity-checked, with fallback to the previous good step) holding a JSON
document (:mod:`antjax.evolve.neat_data`): the population ready to evaluate the next
generation with its species, innovation tracker, indexers, ``random`` state, best genome,
capacity and the NEAT settings. Nothing is unpickled: a folder with the pickles
(``gen-XXXXXX.pkl``) of older releases is refused, never read. A run resumes from the newest
readable checkpoint bit-for-bit, and refuses to resume with other settings.
"""

from __future__ import annotations

import contextlib
import dataclasses
import gc
import math
import random
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import jax
import jax.numpy as jnp
import neat
import numpy as np

from antjax.config import AUTO, EvaluationConfig
from antjax.controllers.neat import (
    CONN_ROUND,
    NODE_ROUND,
    NEATController,
    PackedPopulation,
    capacity_for,
    make_config,
    pack,
    pad_population,
    round_up,
)
from antjax.engine import memory
from antjax.evolve import neat_data
from antjax.evolve.algorithm import Algorithm, Calls, generation_metrics
from antjax.evolve.checkpoint import CheckpointStore, Document
from antjax.evolve.loop import Run
from antjax.world.scenarios import training_keys
from antjax.world.state import WorldParams


@contextlib.contextmanager
def _neat_random(holder: dict):
    """Run neat-python (which uses the global ``random``) on the run's own random state,
    leaving the caller's state untouched."""
    outer = random.getstate()
    random.setstate(holder["state"])
    try:
        yield
    finally:
        holder["state"] = random.getstate()
        random.setstate(outer)


@contextlib.contextmanager
def _collector_paused():
    """Python's cyclic garbage collector off inside the block (as it was after it).
    neat-python's reproduction and speciation allocate ~10⁵ small objects per generation,
    so the collector runs many times in them, its full passes walking every live object of
    the process (JAX's included) to free nothing (the new genomes are all referenced): the
    slow generations of a NEAT run. What the block leaves unreachable
    is collected by the collector's next pass after it."""
    was_on = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_on:
            gc.enable()


@dataclass
class NEATState:
    """A NEAT run between generations (host objects, mutated in place by ask / tell)."""

    population: Any  # neat.Population, ready to evaluate generation population.generation
    rng: dict  # {"state": neat-python's random state}
    best_genome: Any  # best genome ever evaluated (neat-python DefaultGenome), or None
    best_fitness: float
    capacity: tuple[int, int]  # (max_nodes, max_conns) in use
    scenarios: jax.Array  # training scenario keys [S]
    genomes: list | None = None  # the genomes being scored (between ask and tell), by id

    @property
    def generation(self) -> int:
        """The last scored generation (the GA's count: generations bred so far)."""
        return self.population.generation - 1

    @property
    def best(self) -> PackedPopulation:
        """The best genome ever evaluated, packed (one individual, no leading axis)."""
        packed = pack([self.best_genome], self.population.config)
        return jax.tree_util.tree_map(lambda a: a[0], packed)


@dataclass
class NEATRun:
    """Result of :func:`neat_evolve`."""

    population: Any  # neat.Population, ready to evaluate ``generation``
    generation: int  # next generation to evaluate
    best_genome: Any  # best genome ever evaluated (neat-python DefaultGenome)
    best_fitness: float
    capacity: tuple[int, int]  # (max_nodes, max_conns) in use
    config: Any  # the neat.Config


@dataclass(frozen=True)
class NEAT(Algorithm):
    """neat-python's NEAT for packed networks on one world (``overrides``: neat-python
    settings as ``(name, value)`` pairs, see :func:`antjax.controllers.neat.config_text`)."""

    controller: NEATController
    params: WorldParams
    evaluation: EvaluationConfig
    pop_size: int
    seed: int
    overrides: tuple = ()

    @property
    def settings(self) -> dict:
        """What a checkpoint must have been written with to be resumed."""
        return {"seed": self.seed, "pop_size": self.pop_size,
                "n_scenarios": self.evaluation.scenarios,
                "n_behaviours": self.controller.n_behaviours,
                "overrides": dict(self.overrides)}

    def _config(self):
        return make_config(self.controller.n_behaviours, self.pop_size, dict(self.overrides))

    def _scenarios(self, key):
        return training_keys(key, self.evaluation.scenarios)

    def ask_init(self, key):
        """A fresh neat-python population (seeded from ``seed``), packed."""
        config = self._config()
        outer = random.getstate()
        random.seed(self.seed)
        try:
            pop = neat.Population(config)
            rng = {"state": random.getstate()}
        finally:
            random.setstate(outer)
        return self.ask(NEATState(pop, rng, None, -math.inf, (0, 0), self._scenarios(key)))

    def population_shape(self, key):
        """The initial population's leaves as ``jax.ShapeDtypeStruct``: made on the host (its
        state is neat-python objects, which JAX cannot trace; a fresh population is cheap)."""
        population, _ = self.ask_init(key)
        return jax.tree_util.tree_map(lambda a: jax.ShapeDtypeStruct(a.shape, a.dtype),
                                      population)

    def ask(self, state: NEATState):
        """The population to evaluate, packed and padded (P a multiple of the batch size)."""
        pop = state.population
        state.genomes = [pop.population[i] for i in sorted(pop.population)]
        state.capacity = capacity_for(state.genomes, *state.capacity)
        packed = pack(state.genomes, pop.config, *state.capacity)
        batch = self.evaluation.batch_size
        batch = 0 if batch == AUTO else batch  # "auto" chunks whatever P the padding gives
        p = max(round_up(self.pop_size, batch) if batch > 0 else self.pop_size,
                len(state.genomes))
        if batch > 0:
            p = round_up(p, batch)
        return pad_population(packed, p), state

    def tell(self, state: NEATState, population, scores: dict):
        """Fitness to every genome, the generation's record, then neat-python's
        reproduction and speciation (``population.generation`` advances)."""
        pop, genomes = state.population, state.genomes
        n = len(genomes)
        scores = {k: np.asarray(v)[:n] for k, v in jax.device_get(scores).items()}
        fitness = scores["fitness"]
        for g, f in zip(genomes, fitness, strict=True):
            g.fitness = float(f)
        i = int(np.argmax(fitness))
        if fitness[i] > state.best_fitness:
            state.best_genome, state.best_fitness = genomes[i], float(fitness[i])
        # The GA's per-generation record, for the population as packed.
        scored = SimpleNamespace(population=jax.tree_util.tree_map(lambda a: a[:n], population),
                                 fitness=jnp.asarray(fitness), generation=pop.generation,
                                 best_fitness=jnp.float32(state.best_fitness))
        record = {k: np.asarray(v).item()
                  for k, v in generation_metrics(self.controller, scored, scores).items()}
        record["species"] = len(pop.species.species)
        record["max_nodes"], record["max_conns"] = state.capacity

        config = pop.config
        with _neat_random(state.rng), _collector_paused():
            pop.population = pop.reproduction.reproduce(config, pop.species, config.pop_size,
                                                        pop.generation)
            if not pop.species.species:
                pop.population = pop.reproduction.create_new(
                    config.genome_type, config.genome_config, config.pop_size)
            pop.species.speciate(config, pop.population, pop.generation)
        pop.generation += 1
        state.genomes = None
        return state, record

    # -- hooks of the loop ----------------------------------------------------------------

    def compiled(self) -> Calls:
        """neat-python's bookkeeping stays on the host; only ``score`` is compiled."""
        return Calls(self.ask_init, self.ask, jax.jit(self.score), self.tell)

    def place(self, state):
        return state  # host objects: nothing to shard

    def checkpoints(self, directory, keep: int) -> NEATCheckpoints:
        return NEATCheckpoints(self, directory, keep)

    def like(self):
        return Document

    def best_like(self) -> PackedPopulation:
        """The best genome's structure (one packed network); its shapes depend on the run's
        capacity, so the exported champion's own shapes are kept."""
        return PackedPopulation(*(0,) * len(dataclasses.fields(PackedPopulation)))

    def encode(self, state: NEATState) -> Document:
        """A checkpoint document of ``state`` (with the settings it must be resumed with)."""
        data = neat_data.encode(state.population, state.rng["state"], state.best_genome,
                                state.best_fitness, state.capacity)
        return Document(data, settings=self.settings)

    def decode(self, document: dict) -> NEATState:
        """The state of a checkpoint document (``ValueError`` when it is malformed or was
        written with other NEAT settings)."""
        if document.get("settings") != self.settings:
            raise ValueError(f"NEAT run was started with {document.get('settings')}, not "
                             f"{self.settings}; resuming with other settings is refused")
        config = self._config()
        pop, rng, best, best_fitness, capacity = neat_data.decode(document, config)
        _check_capacity(capacity, config, pop.generation, self.pop_size)
        return NEATState(pop, {"state": rng}, best, best_fitness, capacity,
                         self._scenarios(jax.random.key(self.seed)))


def capacity_limit(config, generation: int) -> tuple[int, int]:
    """The largest (max_nodes, max_conns) a run of ``config`` can need by ``generation``
    reproductions: a genome starts with at most ``outputs + hidden`` nodes and
    ``(inputs + hidden + outputs) · (hidden + outputs)`` connections (every node fed by every
    input and node, self-loops included), and neat-python's reproduction
    (a child takes its fitter parent's genes, then one ``mutate``: at most one node added
    by splitting a connection, two connections with it, and one more connection) grows it by
    at most one node and three connections a generation; rounded like ``capacity_for``."""
    gc = config.genome_config
    hidden, n_in, n_out = gc.num_hidden, gc.num_inputs, gc.num_outputs
    return (round_up(n_out + hidden + generation, NODE_ROUND),
            round_up((n_in + hidden + n_out) * (hidden + n_out) + 3 * generation, CONN_ROUND))


def _check_capacity(capacity: tuple[int, int], config, generation: int,
                    population: int) -> None:
    """Refuse a checkpoint's capacity that no run could have reached by ``generation``
    (:func:`capacity_limit`), or whose packed population cannot fit in memory, before
    anything is packed (its SHA-256 is not a secret: anyone can write a valid one)."""
    limit = capacity_limit(config, generation)
    if any(c < 1 or c > m for c, m in zip(capacity, limit, strict=True)):
        raise neat_data.Malformed(
            f"capacity {list(capacity)} is not allowed: a NEAT run at generation {generation} "
            f"needs at most {list(limit)} (max_nodes, max_conns)")
    memory.check_neat_capacity(population, capacity)


PICKLES = "gen-*.pkl"  # NEAT checkpoints of releases before issue 12: never read


class NEATCheckpoints:
    """The checkpoints of a NEAT run: a :class:`CheckpointStore` of JSON documents, with the
    store's interface for NEAT states (steps are scored generations)."""

    def __init__(self, algorithm: NEAT, directory: str | Path, keep: int = 3):
        self.algorithm, self.store = algorithm, CheckpointStore(directory, keep)

    def steps(self) -> list[int]:
        """The steps on disk; ``ValueError`` for a folder that holds only the pickles of an
        older release (resuming it would silently start the run over)."""
        steps = self.store.steps()
        if not steps and any(self.store.directory.glob(PICKLES)):
            raise ValueError(f"{self.store.directory} holds NEAT checkpoints as pickles from "
                             "an older antjax, which could run code when read; they are not "
                             "read: start the run again in a new folder")
        return steps

    def save(self, step: int, state: NEATState, meta: dict) -> None:
        self.store.save(step, self.algorithm.encode(state), meta)

    def clean_temporaries(self) -> list[str]:
        return self.store.clean_temporaries()

    def meta(self, step: int) -> dict | None:
        return self.store.meta(step)

    def restore_latest(self, like=None, at_most: int | None = None
                       ) -> tuple[int, NEATState, dict]:
        """(step, state, meta) of the newest readable checkpoint (bad ones are skipped with a
        warning); ``ValueError`` when it is malformed, was written with other NEAT settings,
        or the folder holds only the pickles of an older release."""
        directory = self.store.directory
        self.steps()
        step, document, meta = self.store.restore_latest(Document, at_most)
        try:
            state = self.algorithm.decode(document)
            if state.generation != step:
                raise neat_data.Malformed(f"it holds generation {state.generation}")
            return step, state, meta
        except ValueError as err:
            raise ValueError(f"NEAT checkpoint {step} in {directory}: {err}") from None


def neat_evolve(params: WorldParams, folder: str | Path, generations: int, seed: int = 0,
                pop_size: int = 150, n_scenarios: int = 100, batch_size: int = 0,
                overrides: dict | None = None, checkpoint_every: int = 10,
                keep_checkpoints: int = 3, progress=None) -> NEATRun:
    """Evolve NEAT networks on ``params``'s world into ``folder`` without a run config.

    Generations ``0..generations`` are evaluated (0 = the initial population; like the GA,
    ``generations`` generations are bred), all individuals on the same ``n_scenarios``
    training scenarios. A folder with a checkpoint is resumed from its newest one (metrics
    lines past it are dropped), so an interrupted run continues exactly as the uninterrupted
    one. ``overrides``: neat-python settings (see
    :func:`antjax.controllers.neat.config_text`). ``progress``: a text stream for one line
    per generation, or None."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    algorithm = NEAT(NEATController(params.n_behaviours), params,
                     EvaluationConfig(scenarios=n_scenarios, batch_size=batch_size), pop_size,
                     seed, tuple((overrides or {}).items()))
    run = Run(folder, algorithm, seed=seed, checkpoint_every=checkpoint_every,
              keep_checkpoints=keep_checkpoints)
    state = run.resume(generations, progress)
    return NEATRun(population=state.population, generation=state.population.generation,
                   best_genome=state.best_genome, best_fitness=state.best_fitness,
                   capacity=state.capacity, config=state.population.config)
