"""Hand-designed baselines (``antjax.world.scripted``) scored like champions.

A baseline is scored on a run config's held-out scenarios (``champion.held_out_keys``: the
same start states and robot orders a champion of a run with that seed is reported on), by the
JAX engine (a scripted policy draws random words each step, which the native engine's
controllers do not), and summarised by ``champion.summarise``, so its JSON has the fields of
``antjax evaluate``.
"""

from __future__ import annotations

import functools

import jax
import numpy as np

from antjax.config import RunConfig
from antjax.evolve.champion import check_scenarios, held_out_keys, summarise, with_world
from antjax.world.scripted import baseline_policy
from antjax.world.sim import rollout
from antjax.world.state import WorldParams


@functools.partial(jax.jit, static_argnums=(0, 1))
def _table(name: str, n_behaviours: int, params: WorldParams, keys):
    """Per-scenario episode metrics (arrays [S]) of baseline ``name`` on scenario keys [S]."""
    policy = baseline_policy(name, n_behaviours)
    return jax.vmap(lambda k: rollout(params, policy, k)[1])(keys)


def baseline_table(name: str, run: RunConfig, scenarios: int | None = None, **world) -> dict:
    """Per-scenario metrics of baseline ``name`` on ``run``'s first ``scenarios`` held-out
    scenarios (default ``evaluation.held_out``), optionally in another world
    (``champion.with_world``: ``n_robots``, ``beacon_on``, ``timesteps``)."""
    run = with_world(run, **world)
    baseline_policy(name, run.world.n_behaviours)  # refuse an unknown name before compiling
    check_scenarios(run, scenarios)
    table = _table(name, run.world.n_behaviours, WorldParams.from_config(run.world),
                   held_out_keys(run, scenarios))
    return {k: np.asarray(v) for k, v in table.items()}


def evaluate_baseline(name: str, run: RunConfig, scenarios: int | None = None,
                      **world) -> dict:
    """The JSON summary of baseline ``name`` (as ``antjax evaluate`` gives for a champion)."""
    table = baseline_table(name, run, scenarios, **world)
    return {"baseline": name, "seed": run.seed, **summarise(table, with_world(run, **world))}
