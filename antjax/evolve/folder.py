"""The run folder's format: its file names, the metrics log, cached evaluations and the lock.

A run folder holds::

    config.toml       the resolved config (every value, defaults included)
    metrics.jsonl     one JSON line per generation (0 = the initial population)
    checkpoints/      the algorithm's checkpoints (orbax steps: arrays for GA / ES, JSON for NEAT)
                      every ga.checkpoint_every generations, at the end, and on SIGINT / SIGTERM
    evaluations.json  champion evaluations on held-out scenarios (experiments), by settings
    fitness.png       fitness curves and tissue size (``antjax plot``)

and beside it ``<folder>.lock``, which experiment processes hold while they evolve it. Every
other module reads and writes these through this one (no matplotlib here: reading the metrics
of a study must not import a plotting library).
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
from pathlib import Path

import numpy as np

from antjax.config import RunConfig, load_run, to_toml

CONFIG_FILE, METRICS_FILE, CHECKPOINTS = "config.toml", "metrics.jsonl", "checkpoints"
# meta["tissue_arithmetic"] of every checkpoint written since SPEC §6.8 (genes on the grid)
EXACT_TISSUE = "SPEC 6.8"
EVALUATIONS_FILE, PLOT_FILE = "evaluations.json", "fitness.png"


class Busy(Exception):
    """Another process holds the run folder's lock."""


NOT_IDENTITY = {"ga": ("generations",), "evaluation": ("engine", "batch_size")}


def config_hash(run: RunConfig) -> str:
    """Hash of the config values that shape the run and differ from their defaults.

    Left out: the run's length (``ga.generations``), how it is scored (``evaluation.engine``,
    ``evaluation.batch_size``: every engine and chunking gives the same bits), and every value
    equal to its default, so a release that adds a config field with a default keeps the
    hashes, and the checkpoints, of existing run folders valid.
    """
    ours, default = run.to_dict(), RunConfig().to_dict()
    d = {}
    for name, value in ours.items():
        if isinstance(value, dict):
            skip = NOT_IDENTITY.get(name, ())
            value = {k: v for k, v in value.items()
                     if k not in skip and v != default[name].get(k)}
            if value:
                d[name] = value
        elif value != default[name]:
            d[name] = value
    return hashlib.sha256(to_toml(d).encode()).hexdigest()[:16]


def write_config(folder: str | Path, run: RunConfig) -> None:
    """Write ``run`` as the folder's ``config.toml``."""
    (Path(folder) / CONFIG_FILE).write_text(to_toml(run.to_dict()))


def is_run(folder: str | Path) -> bool:
    """Whether ``folder`` holds a run (its ``config.toml``)."""
    return (Path(folder) / CONFIG_FILE).exists()


def read_config(folder: str | Path, overrides: list[str] = (), force: bool = False) -> RunConfig:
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


# ---------------------------------------------------------------------------- metrics log

def _metrics_path(path: str | Path) -> Path:
    """``path`` itself, or its ``metrics.jsonl`` when it is a folder."""
    path = Path(path)
    return path / METRICS_FILE if path.is_dir() else path


def append_metrics(path: str | Path, metrics: dict, seconds: float) -> None:
    """Append one generation's record (scalars) and its wall time as a line of
    ``metrics.jsonl`` (``path``: the file or its run folder)."""
    line = {k: np.asarray(v).item() for k, v in metrics.items()} | {"seconds": seconds}
    with open(_metrics_path(path), "a") as fh:
        fh.write(json.dumps(line) + "\n")


def _rows(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line]


def read_metrics(path: str | Path) -> dict[str, np.ndarray]:
    """Columns of a metrics.jsonl file (or of its run folder's) as arrays, one entry per
    generation."""
    path = _metrics_path(path)
    rows = _rows(path)
    if not rows:
        raise ValueError(f"{path} holds no generations yet")
    return {k: np.array([r[k] for r in rows]) for k in rows[0]}


def last_generation(path: str | Path) -> int:
    """The last generation logged in a metrics.jsonl (or its run folder's); −1 for none."""
    path = _metrics_path(path)
    if not path.exists():
        return -1
    return max((r["generation"] for r in _rows(path)), default=-1)


def truncate_metrics(path: str | Path, generation: int) -> None:
    """Drop the lines of a metrics.jsonl past ``generation`` (written after the checkpoint a
    run resumes from), so a resumed run's log equals the uninterrupted run's."""
    path = _metrics_path(path)
    if not path.exists():
        return
    keep = [line for line in path.read_text().splitlines()
            if line and json.loads(line)["generation"] <= generation]
    path.write_text("".join(line + "\n" for line in keep))


def clear_metrics(path: str | Path) -> None:
    """Remove a metrics.jsonl (a run that starts from generation 0)."""
    _metrics_path(path).unlink(missing_ok=True)


def progress_line(metrics: dict, generations: int, seconds: float, eta: float) -> str:
    """The one-line report of a generation (``species`` shown where the algorithm has them)."""
    species = f"  species {int(metrics['species'])}" if "species" in metrics else ""
    return (f"gen {int(metrics['generation']):4d}/{generations}"
            f"  best {float(metrics['best_fitness']):.3f}"
            f"  mean {float(metrics['mean_fitness']):.3f}"
            f"  neurons {float(metrics['mean_neurons']):5.1f}{species}"
            f"  {seconds:5.2f} s/gen  ETA {eta:6.0f} s")


# ---------------------------------------------------------------------- cached evaluations

def cached_evaluation(folder: str | Path, key: dict, evaluate) -> dict:
    """``evaluate()``'s result, cached in the folder's ``evaluations.json`` under ``key`` (the
    evaluation settings, JSON-serialisable)."""
    path = Path(folder) / EVALUATIONS_FILE
    name = json.dumps(key)
    cache = json.loads(path.read_text()) if path.exists() else {}
    if name not in cache:
        cache[name] = evaluate()
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(cache, indent=1) + "\n")
        tmp.replace(path)  # atomic: an interrupted study never leaves a torn cache
    return cache[name]


# -------------------------------------------------------------------------------- lock

@contextlib.contextmanager
def locked(folder: str | Path, wait: bool = True):
    """Hold an exclusive lock on ``folder`` (a sibling ``.lock`` file, released when the
    process dies), so two experiment processes that share a run never evolve it at once.
    ``wait`` False: raise :class:`Busy` at once instead of waiting for the other process."""
    folder = Path(folder)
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
