"""The native engine's memo tables (input mask → behaviour mask per work unit) never change a
result: episode totals with the table on, off and forced to overflow are identical for every
controller kind, and the statistics count what the kernels did."""

from __future__ import annotations

import dataclasses

import jax
import numpy as np
import pytest
from test_neat import grown_genomes

from antjax.config import load_run
from antjax.controllers import neat as nj
from antjax.encoding import ATTEMPTED as ATTEMPTED_COUNTER
from antjax.engine import native
from antjax.evolve.registry import make_controller
from antjax.world.sim import scenario_streams
from antjax.world.state import WorldParams

ATTEMPTED = 1 + ATTEMPTED_COUNTER  # its column in the counts (after the units inside)
SHORT = ["world.timesteps=40", "world.n_resources=40"]
CASES = {
    "ant-basis": ["world.n_robots=4"],
    "ant-primitives": ["world.behaviours=\"primitives\"", "world.n_robots=8"],
    "fc": ["controller=\"fc\"", "world.n_robots=4"],
    "pc": ["controller=\"pc\"", "world.n_robots=2"],
    "cues": ["cues.evolve=true", "world.n_robots=4"],
    "neat": ["world.n_robots=4"],
}


def _inputs(case, population=6, scenarios=5):
    """(params, worlds, phenotypes, behaviour orders, start states, order keys, K) as the
    evaluator prepares them for the native engine."""
    run = load_run(None, SHORT + CASES[case])
    params = WorldParams.from_config(run.world)
    if case == "neat":
        config, genomes = grown_genomes(12, population, rounds=20, seed=3)
        controller, genomes = nj.NEATController(12), nj.pack(genomes, config)
    else:
        controller = make_controller(run)
        genomes = jax.jit(jax.vmap(controller.init))(
            jax.random.split(jax.random.key(3), population))
    worlds = (jax.vmap(lambda g: controller.world(params, g))(genomes)
              if controller.has_own_world else params)
    start, _, order_keys = scenario_streams(params, jax.random.split(jax.random.key(4),
                                                                     scenarios))
    return (params, worlds, controller, jax.vmap(controller.develop)(genomes),
            jax.vmap(controller.behaviour_order)(genomes), start, order_keys)


@pytest.mark.parametrize("case", sorted(CASES))
def test_counts_are_the_same_with_the_table_on_off_and_overflowing(case):
    inputs = _inputs(case)
    runs = {bits: native.host_run(*inputs, table_bits=bits) for bits in (12, 0, 1)}
    for bits in (0, 1):
        np.testing.assert_array_equal(runs[bits].counts, runs[12].counts, err_msg=str(bits))
    use = {bits: native.memo_use(run) for bits, run in runs.items()}
    p, s = runs[12].counts.shape[:2]
    steps = p * s * inputs[0].n_robots * inputs[0].timesteps
    assert all(u["control_steps"] == steps for u in use.values())
    assert use[0]["computed"] == steps  # no table: every control step computed
    # two slots hold at most two inputs per unit: far more computed than with 4096 slots
    assert use[1]["computed"] > use[12]["computed"] > 0
    assert runs[12].counts[..., ATTEMPTED].mean() > 5  # the controllers act


def test_a_team_that_stands_still_repeats_its_inputs():
    """A controller that never triggers a behaviour sees the same inputs every step: per
    individual the kernels compute each distinct input once, and the rest are hits."""
    params, worlds, controller, ph, orders, start, keys = _inputs("fc")
    still = dataclasses.replace(ph, th_out=ph.th_out + 1000.0)  # no output ever fires
    run = native.host_run(params, worlds, controller, still, orders, start, keys)
    use = native.memo_use(run)
    p, s = run.counts.shape[:2]
    assert np.all(run.counts[..., ATTEMPTED] == 0)  # nobody moved
    assert use["computed"] <= p * s * params.n_robots  # at most one input per robot
    assert use["hit_rate"] >= 1 - 1 / params.timesteps  # one computed step per robot


def test_table_size_is_checked():
    with pytest.raises(ValueError, match=r"table_bits = 25 is not allowed: must be in 0\.\.24"):
        native.host_run(*_inputs("ant-basis", 1, 1), table_bits=25)
