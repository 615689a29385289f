"""Tune the designer's two probabilities (``antjax.world.scripted.designer_policy``) on
TRAINING scenarios only, and write the grid to a JSON file.

    python scripts/tune_designer.py [--out docs/figures/designer_tuning.json]

Each candidate (``toward_eighths``, ``walk_turn_eighths``) is scored, on the JAX engine, by its
mean fitness over the training scenarios of seeds 0..4 (``evaluation.scenarios`` of
configs/paper.toml, the scenarios evolution trains on, never the held-out ones) with 1 and 4
robots; the score is the mean of the two counts (the counts of the designer's floor). The
candidate with the highest score is the default in scripted.py, which the native kernel reads (once:
docs/decisions.md, "the designer").
"""

from __future__ import annotations

import argparse
import itertools
import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from antjax.config import load_run
from antjax.world.scenarios import training_keys
from antjax.world.scripted import designer_policy
from antjax.world.sim import rollout
from antjax.world.state import WorldParams

SEEDS, COUNTS = range(5), (1, 4)
TOWARD, WALK_TURN = (0, 2, 4), (1, 2, 3)
SCENARIOS = 20  # per seed: 100 training episodes per count and candidate


def training_fitness(n_robots: int, grid: list[tuple[int, int]]) -> list[float]:
    """Mean training-scenario fitness of each candidate with ``n_robots`` robots."""
    run = load_run("configs/paper.toml", [f"world.n_robots={n_robots}"])
    params = WorldParams.from_config(run.world)
    keys = jnp.concatenate([training_keys(jax.random.key(s), run.evaluation.scenarios)[:SCENARIOS]
                            for s in SEEDS])

    @jax.jit
    def score(toward, walk_turn):
        policy = designer_policy(run.world.n_behaviours, toward, walk_turn)
        return jax.vmap(lambda k: rollout(params, policy, k)[1]["fitness"])(keys).mean()

    return [float(score(jnp.int32(a), jnp.int32(b))) for a, b in grid]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/figures/designer_tuning.json")
    args = ap.parse_args()
    grid = list(itertools.product(TOWARD, WALK_TURN))
    by_count = {str(n): training_fitness(n, grid) for n in COUNTS}
    scores = np.mean([by_count[str(n)] for n in COUNTS], axis=0)
    rows = [{"toward_eighths": a, "walk_turn_eighths": b,
             **{f"fitness_{n}": by_count[str(n)][i] for n in COUNTS}, "score": float(scores[i])}
            for i, (a, b) in enumerate(grid)]
    best = rows[int(np.argmax(scores))]
    out = {"scenarios": "training", "seeds": list(SEEDS), "per_seed": SCENARIOS,
           "counts": list(COUNTS), "grid": rows, "best": best}
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(best))


if __name__ == "__main__":
    main()
