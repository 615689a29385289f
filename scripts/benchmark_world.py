"""Benchmark the world simulator: robot-steps per second with random behaviour bits.

Both engines side by side — JAX (jit + vmap over worlds) and native (numba, all cores; random
bits and robot orders drawn up front, the same for each repeat) — for 1, 100 and 10,000 worlds,
against the NumPy reference; compile time reported separately; several repeats, best and
median; the native / JAX ratio per world count. Results as JSON on stdout and, with ``--out``,
in a file.

    python scripts/benchmark_world.py --out results/benchmark_world.json
"""

from __future__ import annotations

import argparse
import statistics
import time

import jax
import numpy as np

from antjax import compilation_cache
from antjax.benchmarking import emit, machine
from antjax.config import WorldConfig
from antjax.engine import native
from antjax.reference import world as ref
from antjax.world.sim import random_policy, reset, rollout
from antjax.world.state import WorldParams
from antjax.world.step import robot_unroll


def bench_jax(cfg: WorldConfig, n_worlds: int, repeats: int, unroll: int | None = None) -> dict:
    """JAX engine; ``unroll``: robots per unrolled robot-loop iteration (None: the backend's)."""
    params = WorldParams.from_config(cfg)
    policy = random_policy(cfg.n_behaviours)
    run = jax.jit(jax.vmap(lambda k: rollout(params, policy, k, unroll=unroll)[1]["fitness"]))
    keys = jax.random.split(jax.random.key(0), n_worlds)
    t0 = time.perf_counter()
    compiled = run.lower(keys).compile()
    compile_s = time.perf_counter() - t0
    compiled(keys).block_until_ready()  # warm-up
    times = []
    for r in range(repeats):
        k = jax.random.split(jax.random.key(r + 1), n_worlds)
        t0 = time.perf_counter()
        compiled(k).block_until_ready()
        times.append(time.perf_counter() - t0)
    robot_steps = n_worlds * cfg.n_robots * cfg.timesteps
    return {"n_worlds": n_worlds, "robot_unroll": robot_unroll(cfg.n_robots, unroll),
            "compile_s": compile_s, "run_s_best": min(times),
            "run_s_median": statistics.median(times),
            "robot_steps_per_s": robot_steps / min(times)}


def random_episodes(cfg: WorldConfig, n_worlds: int) -> tuple:
    """(params, start states [W], packed behaviour bits uint32[W, T, N], robot orders
    int32[W, T, N]): the native row's episodes, random bits (p = ½) and orders, seed 0."""
    params = WorldParams.from_config(cfg)
    rng = np.random.default_rng(0)
    n, t = cfg.n_robots, cfg.timesteps
    bits = rng.integers(0, 1 << cfg.n_behaviours, (n_worlds, t, n), dtype=np.uint32)
    orders = np.argsort(rng.random((n_worlds, t, n)), axis=-1).astype(np.int32)
    start = jax.jit(jax.vmap(lambda k: reset(params, k)))(jax.random.split(jax.random.key(0),
                                                                           n_worlds))
    return params, start, bits, orders


def bench_native(cfg: WorldConfig, n_worlds: int, repeats: int) -> dict:
    params, start, bits, orders = random_episodes(cfg, n_worlds)
    n, t = cfg.n_robots, cfg.timesteps
    t0 = time.perf_counter()
    native.rollout_given(params, jax.tree_util.tree_map(lambda a: a[:1], start), bits[:1, :1],
                         orders[:1, :1])  # compile, or load the cache
    compile_s = time.perf_counter() - t0
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        native.rollout_given(params, start, bits, orders)
        times.append(time.perf_counter() - t0)
    robot_steps = n_worlds * n * t
    return {"n_worlds": n_worlds, "compile_s": compile_s, "run_s_best": min(times),
            "run_s_median": statistics.median(times),
            "robot_steps_per_s": robot_steps / min(times)}


def bench_reference(cfg: WorldConfig, episodes: int) -> dict:
    world = ref.world_from_config(cfg)
    rng = np.random.default_rng(0)
    k = cfg.n_behaviours

    def policy(obs, rng):
        return rng.random((obs.shape[0], k)) < 0.5

    t0 = time.perf_counter()
    for _ in range(episodes):
        state = ref.reset(world, cfg.n_robots, cfg.n_resources, rng)
        ref.rollout(world, state, policy, rng, cfg.timesteps)
    elapsed = time.perf_counter() - t0
    return {"episodes": episodes, "run_s": elapsed,
            "robot_steps_per_s": episodes * cfg.n_robots * cfg.timesteps / elapsed}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, nargs="+", default=[1, 100, 10_000])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--reference-episodes", type=int, default=5)
    ap.add_argument("--robots", type=int, default=4, help="robots per world")
    ap.add_argument("--behaviours", default="basis", choices=["basis", "primitives"])
    ap.add_argument("--robot-unroll", type=int, help="JAX engine: robots per unrolled "
                    "robot-loop iteration (default: the backend's, world.step.robot_unroll)")
    ap.add_argument("--engines", nargs="+", default=["jax", "native"], choices=["jax", "native"],
                    help="engines to run (default both; the ratio needs both)")
    ap.add_argument("--out", help="also write the JSON here")
    args = ap.parse_args()
    compilation_cache.disable()  # compile times are part of the measurement
    cfg = WorldConfig(n_robots=args.robots, timesteps=300, behaviours=args.behaviours)
    results = {
        "benchmark": "world", "config": {"n_robots": args.robots, "timesteps": 300,
                                         "behaviours": args.behaviours},
        "machine": machine(),
        "jax": [bench_jax(cfg, n, args.repeats, args.robot_unroll) for n in args.worlds
                if "jax" in args.engines],
        "native": [bench_native(cfg, n, args.repeats) for n in args.worlds
                   if "native" in args.engines],
    }
    if results["jax"] and results["native"]:
        results["native_over_jax"] = [
            nat["robot_steps_per_s"] / jx["robot_steps_per_s"]
            for nat, jx in zip(results["native"], results["jax"], strict=True)]
    if args.reference_episodes > 0:
        results["reference"] = bench_reference(cfg, args.reference_episodes)
        best = max(r["robot_steps_per_s"] for r in results["native"] + results["jax"])
        results["speedup_vs_reference"] = best / results["reference"]["robot_steps_per_s"]
    emit(results, args.out)


if __name__ == "__main__":
    main()
