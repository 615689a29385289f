"""A run: the loop around the GA, its folder, checkpoints, resume, and progress.

A run folder holds::

    config.toml      the resolved config (every value, defaults included)
    metrics.jsonl    one JSON line per generation (0 = the initial population)
    checkpoints/     orbax checkpoints of the state (every ga.checkpoint_every generations,
                     at the end, and on SIGINT / SIGTERM)
    fitness.png      fitness curves and tissue size (``antjax plot``)

One generation is one compiled call (traced once for the whole run); a resumed run continues
from the newest readable checkpoint and is bit-for-bit the run that was never interrupted.

Every checkpoint's meta records ``tissue_arithmetic`` (``EXACT_TISSUE``). An ANT checkpoint
without it was written before SPEC §6.8: its genes are off the 1/128 grid, and continuing it
(or scoring its champion) with the exact tissue would silently change the run, so it is
refused (``check_tissue_arithmetic``). FC, PC and NEAT checkpoints are not affected.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import sys
import time
from pathlib import Path

import jax
import numpy as np
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P

from antjax.config import RunConfig, load_run, to_toml
from antjax.controllers.ant import ANTController
from antjax.controllers.cued import CuedController
from antjax.controllers.fixed import FCController
from antjax.evolve.checkpoint import (
    CheckpointError,
    CheckpointStore,
    GracefulExit,
    check_directory,
)
from antjax.evolve.es import ES
from antjax.evolve.ga import GA
from antjax.world.state import WorldParams

CONFIG_FILE, METRICS_FILE, CHECKPOINTS = "config.toml", "metrics.jsonl", "checkpoints"
EXACT_TISSUE = "SPEC 6.8"  # meta["tissue_arithmetic"] of checkpoints with genes on the grid


def make_controller(run: RunConfig):
    """The controller named by ``run.controller`` for this world's behaviours (NEAT breeds
    with its own loop, see ``evolve_neat``), wrapped in a ``CuedController`` when the cue
    layout co-evolves (``cues.evolve``)."""
    k = run.world.n_behaviours
    if run.controller == "neat":
        raise ValueError("controller = \"neat\" breeds with neat-python, not this GA")
    if run.controller in ("fc", "pc"):
        controller = FCController(run.fixed, k, partial=run.controller == "pc")
    else:
        controller = ANTController(run.tissue, k, evolve_order=run.world.behaviours == "primitives")
    if run.cues.evolve:
        return CuedController.for_world(controller, run.cues, run.world)
    return controller


def make_ga(run: RunConfig) -> GA | ES:
    """The run's search algorithm (``algorithm = "ga" | "es"``) for its controller and world."""
    args = (make_controller(run), WorldParams.from_config(run.world), run.ga, run.evaluation)
    if run.algorithm == "es":
        return ES(*args, run.es)
    return GA(*args)


def config_hash(run: RunConfig) -> str:
    """Hash of everything that shapes the run except its length (``ga.generations``) and the
    engine that scores it (``evaluation.engine``: every engine gives the same run)."""
    d = run.to_dict()
    d["ga"] = {k: v for k, v in d["ga"].items() if k != "generations"}
    d["evaluation"] = {k: v for k, v in d["evaluation"].items() if k != "engine"}
    return hashlib.sha256(to_toml(d).encode()).hexdigest()[:16]


def shard_population(state):
    """Shard the population axis over all devices (replicated when P does not divide)."""
    devices = jax.devices()
    p = state.fitness.shape[0]
    if len(devices) == 1 or p % len(devices):
        return state
    by_pop = NamedSharding(Mesh(np.array(devices), ("pop",)), P("pop"))
    return dataclasses.replace(state, population=jax.device_put(state.population, by_pop),
                               fitness=jax.device_put(state.fitness, by_pop))


def truncate_metrics(path: Path, generation: int) -> None:
    """Drop the lines of a metrics.jsonl past ``generation`` (written after the checkpoint a
    run resumes from), so a resumed run's log equals the uninterrupted run's."""
    if not path.exists():
        return
    keep = [line for line in path.read_text().splitlines()
            if line and json.loads(line)["generation"] <= generation]
    path.write_text("".join(line + "\n" for line in keep))


def _scalars(metrics: dict) -> dict:
    return {k: np.asarray(v).item() for k, v in metrics.items()}


class Run:
    """An open run folder: its config, GA, checkpoints and metrics log."""

    def __init__(self, folder: Path, run: RunConfig):
        self.folder, self.config = Path(folder), run
        self.ga = make_ga(run)
        self.store = CheckpointStore(self.folder / CHECKPOINTS, keep=run.ga.keep_checkpoints)
        self._step = jax.jit(self.ga.step)

    @property
    def metrics_path(self) -> Path:
        return self.folder / METRICS_FILE

    def like(self):
        """Abstract algorithm state (shapes, dtypes) to restore checkpoints against."""
        state, _ = jax.eval_shape(self.ga.init, jax.random.key(0))
        return state

    def save(self, state) -> None:
        gen = int(state.generation)
        self.store.save(gen, state, {"generation": gen, "config_hash": config_hash(self.config),
                                     "saved_at": time.time(), "tissue_arithmetic": EXACT_TISSUE})

    def log(self, metrics: dict, seconds: float) -> None:
        with open(self.metrics_path, "a") as fh:
            fh.write(json.dumps(_scalars(metrics) | {"seconds": seconds}) + "\n")

    def evolve(self, state, generations: int, progress=sys.stderr):
        """Run until ``state.generation == generations``; checkpoint every k and at the end.
        SIGINT / SIGTERM: finish the current generation, save, return."""
        every = self.config.ga.checkpoint_every
        start, t_start = int(state.generation), time.perf_counter()
        state = shard_population(state)
        with GracefulExit() as stop:
            while int(state.generation) < generations:
                t0 = time.perf_counter()
                state, metrics = self._step(state)
                jax.block_until_ready(state)
                seconds = time.perf_counter() - t0
                self.log(metrics, seconds)
                gen = int(state.generation)
                if progress is not None:
                    done = gen - start
                    eta = (time.perf_counter() - t_start) / done * (generations - gen)
                    print(f"gen {gen:4d}/{generations}  best {float(metrics['best_fitness']):.3f}"
                          f"  mean {float(metrics['mean_fitness']):.3f}"
                          f"  neurons {float(metrics['mean_neurons']):5.1f}"
                          f"  {seconds:5.2f} s/gen  ETA {eta:6.0f} s", file=progress, flush=True)
                if gen % every == 0 or gen == generations or stop.requested:
                    self.save(state)
                if stop.requested:
                    print(f"stopped by signal at generation {gen}; checkpoint saved, resume with "
                          f"`antjax evolve --resume {self.folder}`", file=progress)
                    break
        return state


def _with_generations(run: RunConfig, generations: int | None) -> RunConfig:
    """``run`` with ``ga.generations`` set (unchanged for None)."""
    if generations is None:
        return run
    return dataclasses.replace(run, ga=dataclasses.replace(run.ga, generations=generations))


def start(run: RunConfig, folder: str | Path, generations: int | None = None,
          progress=sys.stderr):
    """A new run in ``folder`` (must be empty or absent) for ``generations`` (default
    ``ga.generations``) generations."""
    folder = Path(folder)
    check_directory(folder)
    if folder.exists() and any(folder.iterdir()):
        raise ValueError(f"run folder {folder} is not empty: resume it with --resume, or "
                         "choose another --out")
    folder.mkdir(parents=True, exist_ok=True)
    run = _with_generations(run, generations)
    (folder / CONFIG_FILE).write_text(to_toml(run.to_dict()))
    if run.controller == "neat":
        return evolve_neat(run, folder, progress)
    return _from_scratch(Run(folder, run), progress)


def _from_scratch(r: Run, progress):
    """Score the initial population, checkpoint it as generation 0, then evolve."""
    if r.metrics_path.exists():
        r.metrics_path.unlink()
    t0 = time.perf_counter()
    state, metrics = jax.jit(r.ga.init)(jax.random.key(r.config.seed))
    jax.block_until_ready(state)
    r.log(metrics, time.perf_counter() - t0)
    r.save(state)
    return r.evolve(state, r.config.ga.generations, progress)


def read_config(folder: str | Path, overrides: list[str] = (), force: bool = False):
    """A run folder's config; ``overrides`` may change it only with ``force``."""
    path = Path(folder) / CONFIG_FILE
    if not path.exists():
        raise ValueError(f"{folder} is not a run folder: {CONFIG_FILE} is missing")
    saved = load_run(path)
    run = load_run(path, list(overrides))
    if config_hash(run) != config_hash(saved) and not force:
        raise ValueError(f"the overrides change the config of the run in {folder}; "
                         "resuming with a different config is refused (use --force)")
    return run


def open_run(folder: str | Path, overrides: list[str] = (), force: bool = False) -> Run:
    """An existing GA / ES run folder."""
    return Run(Path(folder), read_config(folder, overrides, force))


def evolve_neat(run: RunConfig, folder: Path, progress=sys.stderr):
    """NEAT runs breed with neat-python (its own loop, pickled checkpoints, same metrics)."""
    from antjax.controllers.neat import neat_evolve

    return neat_evolve(WorldParams.from_config(run.world), folder, run.ga.generations,
                       run.seed, pop_size=run.ga.population, n_scenarios=run.evaluation.scenarios,
                       batch_size=run.evaluation.batch_size,
                       checkpoint_every=run.ga.checkpoint_every,
                       keep_checkpoints=run.ga.keep_checkpoints, progress=progress)


def check_tissue_arithmetic(run: RunConfig, meta: dict, folder: Path) -> None:
    """Refuse an ANT checkpoint written before SPEC §6.8 (no ``tissue_arithmetic`` mark)."""
    if run.controller == "ant" and meta.get("tissue_arithmetic") != EXACT_TISSUE:
        raise ValueError(f"checkpoint of {folder} predates SPEC §6.8 exact tissue arithmetic "
                         "(genes off the 1/128 grid); start a new run")


def load_latest(r: Run):
    """The newest readable checkpoint's state (a clear error when there is none, or when it
    predates SPEC §6.8 for the ANT)."""
    try:
        _, state, meta = r.store.restore_latest(r.like())
    except CheckpointError as err:
        raise ValueError(str(err)) from None
    check_tissue_arithmetic(r.config, meta, r.folder)
    if meta.get("config_hash") != config_hash(r.config):
        print(f"warning: checkpoint of {r.folder} was written with another config", file=sys.stderr)
    return state


def resume(folder: str | Path, generations: int | None = None, overrides: list[str] = (),
           force: bool = False, progress=sys.stderr):
    """Continue a run from its newest readable checkpoint until it has ``generations``
    (default: its configured total)."""
    run = read_config(folder, overrides, force)
    if generations is not None and generations != run.ga.generations:
        run = _with_generations(run, generations)
        (Path(folder) / CONFIG_FILE).write_text(to_toml(run.to_dict()))
    if run.controller == "neat":
        return evolve_neat(run, Path(folder), progress)
    r = Run(Path(folder), run)
    if not r.store.steps():  # stopped before its first checkpoint: nothing to lose
        if progress is not None:
            print(f"{folder} has no checkpoint yet: starting it from generation 0",
                  file=progress)
        return _from_scratch(r, progress)
    state = load_latest(r)
    truncate_metrics(r.metrics_path, int(state.generation))
    return r.evolve(state, run.ga.generations, progress)
