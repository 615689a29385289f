"""Hand-designed baselines (``antjax.world.scripted``) scored like champions.

A baseline is scored on a run config's held-out scenarios (``champion.held_out_keys``: the
same start states and robot orders a champion of a run with that seed is reported on) by the
run's ``evaluation.engine`` (resolved by ``antjax.evolve.scoring``), and summarised by
``champion.summarise``, so its JSON has the fields of ``antjax evaluate``. Both policies draw
one random word per robot and step from the step's policy key (``sim.policy_words``); the
native engine is given those words, computed here in JAX: ``random``'s behaviour bits are the
low K bits of each word (``GIVEN``), the greedy controller and the designer decide from their
sensors and the word in the kernel (``GREEDY``, ``DESIGNER``). The same integer totals on both
engines (tests/test_baselines.py).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np

from antjax.config import RunConfig
from antjax.evolve import scoring
from antjax.evolve.champion import check_scenarios, held_out_keys, summarise, with_world
from antjax.world.metrics import metrics_from_counts
from antjax.world.scripted import baseline_policy
from antjax.world.sim import policy_words, rollout, scenario_streams
from antjax.world.state import WorldParams

NATIVE = ("random", "greedy", "designer")  # the baselines the native engine replays


@functools.partial(jax.jit, static_argnums=(0, 1))
def _jax_table(name: str, n_behaviours: int, params: WorldParams, keys):
    """Per-scenario episode metrics (arrays [S]) of baseline ``name`` on scenario keys [S],
    on the JAX engine."""
    policy = baseline_policy(name, n_behaviours)
    return jax.vmap(lambda k: rollout(params, policy, k)[1])(keys)


@jax.jit
def _native_table(kind, params: WorldParams, keys):
    """``_jax_table`` on the native engine for the controller ``kind`` int32[] (``kernels``:
    GIVEN for ``random``, GREEDY, DESIGNER) — a traced choice, so all share one compiled
    program per world: ``rollout``'s start states, robot-order keys and policy words, the
    episodes in the kernels."""
    from antjax.engine import kernels, native  # numba is imported only when it is used

    start, policy_keys, order_keys = scenario_streams(params, keys)
    words = jax.vmap(jax.vmap(lambda k: policy_words(k, params.n_robots)))(policy_keys)
    random_bits = words & ((1 << params.n_behaviours) - 1)  # sim.random_policy: bit k → k
    given = jnp.where(kind == kernels.GIVEN, random_bits, words)
    counts = native.scripted_counts(params, kind, given, start, order_keys)
    return metrics_from_counts({k: v[0] for k, v in counts.items()})


def baseline_table(name: str, run: RunConfig, scenarios: int | None = None, **world) -> dict:
    """Per-scenario metrics of baseline ``name`` on ``run``'s first ``scenarios`` held-out
    scenarios (default ``evaluation.held_out``), optionally in another world
    (``champion.with_world``: ``n_robots``, ``beacon_on``, ``timesteps``)."""
    run = with_world(run, **world)
    baseline_policy(name, run.world.n_behaviours)  # refuse an unknown name before compiling
    engine = scoring.resolve(run.evaluation, native_supported=name in NATIVE).engine
    check_scenarios(run, scenarios, engine)
    params, keys = WorldParams.from_config(run.world), held_out_keys(run, scenarios)
    if engine == "native":
        from antjax.engine import kernels  # numba is imported only when it is used
        kind = {"random": kernels.GIVEN, "greedy": kernels.GREEDY, "designer": kernels.DESIGNER}
        table = _native_table(jnp.asarray(kind[name], jnp.int32), params, keys)
    else:
        table = _jax_table(name, run.world.n_behaviours, params, keys)
    return {k: np.asarray(v) for k, v in table.items()}


def evaluate_baseline(name: str, run: RunConfig, scenarios: int | None = None,
                      **world) -> dict:
    """The JSON summary of baseline ``name`` (as ``antjax evaluate`` gives for a champion)."""
    table = baseline_table(name, run, scenarios, **world)
    return {"baseline": name, "seed": run.seed, **summarise(table, with_world(run, **world))}
