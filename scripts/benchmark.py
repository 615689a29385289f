"""Benchmark a GA generation: seconds per generation, robot-steps/s, compile time, memory.

For ``configs/paper.toml`` (P = 100, 100 scenarios, 4 robots, 300 steps) and a small table of
variations in P, S, robots, timesteps and the controller (NEAT), on both engines side by side
(``--engines``, default native and jax) with the native / JAX speed ratio per row; versus the
NumPy reference path (reference world + reference tissue) timed on a slice and scaled up. JSON
on stdout and, with ``--out``, a file. ``startup_s`` is everything up to the end of generation
1: XLA compilation, for the native engine loading numba's cache (or compiling it, the first
time in a fresh environment), and generations 0 and 1; XLA's compile time alone, per program
and with the persistent cache cold and warm, is ``scripts/benchmark_compile.py``'s. Runs
without the persistent compilation cache (start-up includes compilation).

    python scripts/benchmark.py --out results/benchmark.json
    python scripts/benchmark.py --rows NEAT --reference-episodes 0   # one row
"""

from __future__ import annotations

import argparse
import resource
import time

import jax
import numpy as np

from antjax import compilation_cache
from antjax.benchmarking import emit, machine
from antjax.config import load_run
from antjax.evolve.registry import make_algorithm, make_controller
from antjax.reference import tissue as ref_tissue
from antjax.reference import world as ref_world

ENGINES = ("native", "jax")
VARIATIONS = [  # (label, overrides) on top of the paper config
    ("paper", []),
    ("P=50", ["ga.population=50"]),
    ("S=50", ["evaluation.scenarios=50"]),
    ("robots=8", ["world.n_robots=8"]),
    ("T=150", ["world.timesteps=150"]),
    ("NEAT", ["controller=\"neat\""]),
]


def bench_generation(config: str, overrides: list[str], generations: int) -> dict:
    """Seconds per generation as ``antjax evolve`` runs them: the algorithm's compiled ask,
    score and tell (``Algorithm.compiled``); ``startup_s``: from nothing to the end of
    generation 1 (compilation, numba's cache, generations 0 and 1)."""
    run = load_run(config, overrides)
    algorithm = make_algorithm(run)
    engine, calls = algorithm.scoring.engine, algorithm.compiled()

    def generation(asked):
        population, pending = asked
        state, _ = calls.tell(pending, population, calls.score(population, pending.scenarios))
        return jax.block_until_ready(state)

    t0 = time.perf_counter()
    state = generation(calls.ask_init(jax.random.key(run.seed)))
    state = generation(calls.ask(state))
    startup_s = time.perf_counter() - t0
    times = []
    for _ in range(generations):
        t0 = time.perf_counter()
        state = generation(calls.ask(state))
        times.append(time.perf_counter() - t0)
    w = run.world
    robot_steps = run.ga.population * run.evaluation.scenarios * w.n_robots * w.timesteps
    return {"engine": engine, "population": run.ga.population,
            "scenarios": run.evaluation.scenarios,
            "robots": w.n_robots, "timesteps": w.timesteps, "startup_s": startup_s,
            "s_per_generation": min(times), "s_per_generation_all": times,
            "robot_steps_per_s": robot_steps / min(times)}


def bench_reference(config: str, episodes: int) -> dict:
    """One individual on ``episodes`` scenarios through the NumPy world and tissue."""
    run = load_run(config)
    genome = jax.tree_util.tree_map(np.asarray, make_controller(run).init(jax.random.key(1)))
    genome = genome.to_dict() if hasattr(genome, "to_dict") else genome
    world = ref_world.world_from_config(run.world)
    rng = np.random.default_rng(0)

    def policy(obs, _rng):
        return np.stack([ref_tissue.control_step(genome, run.tissue, o)[0] for o in obs])

    t0 = time.perf_counter()
    for _ in range(episodes):
        state = ref_world.reset(world, run.world.n_robots, run.world.n_resources, rng)
        ref_world.rollout(world, state, policy, rng, run.world.timesteps)
    per_episode = (time.perf_counter() - t0) / episodes
    per_generation = per_episode * run.ga.population * run.evaluation.scenarios
    return {"episodes": episodes, "s_per_episode": per_episode,
            "s_per_generation_scaled": per_generation,
            "robot_steps_per_s": run.world.n_robots * run.world.timesteps / per_episode}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="configs/paper.toml")
    ap.add_argument("--generations", type=int, default=2, help="timed generations per row")
    ap.add_argument("--reference-episodes", type=int, default=1)
    ap.add_argument("--rows", nargs="+", choices=[label for label, _ in VARIATIONS],
                    help="only these rows (default: all)")
    ap.add_argument("--engines", nargs="+", default=["native", "jax"], choices=["native", "jax"])
    ap.add_argument("--out")
    args = ap.parse_args()
    compilation_cache.disable()  # compile times are part of the measurement
    rows = [(label, o) for label, o in VARIATIONS if args.rows is None or label in args.rows]
    table = {}
    for label, overrides in rows:
        table[label] = {e: bench_generation(args.config, overrides + [
            f"evaluation.engine=\"{e}\""], args.generations) for e in args.engines}
        if len(args.engines) == 2:
            table[label]["native_over_jax"] = (table[label]["jax"]["s_per_generation"]
                                               / table[label]["native"]["s_per_generation"])
    results = {
        "benchmark": "generation", "config": args.config,
        "machine": machine(), "table": table,
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }
    if args.reference_episodes > 0 and "paper" in table:
        reference = bench_reference(args.config, args.reference_episodes)
        fastest = min(r["s_per_generation"] for e, r in table["paper"].items() if e in ENGINES)
        results |= {"reference": reference,
                    "speedup_vs_reference": reference["s_per_generation_scaled"] / fastest}
    emit(results, args.out)


if __name__ == "__main__":
    main()
