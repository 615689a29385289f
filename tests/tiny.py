"""The tests' tiny run, shared: the smallest config that still exercises a whole run (a few
generations in seconds) — eight individuals, three scenarios of 40 steps, 20 units, a
checkpoint every two generations, four held-out scenarios."""

from __future__ import annotations

import json
from pathlib import Path

from antjax.config import RunConfig, load_run

TINY = ["ga.population=8", "evaluation.scenarios=3", "world.timesteps=40",
        "ga.checkpoint_every=2", "evaluation.held_out=4", "world.n_resources=20"]


def tiny(*extra: str) -> RunConfig:
    """The tiny run config with ``extra`` ``--set`` overrides on top."""
    return load_run(None, TINY + list(extra))


def metrics_lines(folder: str | Path) -> list[dict]:
    """A run folder's metrics.jsonl rows without the wall-clock ``seconds``."""
    rows = [json.loads(line) for line in (Path(folder) / "metrics.jsonl").read_text().splitlines()]
    return [{k: v for k, v in r.items() if k != "seconds"} for r in rows]
