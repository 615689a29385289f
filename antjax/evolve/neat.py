"""NEAT runs: neat-python breeds on the host, the shared evaluator scores, the one loop runs.

:class:`NEAT` is an :class:`antjax.evolve.algorithm.Algorithm` whose state lives on the host
(neat-python's population, species, innovation tracker and its own ``random`` state):

- ``ask`` packs the population (sorted by genome id) into padded fixed-shape arrays
  (:func:`antjax.controllers.neat.pack`, with a capacity that only grows) and pads the
  population to a multiple of ``evaluation.batch_size``;
- ``score`` is the GA's: one jitted :func:`antjax.evolve.evaluate.evaluate` call on the same
  common training scenarios, ``split(fold_in(key(seed), 1), S)``;
- ``tell`` gives every genome its fitness, writes the GA's per-generation record (plus
  ``species``, ``max_nodes``, ``max_conns``) and lets neat-python reproduce and speciate.

neat-python's global ``random`` is seeded from the run's seed and its state is kept by the
run (saved in checkpoints; the caller's ``random`` state is left untouched). The loop, metrics
log and checkpoint cadence are :class:`antjax.evolve.loop.Run`'s, as for the GA.

Checkpoints are ``checkpoints/gen-XXXXXX.pkl``: the pickled population ready to evaluate
generation ``XXXXXX`` (neat-python's count, so the state after scoring generation
``XXXXXX − 1``) with its species, innovation tracker, indexers, ``random`` state, best genome,
capacity and the NEAT settings; a run resumes from the newest readable one bit-for-bit, and
refuses to resume with other settings.
"""

from __future__ import annotations

import contextlib
import math
import pickle
import random
import warnings
from dataclasses import dataclass
from itertools import count
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import jax
import jax.numpy as jnp
import neat
import numpy as np

from antjax.config import AUTO, EvaluationConfig
from antjax.controllers.neat import (
    NEATController,
    PackedPopulation,
    capacity_for,
    make_config,
    pack,
    pad_population,
    round_up,
)
from antjax.evolve.algorithm import SCENARIO_STREAM, Algorithm, Calls, generation_metrics
from antjax.evolve.checkpoint import CheckpointError
from antjax.evolve.evaluate import scenario_keys
from antjax.evolve.loop import Run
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


def _peek(counter) -> int:
    """The next value of an ``itertools.count`` (the caller replaces the counter)."""
    return next(counter)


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
        return scenario_keys(jax.random.fold_in(key, SCENARIO_STREAM), self.evaluation.scenarios)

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
        with _neat_random(state.rng):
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
        return None

    def restore(self, data: dict) -> NEATState:
        """The state saved in a checkpoint's ``data``."""
        config = self._config()
        species_set = config.species_set_type(config.species_set_config,
                                              neat.reporting.ReporterSet())
        species_set.species = data["species"]
        species_set.genome_to_species = data["genome_to_species"]
        species_set.indexer = count(data["species_next"])
        pop = neat.Population(config, (data["population"], species_set, data["generation"]))
        tracker = data["innovation_tracker"]
        pop.reproduction.innovation_tracker = tracker
        config.genome_config.innovation_tracker = tracker
        pop.reproduction.genome_indexer = count(data["genome_next"])
        node_next = data["node_next"]
        config.genome_config.node_indexer = None if node_next is None else count(node_next)
        return NEATState(pop, {"state": data["random_state"]}, data["best_genome"],
                         data["best_fitness"], tuple(data["capacity"]),
                         self._scenarios(jax.random.key(self.seed)))


def _path(directory: Path, next_generation: int) -> Path:
    return directory / f"gen-{next_generation:06d}.pkl"


def _files(directory: str | Path) -> list[Path]:
    return sorted(Path(directory).glob("gen-*.pkl"))


def latest_checkpoint(folder: str | Path) -> Path | None:
    """The newest checkpoint file of a NEAT run folder, or None."""
    files = _files(Path(folder) / "checkpoints")
    return files[-1] if files else None


def load_checkpoint(path: str | Path) -> dict:
    """The raw checkpoint dict (``best_genome``, ``best_fitness``, ``generation``, …)."""
    with open(path, "rb") as fh:
        return pickle.load(fh)


class NEATCheckpoints:
    """The last ``keep`` checkpoints of a NEAT run in ``directory``, with the interface of
    :class:`antjax.evolve.checkpoint.CheckpointStore` (steps are scored generations)."""

    def __init__(self, algorithm: NEAT, directory: str | Path, keep: int = 3):
        self.algorithm, self.directory, self.keep = algorithm, Path(directory), keep

    def steps(self) -> list[int]:
        return [int(p.stem.removeprefix("gen-")) - 1 for p in _files(self.directory)]

    def save(self, step: int, state: NEATState, meta: dict) -> None:
        pop = state.population
        gc = pop.config.genome_config
        node_next = None
        if gc.node_indexer is not None:
            node_next = _peek(gc.node_indexer)
            gc.node_indexer = count(node_next)
        genome_next = _peek(pop.reproduction.genome_indexer)
        pop.reproduction.genome_indexer = count(genome_next)
        species_next = _peek(pop.species.indexer)
        pop.species.indexer = count(species_next)
        data = {"generation": pop.generation, "population": pop.population,
                "species": pop.species.species,
                "genome_to_species": pop.species.genome_to_species,
                "species_next": species_next, "genome_next": genome_next,
                "node_next": node_next, "innovation_tracker": pop.reproduction.innovation_tracker,
                "random_state": state.rng["state"], "best_genome": state.best_genome,
                "best_fitness": state.best_fitness, "capacity": state.capacity,
                "meta": self.algorithm.settings, "run": meta}
        self.directory.mkdir(parents=True, exist_ok=True)
        for old in _files(self.directory):  # a timeline abandoned by resuming earlier
            if int(old.stem.removeprefix("gen-")) >= pop.generation:
                old.unlink()
        path = _path(self.directory, pop.generation)
        tmp = path.with_suffix(".tmp")
        with open(tmp, "wb") as fh:
            pickle.dump(data, fh, protocol=pickle.HIGHEST_PROTOCOL)
        tmp.replace(path)
        for old in _files(self.directory)[:-self.keep]:
            old.unlink()

    def restore_latest(self, like=None) -> tuple[int, NEATState, dict]:
        """(step, state, meta) of the newest checkpoint that unpickles (bad ones are skipped
        with a warning); ``ValueError`` when it was written with other NEAT settings."""
        files = _files(self.directory)
        if not files:
            raise CheckpointError(f"no checkpoints found in {self.directory}")
        for path in reversed(files):
            try:
                data = load_checkpoint(path)
            except Exception as e:  # any failure at all means "not readable"
                warnings.warn(f"checkpoint {path} is unreadable ({type(e).__name__}); falling "
                              "back to an earlier one", stacklevel=2)
                continue
            if data["meta"] != self.algorithm.settings:
                raise ValueError(f"NEAT run in {self.directory.parent} was started with "
                                 f"{data['meta']}, not {self.algorithm.settings}; resuming "
                                 "with other settings is refused")
            state = self.algorithm.restore(data)
            return state.generation, state, data.get("run", {})
        raise CheckpointError(f"no readable checkpoint in {self.directory}")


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
