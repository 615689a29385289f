"""Runs by config: start a run folder, open it, resume it (GA, ES and NEAT alike).

The folder's format is :mod:`antjax.evolve.folder`; the loop that fills it is
:class:`antjax.evolve.loop.Run`; the config's names resolve through
:mod:`antjax.evolve.registry`.

Validate everything first, write last: :func:`start` and :func:`resume` check the config, the
folder, the memory the run needs, the lock and (resume) the checkpoint before they write
anything, so a refused command leaves no file and no change behind. A new run that fails or
is stopped before its generation-0 checkpoint is removed again.
"""

from __future__ import annotations

import contextlib
import dataclasses
import shutil
import sys
from pathlib import Path

import jax

from antjax.config import RunConfig
from antjax.engine import memory
from antjax.evolve import code_record, processes
from antjax.evolve.checkpoint import check_directory
from antjax.evolve.folder import (
    CHECKPOINTS,
    CONFIG_FILE,
    EXACT_TISSUE,
    METRICS_FILE,
    config_hash,
    locked,
    read_config,
    write_config,
)
from antjax.evolve.loop import Run
from antjax.evolve.registry import make_algorithm

# Names whose home is antjax.evolve.folder, still importable from here for existing callers.
__all__ = ["CHECKPOINTS", "CONFIG_FILE", "EXACT_TISSUE", "METRICS_FILE", "Run", "config_hash",
           "load_latest",
           "make_run", "open_run", "read_config", "resume", "start"]


def _run_of(folder: str | Path, run: RunConfig, algorithm) -> Run:
    return Run(folder, algorithm, seed=run.seed, checkpoint_every=run.ga.checkpoint_every,
               keep_checkpoints=run.ga.keep_checkpoints, config=run)


def make_run(folder: str | Path, run: RunConfig) -> Run:
    """The loop of ``run`` in ``folder`` (nothing is read or written yet)."""
    return _run_of(folder, run, make_algorithm(run))


def _with_generations(run: RunConfig, generations: int | None) -> RunConfig:
    """``run`` with ``ga.generations`` set (unchanged for None)."""
    if generations is None:
        return run
    return dataclasses.replace(run, ga=dataclasses.replace(run.ga, generations=generations))


def _checked_algorithm(run: RunConfig):
    """The run's algorithm, once the memory it needs (training, and the evaluation of its
    champion on ``evaluation.held_out`` scenarios) is known to fit."""
    algorithm = make_algorithm(run)
    engine = algorithm.scoring.engine
    memory.check_run(run, algorithm.controller, engine)
    memory.check_evaluation(run, run.evaluation.held_out, engine, "evaluation.held_out")
    return algorithm


def _check_new_folder(folder: Path) -> None:
    check_directory(folder)
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"run folder {folder} is a file, not a folder: choose another --out")
    if folder.exists() and any(folder.iterdir()):
        raise ValueError(f"run folder {folder} is not empty: resume it with --resume, or "
                         "choose another --out")


def start(run: RunConfig, folder: str | Path, generations: int | None = None,
          progress=sys.stderr, on_stop=None):
    """A new run in ``folder`` (must be empty or absent) for ``generations`` (default
    ``ga.generations``) generations; returns its final state. ``on_stop(signum)``: called
    after a SIGINT / SIGTERM stopped and saved the run."""
    folder = Path(folder)
    run = _with_generations(run, generations)
    if not processes.is_writer():  # process 0 checks, locks and writes the folder
        return _run_of(folder, run, _checked_algorithm(run)).start(run.ga.generations,
                                                                     None, on_stop)
    _check_new_folder(folder)
    algorithm = _checked_algorithm(run)
    with locked(folder, wait=False) as lock:
        _check_new_folder(folder)  # again, under the lock: another start may have won
        created = not folder.exists()
        folder.mkdir(parents=True, exist_ok=True)
        r = None
        try:
            write_config(folder, run)
            code_record.start(folder)
            r = _run_of(folder, run, algorithm)
            return r.start(run.ga.generations, progress, on_stop)
        except BaseException:
            if r is None or not r.store.steps():  # nothing saved: leave no half-made folder
                _remove_new_run(folder, created)
                if created:
                    lock.discard()
            raise


def _remove_new_run(folder: Path, created: bool) -> None:
    """Undo a new run that failed before its first checkpoint."""
    if created:
        shutil.rmtree(folder, ignore_errors=True)
        return
    for name in (CONFIG_FILE, METRICS_FILE, code_record.CODE_FILE):
        (folder / name).unlink(missing_ok=True)
    shutil.rmtree(folder / CHECKPOINTS, ignore_errors=True)


def open_run(folder: str | Path, overrides: list[str] = (), force: bool = False) -> Run:
    """An existing run folder (its config, with ``overrides`` only if ``force``)."""
    return make_run(folder, read_config(folder, overrides, force))


def load_latest(r: Run):
    """The newest readable checkpoint's state (a clear error when there is none)."""
    return r.load_latest()


def _check_same_state(saved, forced) -> None:
    """Refuse forced overrides that change the structure, shapes or dtypes of the state a
    checkpoint holds (e.g. ``ga.population``): no checkpoint of the run could be restored."""
    def spec(algorithm):
        like = algorithm.like()
        leaves, tree = jax.tree_util.tree_flatten(like)
        return tree, [(x.shape, x.dtype) for x in leaves]

    if spec(saved) != spec(forced):
        raise ValueError("the --force overrides change the shape of the state a checkpoint "
                         "holds (e.g. ga.population, the lattice or the controller): the run "
                         "cannot be resumed with them; start a new run")


def resume(folder: str | Path, generations: int | None = None, overrides: list[str] = (),
           force: bool = False, progress=sys.stderr, on_stop=None):
    """Continue a run from its newest readable checkpoint until it has ``generations``
    (default: its configured total); returns its final state. ``config.toml`` is rewritten
    (new total, forced overrides) only once the checkpoint has been restored; a total below
    the generations already done is refused. Code other than the one that made the run's
    last generations is refused unless ``force`` (:mod:`antjax.evolve.code_record`, which
    then records from which generation this code runs)."""
    saved = read_config(folder)
    run = _with_generations(read_config(folder, overrides, force), generations)
    algorithm = _checked_algorithm(run)
    code_record.check_resume(folder, force)
    if run != _with_generations(saved, run.ga.generations):  # forced overrides
        _check_same_state(make_algorithm(saved), algorithm)
    writer = processes.is_writer()  # the other processes of a run only read the folder
    with locked(folder, wait=False) if writer else contextlib.nullcontext():
        r = _run_of(folder, run, algorithm)
        if writer:
            r.store.clean_temporaries()  # steps a killed writer left unfinished
        state = r.restore()
        done = -1 if state is None else int(state.generation)
        if run.ga.generations < done:
            raise ValueError(f"--generations {run.ga.generations} is below the {done} "
                             f"generations {folder} has done: give at least {done}")
        if run != saved and writer:
            write_config(folder, run)
        if writer and run.ga.generations > done:
            code_record.continue_from(folder, done + 1)
        return r.continue_from(state, run.ga.generations, progress, on_stop)
