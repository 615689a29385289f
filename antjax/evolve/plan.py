"""What a run would do, without doing it (``antjax evolve … --dry-run``): the shapes of a
generation's evaluation, its estimated memory, the chunking ``evaluation.batch_size`` gives,
the engine that would score it and the JAX engine's robot-loop unrolling. Reads nothing but
the config; writes no file."""

from __future__ import annotations

import jax

from antjax.config import AUTO, N_INPUTS, RunConfig
from antjax.engine import memory
from antjax.evolve.evaluate import auto_batch_size
from antjax.evolve.registry import make_algorithm
from antjax.world.step import robot_unroll


def dry_run(run: RunConfig) -> dict:
    """The plan of ``run``'s generations as a JSON-ready dict (bytes are estimates)."""
    alg = make_algorithm(run)
    ev = run.evaluation
    population = alg.population_shape(jax.random.key(run.seed))
    p = jax.tree_util.tree_leaves(population)[0].shape[0]
    engine = alg.scoring.engine
    auto, est = auto_batch_size(alg.controller, alg.params, population, ev.scenarios,
                                ev.robot_counts, engine)
    batch = auto if ev.batch_size == AUTO else ev.batch_size
    chunk = p if batch <= 0 or batch >= p else batch
    free, source = memory.free_bytes()
    n, k, t = est.robots, alg.controller.n_behaviours, run.world.timesteps
    return {
        "dry_run": True, "algorithm": run.algorithm, "controller": run.controller,
        "engine": engine, "backend": jax.default_backend(),
        "population_form": est.form,
        "shapes": {"worlds": [p, ev.scenarios], "inputs": [p, ev.scenarios, n, N_INPUTS],
                   "behaviour_bits": [p, ev.scenarios, n, k], "timesteps": t,
                   "robot_counts": list(ev.robot_counts) or [n]},
        "robot_steps_per_generation": p * ev.scenarios * t * sum(ev.robot_counts or (n,)),
        "bytes_per_individual_scenario": est.pair_bytes,
        "bytes_per_generation": est.chunk_bytes(p),
        "bytes_per_chunk": est.chunk_bytes(chunk),
        "free_bytes": free, "free_bytes_from": source, "safety": memory.SAFETY,
        "batch_size": {"config": ev.batch_size, "chosen": batch, "chunks": p // chunk,
                       "individuals_per_chunk": chunk},
        "robot_unroll": {"config": ev.robot_unroll,
                         "chosen": robot_unroll(n, ev.robot_unroll)},
    }
