"""Runs by config: start a run folder, open it, resume it (GA, ES and NEAT alike).

The folder's format is :mod:`antjax.evolve.folder`; the loop that fills it is
:class:`antjax.evolve.loop.Run`; the config's names resolve through
:mod:`antjax.evolve.registry`.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

from antjax.config import RunConfig
from antjax.evolve.checkpoint import check_directory
from antjax.evolve.folder import (
    CHECKPOINTS,
    CONFIG_FILE,
    EXACT_TISSUE,
    METRICS_FILE,
    config_hash,
    read_config,
    write_config,
)
from antjax.evolve.loop import Run
from antjax.evolve.registry import make_algorithm

# Names whose home is antjax.evolve.folder, still importable from here for existing callers.
__all__ = ["CHECKPOINTS", "CONFIG_FILE", "EXACT_TISSUE", "METRICS_FILE", "Run", "config_hash",
           "load_latest",
           "make_run", "open_run", "read_config", "resume", "start"]


def make_run(folder: str | Path, run: RunConfig) -> Run:
    """The loop of ``run`` in ``folder`` (nothing is read or written yet)."""
    return Run(folder, make_algorithm(run), seed=run.seed,
               checkpoint_every=run.ga.checkpoint_every,
               keep_checkpoints=run.ga.keep_checkpoints, config=run)


def _with_generations(run: RunConfig, generations: int | None) -> RunConfig:
    """``run`` with ``ga.generations`` set (unchanged for None)."""
    if generations is None:
        return run
    return dataclasses.replace(run, ga=dataclasses.replace(run.ga, generations=generations))


def start(run: RunConfig, folder: str | Path, generations: int | None = None,
          progress=sys.stderr):
    """A new run in ``folder`` (must be empty or absent) for ``generations`` (default
    ``ga.generations``) generations; returns its final state."""
    folder = Path(folder)
    check_directory(folder)
    if folder.exists() and any(folder.iterdir()):
        raise ValueError(f"run folder {folder} is not empty: resume it with --resume, or "
                         "choose another --out")
    folder.mkdir(parents=True, exist_ok=True)
    run = _with_generations(run, generations)
    write_config(folder, run)
    return make_run(folder, run).start(run.ga.generations, progress)


def open_run(folder: str | Path, overrides: list[str] = (), force: bool = False) -> Run:
    """An existing run folder (its config, with ``overrides`` only if ``force``)."""
    return make_run(folder, read_config(folder, overrides, force))


def load_latest(r: Run):
    """The newest readable checkpoint's state (a clear error when there is none)."""
    return r.load_latest()


def resume(folder: str | Path, generations: int | None = None, overrides: list[str] = (),
           force: bool = False, progress=sys.stderr):
    """Continue a run from its newest readable checkpoint until it has ``generations``
    (default: its configured total); returns its final state."""
    run = read_config(folder, overrides, force)
    if generations is not None and generations != run.ga.generations:
        run = _with_generations(run, generations)
        write_config(folder, run)
    return make_run(folder, run).resume(run.ga.generations, progress)
