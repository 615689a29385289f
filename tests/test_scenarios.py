"""The scenario streams (``antjax.world.scenarios``): the derivations docs/decisions.md
records, training and held-out scenarios that never meet, and one episode's keys derived the
same way by ``rollout`` and by the evaluators' ``scenario_streams``."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from antjax.config import WorldConfig
from antjax.world import scenarios
from antjax.world.sim import reset, scenario_streams, step_keys
from antjax.world.state import WorldParams


def _data(keys) -> np.ndarray:
    return np.asarray(jax.random.key_data(keys))


@pytest.mark.parametrize("seed", [0, 7])
def test_the_streams_are_the_recorded_derivations(seed):
    run_key = jax.random.key(seed)
    np.testing.assert_array_equal(
        _data(scenarios.training_keys(run_key, 5)),
        _data(jax.random.split(jax.random.fold_in(run_key, 1), 5)))
    np.testing.assert_array_equal(
        _data(scenarios.held_out_keys(seed, 5)),
        _data(jax.random.split(jax.random.fold_in(run_key, 2), 5)))
    k = jax.random.key(seed + 100)
    np.testing.assert_array_equal(_data(scenarios.resampled_keys(k, 3)),
                                  _data(jax.random.split(k, 3)))


def test_training_and_held_out_scenarios_never_meet():
    train = {tuple(d) for s in range(5)
             for d in _data(scenarios.training_keys(jax.random.key(s), 1000))}
    held = {tuple(d) for s in range(5) for d in _data(scenarios.held_out_keys(s, 1000))}
    assert len(train) == len(held) == 5000 and not train & held


def test_scenario_streams_split_each_key_as_one_episode_does():
    """Start state and per-step keys of scenario i in the evaluators' batch equal those one
    episode (``rollout``) derives from key i alone."""
    params = WorldParams.from_config(WorldConfig(timesteps=12))
    keys = scenarios.training_keys(jax.random.key(3), 4)
    start, policy_keys, order_keys = scenario_streams(params, keys)
    for i in range(4):
        k_reset, k_run = scenarios.episode_keys(keys[i])
        for a, b in zip(jax.tree_util.tree_leaves(reset(params, k_reset)),
                        jax.tree_util.tree_leaves(start), strict=True):
            np.testing.assert_array_equal(np.asarray(a), np.asarray(b)[i])
        p, o = step_keys(k_run, params.timesteps)
        np.testing.assert_array_equal(_data(p), _data(policy_keys[i]))
        np.testing.assert_array_equal(_data(o), _data(order_keys[i]))
