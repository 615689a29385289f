"""Shared machinery of the experiment scripts: run many seeds, resume, summarise with CIs."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from antjax.config import load_run
from antjax.evolve import run as runs
from antjax.evolve.plot import read_metrics


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial proportion (sensible at 0 and n)."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def enable_compilation_cache(folder: Path) -> None:
    """Keep compiled programs on disk under ``folder``: the runs of an experiment differ only
    in seeds, so every run after the first skips XLA compilation."""
    import jax

    jax.config.update("jax_compilation_cache_dir", str(folder / ".jax-cache"))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)


def run_or_resume(config: str | None, overrides: list[str], folder: Path,
                  generations: int, progress=sys.stderr) -> dict[str, np.ndarray]:
    """Evolve into ``folder`` (resuming it if it has a run) and return its metrics columns."""
    done = folder / runs.METRICS_FILE
    if (folder / runs.CONFIG_FILE).exists():
        rows = read_metrics(done) if done.exists() else {"generation": np.array([-1])}
        if int(rows["generation"].max()) < generations:
            runs.resume(folder, generations, progress=progress)
    else:
        runs.start(load_run(config, overrides), folder, generations, progress=progress)
    return read_metrics(done)


def write_json(path: Path, data: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")
