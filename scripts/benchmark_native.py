"""Benchmark a native-engine GA generation part by part, on an evolved population.

A generation is ``ask`` (breeding, JAX), ``score`` (JAX: development, packing, start states
and robot orders; then the numba kernels) and ``tell`` (JAX). For ``configs/paper.toml`` the
run is first evolved ``--evolve`` generations (generation 0's random tissues barely move and
repeat their inputs more than evolved ones), then ``--generations`` generations are timed,
each split into ask, the kernels, the JAX side of score, and tell; the memo tables' hit rate
(``antjax.engine.native.memo_use``) is reported for generation 0 and for the evolved
population. A table of rows (``--rows``) gives the same split for other populations, robot
counts and controllers, timed from generation 1. JSON on stdout and, with ``--out``, a file.

    python scripts/benchmark_native.py --out docs/benchmarks/native_generation.json
    python scripts/benchmark_native.py --evolve 0 --rows P=1000 --generations 1
"""

from __future__ import annotations

import argparse
import resource
import time

import jax

from antjax.benchmarking import emit, machine
from antjax.config import load_run
from antjax.engine import native
from antjax.engine.kernels import driver
from antjax.evolve.registry import make_algorithm
from antjax.world.sim import scenario_streams

ROWS = {  # label: overrides of the paper config
    "P=1000": ["ga.population=1000"],
    "P=10000": ["ga.population=10000"],
    "robots=1": ["world.n_robots=1"],
    "robots=2": ["world.n_robots=2"],
    "robots=8": ["world.n_robots=8"],
    "robots=16": ["world.n_robots=16"],
    "FC": ["controller=\"fc\""],
    "NEAT": ["controller=\"neat\""],
}


class KernelClock:
    """Seconds spent in ``kernels.driver.episodes``: put in its place for the benchmark's
    lifetime, it times each call and passes every attribute (the kernel's signatures, its
    cache, which ``native`` reads) through to it."""

    def __init__(self):
        self.seconds, self._episodes = 0.0, driver.episodes
        driver.episodes = self

    def __call__(self, *args):
        t0 = time.perf_counter()
        self._episodes(*args)
        self.seconds += time.perf_counter() - t0

    def __getattr__(self, name):
        return getattr(self._episodes, name)


def memo(algorithm, population, scenarios) -> dict:
    """The memo tables' use when ``population`` is scored on ``scenarios`` (shared world)."""
    c, params = algorithm.controller, algorithm.params
    start, _, order_keys = scenario_streams(params, scenarios)
    run = native.host_run(params, params, c, jax.vmap(c.develop)(population),
                          jax.vmap(c.behaviour_order)(population), start, order_keys)
    return native.memo_use(run)


def timed_generations(calls, state, n: int, clock: KernelClock) -> tuple[list[dict], object]:
    """``n`` generations from a scored ``state``, each split into its parts (seconds)."""
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        population, pending = jax.block_until_ready(calls.ask(state))
        t1, k0 = time.perf_counter(), clock.seconds
        scores = jax.block_until_ready(calls.score(population, pending.scenarios))
        t2, kernel = time.perf_counter(), clock.seconds - k0
        state = jax.block_until_ready(calls.tell(pending, population, scores)[0])
        t3 = time.perf_counter()
        out.append({"total_s": t3 - t0, "ask_s": t1 - t0, "kernels_s": kernel,
                    "score_jax_s": t2 - t1 - kernel, "tell_s": t3 - t2})
    return out, state


def best(parts: list[dict]) -> dict:
    """The fastest generation's split, with every generation's total."""
    fastest = min(parts, key=lambda p: p["total_s"])
    return fastest | {"total_s_all": [p["total_s"] for p in parts]}


def bench(config: str, overrides: list[str], evolve: int, generations: int,
          clock: KernelClock) -> dict:
    """A row: the split of ``generations`` timed generations after ``evolve`` untimed ones,
    and the memo use at generation 0 and at the timed population (shared-world GA runs)."""
    run = load_run(config, overrides + ["evaluation.engine=\"native\""])
    algorithm = make_algorithm(run)
    calls = algorithm.compiled()
    population, pending = calls.ask_init(jax.random.key(run.seed))
    row = {"population": run.ga.population, "scenarios": run.evaluation.scenarios,
           "robots": run.world.n_robots, "timesteps": run.world.timesteps,
           "controller": run.controller}
    with_memo = run.controller != "neat"
    if with_memo:
        row["memo_generation_0"] = memo(algorithm, population, pending.scenarios)
    t0 = time.perf_counter()
    state = _scored(calls, population, pending)
    state = _scored(calls, *calls.ask(state))
    row["startup_s"] = time.perf_counter() - t0  # compilation, numba's cache, generations 0–1
    for _ in range(evolve):
        state = _scored(calls, *calls.ask(state))
    parts, state = timed_generations(calls, state, generations, clock)
    row |= {"generation": int(state.generation), "best_fitness": float(state.best_fitness),
            "seconds": best(parts)}
    if with_memo:
        row["memo_timed"] = memo(algorithm, state.population, state.scenarios)
    robot_steps = row["population"] * row["scenarios"] * row["robots"] * row["timesteps"]
    row["robot_steps_per_s"] = robot_steps / row["seconds"]["total_s"]
    return row


def _scored(calls, population, pending):
    """The scored state of an asked generation."""
    return calls.tell(pending, population, calls.score(population, pending.scenarios))[0]


def _peak_rss_mib() -> float:
    """This process's peak resident memory so far, MiB."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="configs/paper.toml")
    ap.add_argument("--evolve", type=int, default=100,
                    help="untimed generations before the paper row's timed ones")
    ap.add_argument("--generations", type=int, default=3, help="timed generations per row")
    ap.add_argument("--rows", nargs="*", choices=sorted(ROWS), default=sorted(ROWS),
                    help="rows of the scaling table (default: all)")
    ap.add_argument("--out")
    args = ap.parse_args()
    clock = KernelClock()
    results = {"benchmark": "native_generation", "config": args.config, "machine": machine(),
               "paper": bench(args.config, [], args.evolve, args.generations, clock),
               "paper_peak_rss_mib": _peak_rss_mib()}  # before the table's larger rows
    results |= {"table": {label: bench(args.config, ROWS[label], 0, args.generations, clock)
                          for label in args.rows},
                "peak_rss_mib": _peak_rss_mib()}
    emit(results, args.out)


if __name__ == "__main__":
    main()
