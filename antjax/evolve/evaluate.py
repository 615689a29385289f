"""Population × scenarios × robots evaluated in one jit-compiled call (SPEC §3).

All individuals are scored on the same scenarios (common random numbers), by one of two
engines that give the same numbers (``evaluation.engine``, resolved once into the scoring
record, ``antjax.evolve.scoring``; nothing here resolves it). On the
JAX engine every world of the P × S batch advances in lock-step inside one ``lax.scan`` over
timesteps, so the controller is called once per timestep for the whole population
(``act_population``); the native engine (numba, on the CPU) runs the same episodes world by
world from the same inputs. Either way each genome is developed once per evaluation, outside
the time loop. A scenario is one key: its reset key and
per-step keys are derived exactly as in ``antjax.world.sim.rollout``, so a champion's episode
replayed with ``rollout`` is the episode it was scored on.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from antjax import exact
from antjax.config import AUTO
from antjax.controllers.protocol import Policy
from antjax.engine import memory
from antjax.evolve.scoring import Scoring, check_engine
from antjax.world.metrics import episode_counts, metrics_from_counts
from antjax.world.sensors import observe
from antjax.world.sim import scenario_streams
from antjax.world.state import WorldParams
from antjax.world.step import step


def auto_batch_size(controller: Policy, params: WorldParams, genomes, n_scenarios: int,
                    robot_counts: tuple[int, ...], engine: str) -> tuple[int, memory.Estimate]:
    """(``evaluation.batch_size = "auto"`` as a number on the resolved ``engine``, the memory
    estimate it was chosen from) for a population ``genomes``."""
    phenotype = memory.phenotype_shape(controller, genomes)
    p = jax.tree_util.tree_leaves(genomes)[0].shape[0]
    est = memory.estimate(controller, params, phenotype, p, n_scenarios, robot_counts)
    return memory.resolve_batch_size(AUTO, est, engine), est


def _episodes(controller: Policy, params: WorldParams, genomes, keys, engine: str = "jax",
              robot_unroll: int | str = AUTO):
    """Per-episode metrics dict of arrays [P, S] for genomes [P] on scenario keys [S].

    A controller with a ``world`` method (co-evolved cues) scores each individual in its own
    world, ``controller.world(params, genome)`` (params with a P axis); otherwise all share
    ``params``. Reset does not read the cues, so start states come from ``params`` either way.
    A ``keyed`` controller (the gene-less baselines) acts with each step's policy key, as
    ``sim.rollout`` replays it. ``engine`` ("jax" or "native", resolved) runs the episodes: the
    same integer totals either way, and the float metrics are computed from them here.
    ``robot_unroll``: the JAX engine's ``evaluation.robot_unroll``
    (``antjax.world.step.robot_unroll``).
    """
    check_engine(engine)
    phenotypes = jax.vmap(controller.develop)(genomes)
    orders = jax.vmap(controller.behaviour_order)(genomes)  # [P, K]
    start, policy_keys, order_keys = scenario_streams(params, keys)  # [S], [S, T], [S, T]
    if controller.has_own_world:
        worlds, p_axis = jax.vmap(lambda g: controller.world(params, g))(genomes), 0
    else:
        worlds, p_axis = params, None
    if engine == "native":
        from antjax.engine import native  # here: numba is imported only when it is used

        return metrics_from_counts(native.episode_counts(
            params, worlds, controller, phenotypes, orders, start, order_keys, policy_keys))

    def over_ps(f, p_axes=(), s_axes=()):
        """``f(params, state, *rest)`` over states [P, S]: params on ``p_axis`` of P, shared
        over S; the other arguments' axes of P and of S as given."""
        return jax.vmap(jax.vmap(f, in_axes=(None, 0, *s_axes)), in_axes=(p_axis, 0, *p_axes))

    # step's other arguments: bits [P, S, N, K], step keys [S] and behaviour orders [P, K]
    step_ps = over_ps(lambda w, s, b, k, o: step(w, s, b, key=k, behaviour_order=o,
                                                 unroll=robot_unroll),
                      p_axes=(0, None, 0), s_axes=(0, 0, None))
    observe_ps = over_ps(observe)

    if controller.keyed:  # one scenario's robots at a time, with the step's policy key
        keyed_act = jax.vmap(jax.vmap(controller.act, in_axes=(None, 0, 0)), in_axes=(0, 0, None))
        act = lambda inputs, policy_t: keyed_act(phenotypes, inputs, policy_t)  # noqa: E731
    else:
        act = lambda inputs, _: controller.act_population(phenotypes, inputs)  # noqa: E731

    def body(s, keys_t):
        order_t, policy_t = keys_t
        bits = act(observe_ps(worlds, s), policy_t)  # [P, S, N, K]
        return step_ps(worlds, s, bits, order_t, orders), None

    p = orders.shape[0]
    states = jax.tree_util.tree_map(lambda a: jnp.broadcast_to(a, (p,) + a.shape), start)
    final, _ = jax.lax.scan(body, states, (order_keys.T, policy_keys.T))
    return metrics_from_counts(over_ps(episode_counts)(worlds, final))


def evaluate(controller: Policy, params: WorldParams, genomes, keys,
             scoring: Scoring | None = None) -> dict:
    """Mean episode metrics per individual, each an array [P] (``fitness`` among them).

    ``genomes``: a population pytree with leading axis P; ``keys``: scenario keys [S];
    ``scoring``: the settings (``antjax.evolve.scoring.Scoring``, default: all at once on the
    JAX engine, one robot count). ``batch_size`` > 0 evaluates that many individuals at a
    time (``lax.map``) to bound memory when P × S is large; 0 evaluates all at once;
    ``"auto"`` chooses from the free memory of the device (``antjax.engine.memory``). All
    give the same numbers.
    ``robot_counts`` (hybrid training, paper Fig. 8): score every individual on the same
    scenario keys once per robot count and average the per-count means with equal weight;
    empty scores with ``params.n_robots`` only. The ``fitness`` of a hybrid score is
    instead ``robot_combine`` ("mean" or "min") over counts of the per-count mean fitness
    times its ``robot_weights`` entry (empty: all 1). Every ``engine`` gives the same
    numbers, as does every ``robot_unroll`` (the JAX engine's robot loop).
    """
    scoring = scoring or Scoring()
    batch_size, robot_counts = scoring.batch_size, scoring.robot_counts
    robot_weights, robot_combine = scoring.robot_weights, scoring.robot_combine
    worlds = [dataclasses.replace(params, n_robots=n) for n in robot_counts] or [params]
    weights = jnp.asarray(robot_weights or [1.0] * len(worlds), jnp.float32)

    def mean_metrics(g):
        per_world = [jax.tree_util.tree_map(exact.mean_last,
                                            _episodes(controller, w, g, keys, scoring.engine,
                                                      scoring.robot_unroll))
                     for w in worlds]
        out = jax.tree_util.tree_map(lambda *m: exact.mean_last(jnp.stack(m, -1)), *per_world)
        if len(worlds) == 1:
            return out
        weighted = jnp.stack([m["fitness"] for m in per_world], -1) * weights  # [P, counts]
        combine = jnp.min(weighted, axis=-1) if robot_combine == "min" else \
            exact.mean_last(weighted)
        return out | {"fitness": combine}

    p = jax.tree_util.tree_leaves(genomes)[0].shape[0]
    if batch_size == AUTO:
        batch_size, _ = auto_batch_size(controller, params, genomes, keys.shape[0],
                                        robot_counts, scoring.engine)
    if batch_size <= 0 or batch_size >= p:
        return mean_metrics(genomes)
    if p % batch_size:
        raise ValueError(f"evaluation.batch_size = {batch_size} is not allowed: must divide "
                         f"the population ({p})")
    chunks = jax.tree_util.tree_map(lambda a: a.reshape((p // batch_size, batch_size)
                                                        + a.shape[1:]), genomes)
    out = jax.lax.map(mean_metrics, chunks)
    return jax.tree_util.tree_map(lambda a: a.reshape(p), out)


def episode_table(controller: Policy, params: WorldParams, genome, keys,
                  engine: str = "jax", robot_unroll: int | str = AUTO) -> dict:
    """Per-scenario metrics of one genome: each an array [S] (for confidence intervals), on
    the resolved ``engine``."""
    one = jax.tree_util.tree_map(lambda a: a[None], genome)
    return jax.tree_util.tree_map(lambda a: a[0], _episodes(controller, params, one, keys,
                                                            engine, robot_unroll))
