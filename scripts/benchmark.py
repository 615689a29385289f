"""Benchmark a GA generation: seconds per generation, robot-steps/s, compile time, memory.

For ``configs/paper.toml`` (P = 100, 100 scenarios, 4 robots, 300 steps) and a small table of
variations in P, S, robots and timesteps; versus the NumPy reference path (reference world +
reference tissue) timed on a slice and scaled up. JSON on stdout and, with ``--out``, a file.

    python scripts/benchmark.py --out results/benchmark.json
"""

from __future__ import annotations

import argparse
import resource
import time

import jax
import numpy as np

from antjax.benchmarking import emit, machine
from antjax.config import load_run
from antjax.evolve.registry import make_algorithm, make_controller
from antjax.reference import tissue as ref_tissue
from antjax.reference import world as ref_world

VARIATIONS = [  # (label, overrides) on top of the paper config
    ("paper", []),
    ("P=50", ["ga.population=50"]),
    ("S=50", ["evaluation.scenarios=50"]),
    ("robots=8", ["world.n_robots=8"]),
    ("T=150", ["world.timesteps=150"]),
]


def bench_generation(config: str, overrides: list[str], generations: int) -> dict:
    run = load_run(config, overrides)
    ga = make_algorithm(run)
    t0 = time.perf_counter()
    init = jax.jit(ga.init).lower(jax.random.key(run.seed)).compile()
    state, _ = init(jax.random.key(run.seed))
    jax.block_until_ready(state)
    step = jax.jit(ga.step).lower(state).compile()
    compile_s = time.perf_counter() - t0
    times = []
    for _ in range(generations):
        t0 = time.perf_counter()
        state, _ = step(state)
        jax.block_until_ready(state)
        times.append(time.perf_counter() - t0)
    w = run.world
    robot_steps = run.ga.population * run.evaluation.scenarios * w.n_robots * w.timesteps
    return {"population": run.ga.population, "scenarios": run.evaluation.scenarios,
            "robots": w.n_robots, "timesteps": w.timesteps, "compile_s": compile_s,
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
    ap.add_argument("--only-paper", action="store_true", help="skip the variations table")
    ap.add_argument("--out")
    args = ap.parse_args()
    rows = VARIATIONS[:1] if args.only_paper else VARIATIONS
    table = {label: bench_generation(args.config, o, args.generations) for label, o in rows}
    reference = bench_reference(args.config, args.reference_episodes)
    results = {
        "benchmark": "generation", "config": args.config,
        "machine": machine(),
        "table": table, "reference": reference,
        "speedup_vs_reference": reference["s_per_generation_scaled"]
        / table["paper"]["s_per_generation"],
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }
    emit(results, args.out)


if __name__ == "__main__":
    main()
