"""Hand-designed baselines (``antjax.world.scripted``) scored like champions.

A baseline is a controller without genes (``antjax.controllers.baselines``) scored on a run
config's held-out scenarios (``champion.held_out_keys``: the same start states and robot orders
a champion of a run with that seed is reported on) by the evaluator every champion goes
through (``evaluate.episode_table``), on the run's ``evaluation.engine`` resolved for it
(``antjax.evolve.scoring``), and summarised by ``champion.summarise``, so its JSON has the
fields of ``antjax evaluate``. The same integer totals on both engines
(tests/test_baselines.py).
"""

from __future__ import annotations

import numpy as np

from antjax.config import RunConfig
from antjax.controllers.baselines import GENOME, BaselineController
from antjax.evolve import scoring
from antjax.evolve.champion import (
    check_scenarios,
    held_out_keys,
    jitted_episode_table,
    summarise,
    with_world,
)
from antjax.world.state import WorldParams


def baseline_table(name: str, run: RunConfig, scenarios: int | None = None, **world) -> dict:
    """Per-scenario metrics of baseline ``name`` on ``run``'s first ``scenarios`` held-out
    scenarios (default ``evaluation.held_out``), optionally in another world
    (``champion.with_world``: ``n_robots``, ``beacon_on``, ``timesteps``)."""
    run = with_world(run, **world)
    controller = BaselineController(name, run.world.n_behaviours)  # refuses an unknown name
    record = scoring.for_controller(run.evaluation, controller)
    check_scenarios(run, scenarios, record.engine)
    table = jitted_episode_table(controller, WorldParams.from_config(run.world), GENOME,
                                 held_out_keys(run, scenarios), engine=record.engine,
                                 robot_unroll=record.robot_unroll)
    return {k: np.asarray(v) for k, v in table.items()}


def evaluate_baseline(name: str, run: RunConfig, scenarios: int | None = None,
                      **world) -> dict:
    """The JSON summary of baseline ``name`` (as ``antjax evaluate`` gives for a champion)."""
    table = baseline_table(name, run, scenarios, **world)
    return {"baseline": name, "seed": run.seed, **summarise(table, with_world(run, **world))}
