"""Shared machinery of the experiment scripts: run many seeds, resume, summarise with CIs."""

from __future__ import annotations

import contextlib
import fcntl
import json
import sys
from pathlib import Path

import numpy as np

from antjax.config import load_run
from antjax.evolve import run as runs
from antjax.evolve.plot import read_metrics


def enable_compilation_cache(folder: Path) -> None:
    """Keep compiled programs on disk under ``folder``: the runs of an experiment differ only
    in seeds, so every run after the first skips XLA compilation."""
    import jax

    jax.config.update("jax_compilation_cache_dir", str(folder / ".jax-cache"))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)


class Busy(Exception):
    """Another process holds the run folder's lock."""


class Interrupted(Exception):
    """A run stopped early on SIGINT / SIGTERM (its checkpoint is saved): the experiment
    stops too, and rerunning the same command resumes it."""


@contextlib.contextmanager
def locked(folder: Path, wait: bool = True):
    """Hold an exclusive lock on ``folder`` (a sibling ``.lock`` file, released when the
    process dies), so two experiment processes that share a run never evolve it at once.
    ``wait`` False: raise :class:`Busy` at once instead of waiting for the other process."""
    folder.parent.mkdir(parents=True, exist_ok=True)
    with open(folder.with_name(folder.name + ".lock"), "w") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            raise Busy(str(folder)) from None
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def run_or_resume(config: str | None, overrides: list[str], folder: Path,
                  generations: int, progress=sys.stderr,
                  wait: bool = True) -> dict[str, np.ndarray]:
    """Evolve into ``folder`` (resuming it if it has a run, skipping it when it has all
    ``generations``) and return its metrics columns. ``wait`` False: raise :class:`Busy`
    when another process is evolving it. A run stopped by a signal raises
    :class:`Interrupted`, so a study does not go on to its next run."""
    done = folder / runs.METRICS_FILE
    wanted = load_run(config, overrides)
    with locked(folder, wait):
        if (folder / runs.CONFIG_FILE).exists():
            if runs.config_hash(runs.read_config(folder)) != runs.config_hash(wanted):
                raise ValueError(f"{folder} holds a run with another config than this "
                                 "experiment asks for; use another --out")
            rows = read_metrics(done) if done.exists() else {"generation": np.array([-1])}
            if int(rows["generation"].max()) < generations:
                runs.resume(folder, generations, progress=progress)
        else:
            runs.start(wanted, folder, generations, progress=progress)
    metrics = read_metrics(done)
    if int(metrics["generation"].max()) < generations:
        raise Interrupted(f"{folder} stopped at generation {int(metrics['generation'].max())}")
    return metrics


def write_json(path: Path, data: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")


def script_exit_code(job) -> int:
    """Run an experiment script's ``job()``; its exit code, with one-line messages for bad
    input (2) and for an interrupted run (130; the same command resumes it)."""
    try:
        job()
    except Interrupted as err:
        print(f"interrupted: {err}; run the same command again to resume", file=sys.stderr)
        return 130
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0
