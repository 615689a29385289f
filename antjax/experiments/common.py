"""Shared machinery of the experiment scripts: run many seeds, resume, summarise with CIs."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from antjax.config import load_run
from antjax.engine.placement import ClusterFailure
from antjax.evolve import champion as champions
from antjax.evolve import folder as run_folder
from antjax.evolve import run as runs
from antjax.evolve.folder import Busy, locked

__all__ = ["Busy", "Interrupted", "locked", "run_or_resume", "script_exit_code", "write_json"]


class Interrupted(Exception):
    """A run stopped early on SIGINT / SIGTERM (its checkpoint is saved): the experiment
    stops too, and rerunning the same command resumes it."""


def run_or_resume(config: str | None, overrides: list[str], folder: Path,
                  generations: int, progress=sys.stderr,
                  wait: bool = True) -> dict[str, np.ndarray]:
    """Evolve into ``folder`` (resuming it if it has a run, skipping it when it has all
    ``generations``), export its champion (``champion.npz``, so the folder keeps its
    champion without its checkpoints) and return its metrics columns. ``wait`` False: raise
    :class:`Busy` when another process is evolving it. A run stopped by a signal raises
    :class:`Interrupted`, so a study does not go on to its next run."""
    wanted = load_run(config, overrides)
    with locked(folder, wait):
        if run_folder.is_run(folder):
            if (run_folder.config_hash(run_folder.read_config(folder))
                    != run_folder.config_hash(wanted)):
                raise ValueError(f"{folder} holds a run with another config than this "
                                 "experiment asks for; use another --out")
            have = run_folder.last_generation(folder)
            if have > generations:  # its champion is not the one this experiment asks for
                raise ValueError(f"{folder} holds a run of {have} generations, more than the "
                                 f"{generations} this experiment asks for; use another --out")
            if have < generations:
                runs.resume(folder, generations, progress=progress)
        else:
            runs.start(wanted, folder, generations, progress=progress)
        metrics = run_folder.read_metrics(folder)
        last = int(metrics["generation"].max())
        if last < generations:
            raise Interrupted(f"{folder} stopped at generation {last}")
        if champions.exported_generation(folder) != last:
            champions.export_champion(folder)
    return metrics


def write_json(path: Path, data: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")


def script_exit_code(job) -> int:
    """Run an experiment script's ``job()``; its exit code, with one-line messages for bad
    input (2), a cluster's failure (69) and an interrupted run (130; the same command
    resumes it)."""
    try:
        job()
    except Interrupted as err:
        print(f"interrupted: {err}; run the same command again to resume", file=sys.stderr)
        return 130
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except ClusterFailure as err:  # a worker's own failure: the finished runs are kept
        print(f"error: {err}; run the same command again to go on", file=sys.stderr)
        return 69
    return 0
