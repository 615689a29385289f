"""The shared assertions of tests/invariants.py catch what they promise to catch."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from invariants import assert_rollout_invariants, assert_trees_equal


def _traj(**change):
    res = np.zeros((2, 10, 10), int)  # [T + 1, H, W]
    res[:, 3, 3] = 2
    t = {"resources": res, "carried": np.array([[1, 0], [1, 0]]),
         "pos": np.array([[[1, 1], [5, 5]], [[2, 1], [5, 6]]]),
         "total_units": np.array([3, 3]), "load_from": np.array([[4, -1], [4, -1]]),
         "relay_load": np.array([[0, 0], [1, 0]]), "relayed": np.array([0, 1]),
         "handoffs": np.array([1, 1]), "delivered": np.array([0, 1])}
    return t | change


def test_rollout_invariants_accept_a_valid_trajectory():
    assert_rollout_invariants(_traj(), width=10, height=10, n_resources=3, capacity=1,
                              metrics={"fitness": np.array([0.5]), "handoffs": np.array([2])})


@pytest.mark.parametrize("change, message", [
    ({"carried": np.array([[1, 0], [0, 0]])}, r"units not conserved at state \(1,\)"),
    ({"pos": np.array([[[1, 1], [5, 5]], [[2, 1], [3, 2]]])}, "robots overlap"),
    ({"pos": np.array([[[1, 1], [5, 5]], [[2, 1], [9, 5]]])}, "outside the grid"),
    ({"carried": np.array([[2, -1], [1, 0]])}, "negative load"),
    ({"relay_load": np.array([[0, 0], [2, 0]])}, r"relay load outside \[0, load\] at \(1, 0\)"),
    ({"relay_load": np.array([[0, 0], [1, 1]])}, "relay load outside"),
    ({"load_from": np.array([[4, 3], [4, -1]])}, "an empty robot keeps a load origin"),
    ({"relayed": np.array([0, 2])}, r"more relayed units than handoffs at state \(1,\)"),
    ({"delivered": np.array([0, 0])}, "more relayed units than delivered"),
])
def test_rollout_invariants_catch_violations(change, message):
    with pytest.raises(AssertionError, match=message):
        assert_rollout_invariants(_traj(**change), width=10, height=10)


def test_rollout_invariants_check_capacity_and_metrics():
    with pytest.raises(AssertionError, match="over capacity"):
        assert_rollout_invariants(_traj(carried=np.array([[1, 0], [0, 1]])), width=10,
                                  height=10, capacity=0)
    with pytest.raises(AssertionError, match="metric fitness not finite"):
        assert_rollout_invariants(_traj(), width=10, height=10,
                                  metrics={"fitness": np.array([np.nan])})
    with pytest.raises(AssertionError, match="fitness above 1"):
        assert_rollout_invariants(_traj(), width=10, height=10,
                                  metrics={"fitness": np.array([1.5])})


def test_trees_equal_names_the_first_differing_leaf():
    a = {"pop": {"w": jnp.zeros((2, 3)), "alive": jnp.ones(4, bool)}, "key": jax.random.key(1)}
    assert_trees_equal(a, jax.tree_util.tree_map(lambda x: x, a))
    b = {**a, "pop": {**a["pop"], "w": a["pop"]["w"].at[1, 2].set(1.0)}}
    with pytest.raises(AssertionError, match=r"leaf \['pop'\]\['w'\] differs first at index "
                                             r"\(1, 2\): 0\.0 vs 1\.0"):
        assert_trees_equal(a, b)
    with pytest.raises(AssertionError, match=r"leaf \['key'\]"):
        assert_trees_equal(a, {**a, "key": jax.random.key(2)})
    with pytest.raises(AssertionError, match=r"float32\[2, 3\] vs int32\[2, 3\]"):
        assert_trees_equal(a, {**a, "pop": {**a["pop"], "w": jnp.zeros((2, 3), jnp.int32)}})
    with pytest.raises(AssertionError, match="structures differ"):
        assert_trees_equal(a, {"pop": a["pop"]})
    nan = jnp.array([np.nan, 1.0])
    assert_trees_equal(nan, nan)  # bit for bit: a NaN equals itself
    with pytest.raises(AssertionError, match="differs"):
        assert_trees_equal(jnp.array([0.0]), jnp.array([-0.0]))
