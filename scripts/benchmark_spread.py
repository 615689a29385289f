"""Benchmark one run's scoring in this process against scoring it in chunks on a local Dask
cluster (``antjax.engine.placement``, ``antjax evolve --workers N``), per population size.

For each P, a generation of ``configs/paper.toml`` at that population is asked once and its
``score`` (development and packing here; the native kernels here or on the workers) timed
``--repeats`` times each way after one untimed warm-up (the workers load numba's cache then);
the fastest of each is kept. In this process the kernels use every core (numba's threads); on
the cluster each of the ``--workers`` processes uses one. Both must give the same fitness,
bit for bit. The overhead is the cluster's time minus this process's: what chunking,
shipping the packed arrays and Dask's scheduling cost on one machine, where the cluster has
no more cores than this process. JSON on stdout and, with ``--out``, a file.

    python scripts/benchmark_spread.py --out docs/benchmarks/spread.json
    python scripts/benchmark_spread.py --populations 100 1000 --scenarios 20
"""

from __future__ import annotations

import argparse
import time

import jax
import numpy as np

from antjax.benchmarking import emit, machine
from antjax.config import load_run
from antjax.engine import placement
from antjax.evolve.registry import make_algorithm
from antjax.experiments import cluster


def fastest(score, population, scenarios, repeats: int) -> tuple[float, np.ndarray]:
    """(the fastest of ``repeats`` timed scores after one warm-up, their fitness)."""
    fitness = np.asarray(jax.block_until_ready(score(population, scenarios))["fitness"])
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(score(population, scenarios))
        times.append(time.perf_counter() - t0)
    return min(times), fitness


def row(config: str, p: int, scenarios: int | None, client, repeats: int) -> dict:
    """One population size: scoring seconds here and on the cluster, their equality."""
    overrides = [f"ga.population={p}", 'evaluation.engine="native"']
    if scenarios is not None:
        overrides.append(f"evaluation.scenarios={scenarios}")
    run = load_run(config, overrides)
    calls = make_algorithm(run).compiled()
    population, pending = calls.ask_init(jax.random.key(run.seed))
    here, fit_here = fastest(calls.score, population, pending.scenarios, repeats)
    with placement.spread(client) as spread:
        there, fit_there = fastest(calls.score, population, pending.scenarios, repeats)
        chunks = len(spread.chunks(p))
    return {"population": p, "scenarios": run.evaluation.scenarios,
            "timesteps": run.world.timesteps, "robots": run.world.n_robots, "chunks": chunks,
            "in_process_s": here, "cluster_s": there, "overhead_s": there - here,
            "same_fitness_bits": bool(np.array_equal(fit_here, fit_there))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="configs/paper.toml")
    ap.add_argument("--populations", type=int, nargs="+", default=[100, 1000, 10000])
    ap.add_argument("--scenarios", type=int, help="training scenarios (default: the config's)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out")
    args = ap.parse_args()
    with cluster.session(workers=args.workers) as client:
        rows = [row(args.config, p, args.scenarios, client, args.repeats)
                for p in args.populations]
    emit({"benchmark": "spread", "config": args.config, "workers": args.workers,
          "repeats": args.repeats, "machine": machine(), "rows": rows}, args.out)


if __name__ == "__main__":
    main()
