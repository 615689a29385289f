"""JAX world: reset rules, rollout invariants, metrics, jit/no-jit equality, compile once."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from invariants import assert_rollout_invariants, assert_trees_equal

from antjax.config import WorldConfig
from antjax.reference import world as ref
from antjax.world import layout
from antjax.world.metrics import episode_metrics
from antjax.world.sensors import observe as sensors_observe
from antjax.world.sim import random_policy, reset, rollout
from antjax.world.state import WorldParams, state_dict, state_from_arrays
from antjax.world.step import step


def _params(**kw):
    return WorldParams.from_config(WorldConfig(**kw))


@pytest.mark.parametrize("n_robots", [1, 4, 16])
def test_reset_follows_placement_rules(n_robots):
    cfg = WorldConfig(n_robots=n_robots)
    params = WorldParams.from_config(cfg)
    states = state_dict(jax.jit(jax.vmap(lambda k: reset(params, k)))(
        jax.random.split(jax.random.key(0), 300)))
    dump = layout.dump_mask(cfg.width, cfg.height, cfg.dump_origin, cfg.dump_size)
    interior = np.zeros_like(dump)
    interior[1:-1, 1:-1] = True
    headings = []
    for e in range(300):
        s = {k: v[e] for k, v in states.items()}
        under = np.zeros_like(dump)
        for x, y in s["pos"]:
            block = (slice(y, y + 2), slice(x, x + 2))
            assert interior[block].all() and not dump[block].any() and not under[block].any()
            under[block] = True
        assert s["resources"].sum() == cfg.n_resources and s["resources"].max() == 1
        placed = s["resources"] > 0
        assert not (placed & (under | dump | ~interior)).any()
        assert (s["last_dropper"] == -1).all() and s["total_units"] == cfg.n_resources
        headings.extend(s["heading"])
    counts = np.bincount(headings, minlength=4) / len(headings)
    np.testing.assert_allclose(counts, 0.25, atol=0.05)


def test_reset_is_uniform_over_cells():
    """Over many resets every allowed resource cell is used about equally often."""
    cfg = WorldConfig(n_robots=1)
    params = WorldParams.from_config(cfg)
    res = np.asarray(jax.jit(jax.vmap(lambda k: reset(params, k).resources))(
        jax.random.split(jax.random.key(1), 4000))).mean(0)
    dump = layout.dump_mask(cfg.width, cfg.height, cfg.dump_origin, cfg.dump_size)
    allowed = ~dump
    allowed[[0, -1], :] = allowed[:, [0, -1]] = False
    freq = res[allowed]
    assert (res[~allowed] == 0).all()
    expected = cfg.n_resources / (allowed.sum() - 4)  # one robot covers 4 cells
    assert abs(freq.mean() - expected) < 0.01 and freq.min() > 0.5 * expected


def test_rollout_invariants_and_metrics():
    params = _params(n_robots=8, capacity=3, behaviours="primitives", timesteps=120)
    policy = random_policy(20)
    order = jnp.asarray(np.random.default_rng(0).permutation(20), jnp.int32)
    run = jax.jit(jax.vmap(lambda k: rollout(params, policy, k, order, trajectory=True)))
    final, metrics, traj = run(jax.random.split(jax.random.key(3), 16))
    traj = state_dict(traj)
    assert_rollout_invariants(traj, width=20, height=20, n_resources=30, capacity=3,
                              metrics=metrics)
    assert traj["t"][0, -1] == 120 and traj["t"][0, 0] == 0
    world = ref.world_from_config(WorldConfig(n_robots=8, capacity=3))
    for e in range(16):
        expected = ref.metrics({k: v[e, -1] for k, v in traj.items()}, world)
        for name, value in expected.items():
            np.testing.assert_allclose(np.asarray(metrics[name][e]), value, rtol=1e-6)
    assert np.asarray(metrics["attempted"]).min() > 0


def test_fitness_hand_worked():
    """3 units in the dumping area (one on each ring kind), 1 outside, 1 carried: 3 / 5."""
    params = _params(n_robots=1)
    res = np.zeros((20, 20), int)
    res[7, 7] = res[8, 8] = res[10, 10] = res[2, 2] = 1
    s = state_from_arrays(res, [[3, 15]], [0], carried=[1])
    m = episode_metrics(params, s)
    assert float(m["fitness"]) == pytest.approx(3 / 5)
    assert float(m["brigade_ratio"]) == 0 and float(m["blocked_ratio"]) == 0


@pytest.mark.slow  # ~20 s of op-by-op execution; `pytest -m slow`
def test_jit_equals_no_jit():
    params = _params(n_robots=2, timesteps=2, behaviours="primitives")
    policy = random_policy(20)
    order = jnp.arange(20)[::-1]
    key = jax.random.key(7)
    fast = jax.jit(lambda k: rollout(params, policy, k, order, trajectory=True))(key)
    with jax.disable_jit():
        slow = rollout(params, policy, key, order, trajectory=True)
    assert_trees_equal(fast, slow, "jit vs disable_jit")


def test_jit_equals_no_jit_one_step():
    """The small jit vs ``jax.disable_jit`` check of every CI run (seconds): ``observe`` and
    one ``step`` of two robots with an evolved behaviour order and a key-drawn robot order on
    a busy 10 × 10 world; the whole-rollout version is ``test_jit_equals_no_jit`` (slow)."""
    params = _params(n_robots=2, behaviours="primitives", width=10, height=10,
                     dump_origin=(3, 3), dump_size=4, n_resources=40)
    s = reset(params, jax.random.key(1))
    bits = jax.random.bernoulli(jax.random.key(2), 0.6, (2, 20))
    order = jnp.arange(20, dtype=jnp.int32)[::-1]

    def one(s, bits, key):
        return sensors_observe(params, s), step(params, s, bits, key=key, behaviour_order=order)

    fast = jax.jit(one)(s, bits, jax.random.key(3))
    with jax.disable_jit():
        slow = one(s, bits, jax.random.key(3))
    assert_trees_equal(fast, slow, "jit vs disable_jit")
    assert int(fast[1].attempted) > 0


def test_step_and_rollout_compile_once():
    params = _params(n_robots=4, timesteps=10)
    policy = random_policy(12)
    traces = {"step": 0, "rollout": 0}

    def counted_step(p, s, b, k):
        traces["step"] += 1
        return step(p, s, b, key=k)

    def counted_rollout(p, k):
        traces["rollout"] += 1
        return rollout(p, policy, k)[1]

    jstep, jroll = jax.jit(counted_step), jax.jit(counted_rollout)
    s = reset(params, jax.random.key(0))
    for i in range(5):
        bits = jax.random.bernoulli(jax.random.key(i), 0.5, (4, 12))
        s = jstep(params, s, bits, jax.random.key(100 + i))
        jroll(params, jax.random.key(i))
    # Traced arrays (layout, beacon) may change without a retrace.
    other = _params(n_robots=4, timesteps=10, partitions=16, beacon_on=False)
    jroll(other, jax.random.key(9))
    assert traces == {"step": 1, "rollout": 1}


def test_explicit_order_and_key_agree():
    """A key gives the same step as the permutation it stands for."""
    from antjax.world.step import robot_order_from

    params = _params(n_robots=4)
    s = reset(params, jax.random.key(2))
    bits = jax.random.bernoulli(jax.random.key(4), 0.6, (4, 12))
    key = jax.random.key(5)
    order = robot_order_from(key, 4)
    assert sorted(np.asarray(order).tolist()) == [0, 1, 2, 3]
    a, b = step(params, s, bits, key=key), step(params, s, bits, order=order)
    assert_trees_equal(a, b, "key vs its order")


@pytest.mark.parametrize("n", [1, 2, 5, 16])
def test_counting_argsort_is_a_stable_argsort(n):
    """The sort-free robot order is numpy's stable argsort, ties included."""
    from antjax.world.step import _argsort_small

    rng = np.random.default_rng(n)
    words = np.concatenate([rng.integers(0, 2**32, (50, n), dtype=np.uint32),
                            rng.integers(0, 3, (50, n), dtype=np.uint32)])  # many ties
    got = np.asarray(jax.jit(jax.vmap(_argsort_small))(words))
    np.testing.assert_array_equal(got, np.argsort(words, axis=1, kind="stable"))


def test_ten_thousand_worlds_step_in_one_call():
    params = _params(n_robots=4)
    keys = jax.random.split(jax.random.key(0), 10_000)
    states = jax.vmap(lambda k: reset(params, k))(keys)
    bits = jax.random.bernoulli(jax.random.key(1), 0.5, (10_000, 4, 12))
    out = jax.jit(jax.vmap(lambda s, b, k: step(params, s, b, key=k)))(states, bits, keys)
    assert out.pos.shape == (10_000, 4, 2) and int(out.t.min()) == 1


@pytest.mark.parametrize("typed", [True, False])
def test_step_keys_equal_jax_split(typed):
    """The fused Threefry in ``step_keys`` is exactly ``vmap(split)(split(key, T))``."""
    from antjax.world.sim import step_keys

    key = jax.random.key(11) if typed else jax.random.PRNGKey(11)
    data = jax.random.key_data if typed else (lambda k: k)
    expected = jax.vmap(jax.random.split)(jax.random.split(key, 37))
    for jitted in (False, True):
        fn = jax.jit(step_keys, static_argnums=1) if jitted else step_keys
        policy, order = fn(key, 37)
        np.testing.assert_array_equal(np.asarray(data(policy)), np.asarray(data(expected[:, 0])))
        np.testing.assert_array_equal(np.asarray(data(order)), np.asarray(data(expected[:, 1])))


def test_explicit_order_decides_who_moves_first():
    """Two robots facing each other across one free cell: whoever acts first takes it. An
    explicit order of any integer dtype (uint32 too) is an order, never a key."""
    params = _params(n_robots=2)
    s = state_from_arrays(np.zeros((20, 20), int), [[2, 5], [5, 5]], [1, 3])  # E, W
    bits = np.zeros((2, 12), bool)
    bits[:, 1] = True  # both move forward
    for order, want in (([0, 1], [[3, 5], [5, 5]]), ([1, 0], [[2, 5], [4, 5]])):
        for dtype in (np.int32, np.uint32, np.int64):
            out = step(params, s, bits, order=np.array(order, dtype))
            assert np.asarray(out.pos).tolist() == want, (order, dtype)
            assert int(out.blocked) == 1


def test_step_refuses_ambiguous_robot_orders():
    params = _params(n_robots=2)
    s = reset(params, jax.random.key(0))
    bits = np.zeros((2, 12), bool)
    key, order = jax.random.key(1), np.array([1, 0], np.int32)
    with pytest.raises(ValueError, match="exactly one of key= .* got both"):
        step(params, s, bits, key=key, order=order)
    with pytest.raises(ValueError, match="exactly one of key= .* got neither"):
        step(params, s, bits)
    with pytest.raises(ValueError, match="key must be a PRNG key.*order="):
        step(params, s, bits, key=order)  # an order given as a key
    with pytest.raises(ValueError, match="key must be a PRNG key"):
        step(params, s, bits, key=np.array([1, 0, 2], np.uint32))
    with pytest.raises(ValueError, match="order must be an integer array.*got a PRNG key"):
        step(params, s, bits, order=key)  # a key given as an order
    with pytest.raises(ValueError, match="permutation of 0..1.*key="):
        step(params, s, bits, order=jax.random.key_data(jax.random.key(5)))  # [0, 5]: data
    with pytest.raises(ValueError, match=r"shape \[2\]"):
        step(params, s, bits, order=np.array([0, 1, 2]))
    with pytest.raises(ValueError, match=r"integer array"):
        step(params, s, bits, order=np.array([0.0, 1.0]))
    with pytest.raises(TypeError, match="positional"):
        step(params, s, bits, key)  # the robot order is keyword-only


def test_input_layout_names_spec_6_4_indices():
    """``sensors.INPUT`` is SPEC §6.4's table, and ``observe`` puts each reading there."""
    from antjax.world import sensors

    inp = sensors.INPUT
    spec = {"V": range(0, 4), "C": range(4, 20), "S": range(20, 22), "LP": range(22, 25),
            "LD": range(25, 36), "M": range(36, 40), "BIAS": range(40, 41)}
    assert {n: range(41)[inp.span(n)] for n in inp.names()} == spec
    assert inp.names() == tuple(spec) and inp.size == 41
    params = _params(n_robots=4, partitions=4)
    s = reset(params, jax.random.key(3))
    s = state_from_arrays(np.asarray(s.resources), s.pos, s.heading,
                          memory=[[1, 0, 0, 1], [0, 1, 0, 0], [0, 0, 0, 0], [1, 1, 1, 1]])
    obs = np.asarray(sensors.observe(params, s))
    v, c = map(np.asarray, sensors.vision(params, s))
    lp, ld = map(np.asarray, sensors.light(params, s))
    for i in range(4):
        o = obs[i]
        assert o[inp.V].tolist() == v[i].tolist() and o[inp.BIAS]
        assert np.argmax(o[inp.C].reshape(4, 4), -1).tolist() == c[i].tolist()
        assert o[inp.C].sum() == 4 and o[inp.LP].sum() == 1 and o[inp.LD].sum() == 1
        assert np.argmax(o[inp.LP]) == lp[i] and np.argmax(o[inp.LD]) == ld[i]
        assert o[inp.M].tolist() == np.asarray(s.memory[i]).tolist()
