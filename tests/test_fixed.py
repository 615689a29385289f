"""The FC / PC baselines (SPEC §4): config, forward pass vs the NumPy reference, variation
invariants, protocol conformance and an evolution smoke test."""

from __future__ import annotations

import dataclasses
import functools
from types import SimpleNamespace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from antjax.config import N_INPUTS, EvaluationConfig, GAConfig, WorldConfig
from antjax.controllers.fixed import (
    QUANTUM,
    FCController,
    FixedConfig,
    FixedGenome,
    PCController,
    quantise,
)
from antjax.controllers.protocol import Controller
from antjax.evolve.checkpoint import CheckpointStore
from antjax.evolve.ga import GA
from antjax.reference import fixed as ref
from antjax.world.state import WorldParams

CFG = FixedConfig()
KINDS = {"fc": FCController(CFG, 12), "pc": PCController(CFG, 12)}
# Variation at a high rate, so that a few rounds reach far from the initial genomes.
STRESS = dataclasses.replace(CFG, p_mutation=0.3, mutation_sigma=0.5)
P, M = 256, 4  # population and robots per individual of most tests (one compile per op)


@functools.cache
def ops(c: FCController) -> SimpleNamespace:
    """The controller's methods vmapped over a population and jitted (compiled once)."""
    return SimpleNamespace(
        init=jax.jit(jax.vmap(c.init)), develop=jax.jit(jax.vmap(c.develop)),
        act=jax.jit(c.act_population), mutate=jax.jit(jax.vmap(c.mutate)),
        crossover=jax.jit(jax.vmap(c.crossover)), describe=jax.jit(jax.vmap(c.describe)))


def population(c: FCController, seed: int) -> FixedGenome:
    return ops(c).init(jax.random.split(jax.random.key(seed), P))


def np_tree(tree):
    return jax.tree_util.tree_map(np.asarray, tree)


def take(tree, i):
    return jax.tree_util.tree_map(lambda a: a[i], tree)


@pytest.fixture(scope="module", params=sorted(KINDS))
def evolved(request):
    """(controller, [population per round]) for 256 genomes over 6 rounds of random-pair
    crossover + mutation at the stress rates (round 0: initial genomes)."""
    c = dataclasses.replace(KINDS[request.param], cfg=STRESS)
    pops = [population(c, 3)]
    key = jax.random.key(4)
    for _ in range(6):
        key, k_perm, k_cross, k_mut = jax.random.split(key, 4)
        b = take(pops[-1], jax.random.permutation(k_perm, P))
        child = ops(c).crossover(jax.random.split(k_cross, P), pops[-1], b)
        pops.append(ops(c).mutate(jax.random.split(k_mut, P), child))
    return c, pops


# --- config --------------------------------------------------------------------------------

def test_config_defaults_follow_the_spec():
    assert (CFG.init_size, CFG.max_neurons, CFG.max_inputs) == ((10, 110), 110, 9)
    assert (CFG.p_mutation, CFG.mutation_sigma) == (0.025, 0.2)
    assert FixedConfig(init_size=[5, 20], max_neurons=20).init_size == (5, 20)
    hash(CFG)


@pytest.mark.parametrize("changes, field, text", [
    ({"init_size": (0, 50)}, "init_size", "[1, inf]"),
    ({"init_size": (60, 50)}, "init_size", "min <= max"),
    ({"init_size": (10, 111)}, "init_size", "max_neurons (110)"),
    ({"init_size": (10,)}, "init_size", "list of 2"),
    ({"max_neurons": 1024}, "max_neurons", "[1, 1023]"),
    ({"max_neurons": 0}, "max_neurons", "[1, 1023]"),
    ({"max_inputs": 0}, "max_inputs", "[1, inf]"),
    ({"max_inputs": 2.5}, "max_inputs", "integer"),
    ({"p_mutation": 1.5}, "p_mutation", "[0.0, 1.0]"),
    ({"mutation_sigma": -0.1}, "mutation_sigma", "[0.0, 10.0]"),
])
def test_config_rejects_bad_values_by_name(changes, field, text):
    with pytest.raises(ValueError) as err:
        FixedConfig(**changes)
    message = str(err.value)
    assert message.startswith(f"fixed.{field} = {next(iter(changes.values()))!r}")
    assert text in message


# --- forward pass --------------------------------------------------------------------------

def random_inputs(key, shape):
    """uint8 input bits, each row with its own density in [0.05, 0.95]."""
    k_p, k_b = jax.random.split(key)
    density = jax.random.uniform(k_p, shape + (1,), minval=0.05, maxval=0.95)
    return (jax.random.uniform(k_b, shape + (N_INPUTS,)) < density).astype(jnp.uint8)


def test_forward_matches_the_reference(evolved):
    c, pops = evolved
    # 2 × 256 individuals per kind (initial and after 6 rounds of variation), 4 inputs each.
    for r, pop in ((0, pops[0]), (6, pops[-1])):
        inputs = random_inputs(jax.random.key(10 + r), (P, M))
        bits = np.asarray(ops(c).act(ops(c).develop(pop), inputs))
        genomes = np_tree(pop.to_dict())
        for i in range(P):
            expect = ref.forward_many(take(genomes, i), np.asarray(inputs[i]))
            np.testing.assert_array_equal(bits[i], expect, err_msg=f"round {r} genome {i}")
        assert 0.2 < bits.mean() < 0.8  # neither all off nor all on


def test_ties_fire_and_coarse_weights_match_the_reference():
    """Weights on a coarse grid make net input == threshold common; a tie fires (step(0) = 1)."""
    c = KINDS["pc"]
    pop = population(c, 5)
    coarse = jax.tree_util.tree_map(
        lambda a: jnp.round(a * 4) / 4 if a.dtype == jnp.float32 else a, pop)
    inputs = random_inputs(jax.random.key(6), (P, M))
    bits = np.asarray(ops(c).act(ops(c).develop(coarse), inputs))
    genomes = np_tree(coarse.to_dict())
    for i in range(64):
        np.testing.assert_array_equal(bits[i], ref.forward_many(take(genomes, i),
                                                                np.asarray(inputs[i])))
    # One hand-built unit: input 0 alone with weight 0.5 against threshold 0.5 fires.
    g = take(pop, 0)
    one = jnp.zeros_like(g.m_in).at[0, 0].set(True)
    g = g.replace(size=jnp.int32(1), m_in=one, w_in=jnp.where(one, 0.5, 0.0),
                  th_hidden=jnp.zeros_like(g.th_hidden).at[0].set(0.5),
                  m_out=jnp.zeros_like(g.m_out).at[:, 0].set(True),
                  w_out=jnp.zeros_like(g.w_out).at[:, 0].set(1.0),
                  th_out=jnp.full_like(g.th_out, 1.0).at[1].set(1.0 + 1e-3))
    x = jnp.zeros((2, N_INPUTS), jnp.uint8).at[0, 0].set(1)
    out = np.asarray(jax.jit(c.act)(jax.jit(c.develop)(g), x))
    expect = np.zeros((2, 12), bool)
    expect[0] = True
    expect[0, 1] = False  # 1.0 < 1.0 + 1e-3 still after quantisation
    np.testing.assert_array_equal(out, expect)
    np.testing.assert_array_equal(out, ref.forward_many(np_tree(g.to_dict()), np.asarray(x)))


def test_quantise_is_the_reference_rounding():
    x = jax.random.uniform(jax.random.key(7), (10_000,), minval=-1, maxval=1)
    x = jnp.concatenate([x, jnp.array([0.5, -0.5, 1.5, 2.5]) * QUANTUM])  # ties to even
    np.testing.assert_array_equal(np.asarray(quantise(x)) / QUANTUM, ref.to_units(x))


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_act_any_leading_axes_and_all_population_layouts_agree(kind):
    c = KINDS[kind]
    ph = take(ops(c).develop(population(c, 8)), slice(0, 6))
    inputs = random_inputs(jax.random.key(9), (6, 3, 5))
    a = np.asarray(ops(c).act(ph, inputs))
    assert a.shape == (6, 3, 5, 12) and a.dtype == bool
    np.testing.assert_array_equal(a, np.asarray(jax.vmap(c.act)(ph, inputs)))
    np.testing.assert_array_equal(a, np.asarray(jax.jit(c.act_batched)(ph, inputs)))
    one, act = take(ph, 2), jax.jit(c.act)
    np.testing.assert_array_equal(np.asarray(act(one, inputs[2, 1, 4])), a[2, 1, 4])
    np.testing.assert_array_equal(np.asarray(act(one, inputs[2].astype(bool))), a[2])


def test_dead_units_and_missing_connections_are_irrelevant():
    c = KINDS["pc"]
    pop = population(c, 11)
    junk = jax.random.uniform(jax.random.key(12), pop.w_in.shape, minval=-1, maxval=1)
    junk_out = jax.random.uniform(jax.random.key(13), pop.w_out.shape, minval=-1, maxval=1)
    alive = jnp.arange(CFG.max_neurons) < pop.size[:, None]
    dirty = pop.replace(w_in=jnp.where(pop.m_in, pop.w_in, junk),
                        w_out=jnp.where(pop.m_out, pop.w_out, junk_out),
                        th_hidden=jnp.where(alive, pop.th_hidden, -1.0))
    inputs = random_inputs(jax.random.key(14), (P, M))
    clean_bits = np.asarray(ops(c).act(ops(c).develop(pop), inputs))
    np.testing.assert_array_equal(clean_bits, ops(c).act(ops(c).develop(dirty), inputs))


# --- variation -----------------------------------------------------------------------------

def check_invariants(c: FCController, pop: FixedGenome):
    g = np_tree(pop)
    cfg = c.cfg
    h = cfg.max_neurons
    lo, hi = cfg.init_size
    assert g.size.dtype == np.int32 and ((g.size >= lo) & (g.size <= hi)).all()
    alive = np.arange(h)[None] < g.size[:, None]  # [P, H]
    assert not g.m_in[~alive].any()
    assert not g.m_out.transpose(0, 2, 1)[~alive].any()
    assert (g.w_in[~g.m_in] == 0).all() and (g.w_out[~g.m_out] == 0).all()
    assert (g.th_hidden[~alive] == 0).all()
    for x in (g.w_in, g.w_out, g.th_hidden, g.th_out):
        assert x.dtype == np.float32 and (np.abs(x) <= 1.0).all()
    fan_in = g.m_in.sum(-1)  # [P, H]
    fan_out = g.m_out.sum(-1)  # [P, K]
    if c.partial:
        assert (fan_in <= cfg.max_inputs).all() and (fan_out <= cfg.max_inputs).all()
    else:
        assert (fan_in == np.where(alive, N_INPUTS, 0)).all()
        assert (fan_out == g.size[:, None]).all()


def test_initial_genomes(evolved):
    c, pops = evolved
    check_invariants(c, pops[0])
    g = np_tree(pops[0])
    alive = np.arange(CFG.max_neurons)[None] < g.size[:, None]
    if c.partial:  # exactly min(9, sources) connections at creation
        assert (g.m_in.sum(-1) == np.where(alive, 9, 0)).all()
        assert (g.m_out.sum(-1) == np.minimum(9, g.size)[:, None]).all()
    vals = g.w_in[g.m_in]
    assert vals.min() < -0.95 and vals.max() > 0.95 and abs(vals.mean()) < 0.05


def test_variation_keeps_the_invariants(evolved):
    c, pops = evolved
    for pop in pops[1:]:
        check_invariants(c, pop)
    # Sizes never change: a child has parent A's size (A = the genome at the same index here)
    # and mutation keeps it.
    np.testing.assert_array_equal(np.asarray(pops[-1].size), np.asarray(pops[0].size))


def test_mutation_touches_weights_and_thresholds_only(evolved):
    c, pops = evolved
    keys = jax.random.split(jax.random.key(16), P)
    out = ops(c).mutate(keys, pops[0])
    a, b = np_tree(pops[0]), np_tree(out)
    np.testing.assert_array_equal(a.size, b.size)
    np.testing.assert_array_equal(a.m_in, b.m_in)
    np.testing.assert_array_equal(a.m_out, b.m_out)
    alive = np.arange(CFG.max_neurons)[None] < a.size[:, None]
    changed = np.concatenate([(a.w_in != b.w_in)[a.m_in], (a.w_out != b.w_out)[a.m_out],
                              (a.th_hidden != b.th_hidden)[alive], (a.th_out != b.th_out).ravel()])
    assert abs(changed.mean() - STRESS.p_mutation) < 0.01  # the per-gene rate
    assert not (a.w_in != b.w_in)[~a.m_in].any() and not (a.w_out != b.w_out)[~a.m_out].any()
    assert not (a.th_hidden != b.th_hidden)[~alive].any()
    check_invariants(c, out)
    again = ops(c).mutate(keys, pops[0])
    for x, y in zip(jax.tree_util.tree_leaves(out), jax.tree_util.tree_leaves(again),
                    strict=True):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_crossover_swaps_whole_units(kind):
    c = KINDS[kind]
    n = P
    a, b = population(c, 17), population(c, 18)
    child = np_tree(ops(c).crossover(jax.random.split(jax.random.key(19), n), a, b))
    a, b = np_tree(a), np_tree(b)
    check_invariants(c, child)
    np.testing.assert_array_equal(child.size, a.size)
    from_b_hidden = from_b_out = 0
    for i in range(n):
        for j in range(int(a.size[i])):
            unit = (child.m_in[i, j], child.w_in[i, j], child.th_hidden[i, j])
            is_a = all(np.array_equal(u, v) for u, v in
                       zip(unit, (a.m_in[i, j], a.w_in[i, j], a.th_hidden[i, j]), strict=True))
            is_b = j < b.size[i] and all(np.array_equal(u, v) for u, v in zip(
                unit, (b.m_in[i, j], b.w_in[i, j], b.th_hidden[i, j]), strict=True))
            assert is_a or is_b
            from_b_hidden += is_b and not is_a
        alive = np.arange(CFG.max_neurons) < a.size[i]
        for k in range(12):
            for parent in (a, b):  # an output unit: the parent's connections into alive slots
                mask = parent.m_out[i, k] & alive if c.partial else alive
                if (np.array_equal(child.m_out[i, k], mask)
                        and np.array_equal(child.w_out[i, k], np.where(mask, parent.w_out[i, k],
                                                                       0.0))
                        and child.th_out[i, k] == parent.th_out[i, k]):
                    from_b_out += parent is b
                    break
            else:
                raise AssertionError(f"output unit {k} of child {i} is from neither parent")
    n_shared = np.minimum(a.size, b.size).sum()
    assert abs(from_b_hidden / n_shared - 0.5) < 0.05
    assert abs(from_b_out / (12 * n) - 0.5) < 0.06


def test_init_sizes_cover_the_range_uniformly():
    c = KINDS["fc"]
    sizes = np.concatenate([np.asarray(population(c, 100 + i).size) for i in range(16)])
    counts = np.bincount(sizes, minlength=111)
    assert set(np.unique(sizes)) == set(range(10, 111))
    assert counts[10:].min() > 15 and counts[10:].max() < 70  # 4096 draws, ~40.6 each
    small = FCController(FixedConfig(init_size=(3, 5), max_neurons=8, max_inputs=4), 20, True)
    g = np_tree(ops(small).init(jax.random.split(jax.random.key(21), 200)))
    assert set(np.unique(g.size)) == {3, 4, 5}
    assert (g.m_out.sum(-1) == np.minimum(4, g.size)[:, None]).all()
    assert g.w_in.shape == (200, 8, N_INPUTS) and g.w_out.shape == (200, 20, 8)


# --- protocol ------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", sorted(KINDS))
def test_protocol_and_jit(kind):
    c = KINDS[kind]
    assert isinstance(c, Controller) and c.kind == kind and c.n_behaviours == 12
    hash(c)
    pop = population(c, 22)
    g = take(pop, 0)
    d = jax.jit(c.describe)(g)
    assert set(d) >= {"neurons", "decision", "hidden", "output", "connections"}
    assert all(v.shape == () and v.dtype == jnp.int32 for v in d.values())
    assert int(d["neurons"]) == int(g.size) + 12 and int(d["decision"]) == 0
    assert int(d["hidden"]) == int(g.size) and int(d["output"]) == 12
    assert int(d["connections"]) == int(g.m_in.sum() + g.m_out.sum())
    np.testing.assert_array_equal(jax.jit(c.behaviour_order)(g), np.arange(12))
    again = ops(c).init(jax.random.split(jax.random.key(22), P)[:1])  # deterministic in key
    for x, y in zip(jax.tree_util.tree_leaves(g), jax.tree_util.tree_leaves(again),
                    strict=True):
        np.testing.assert_array_equal(x, y[0])
    sizes = ops(c).describe(pop)
    np.testing.assert_array_equal(sizes["neurons"], np.asarray(pop.size) + 12)

    @jax.jit
    def full(key):  # every method under one jit, vmapped over a population
        ks = jax.random.split(key, 4)
        pop = jax.vmap(c.init)(jax.random.split(ks[0], 8))
        pop = jax.vmap(c.crossover)(jax.random.split(ks[1], 8), pop, pop)
        pop = jax.vmap(c.mutate)(jax.random.split(ks[2], 8), pop)
        ph = jax.vmap(c.develop)(pop)
        return c.act_population(ph, random_inputs(ks[3], (8, 2, 4))), jax.vmap(c.describe)(pop)

    bits, sizes = full(jax.random.key(23))
    assert bits.shape == (8, 2, 4, 12) and sizes["neurons"].shape == (8,)


# --- evolution -----------------------------------------------------------------------------

@pytest.mark.parametrize("kind, seed", [
    ("fc", 2), pytest.param("pc", 2, marks=pytest.mark.slow)])
def test_evolution_improves(kind, seed, tmp_path):
    """12 generations of the real GA raise the best fitness well above the initial best:
    golden values, P 32, 6 scenarios, 150 steps, key 2 (measured 2026-12, CPU; they change
    with the FC arithmetic or the GA / scenario RNG streams: rerun and paste). Over seeds 0–7
    FC gained 0.02–0.24 (median ≈ 0.13)."""
    c = KINDS[kind]
    ga = GA(c, WorldParams.from_config(WorldConfig(timesteps=150)), GAConfig(population=32),
            EvaluationConfig(scenarios=6))
    state, m = jax.jit(ga.init)(jax.random.key(seed))
    first = float(m["best_fitness"])
    step = jax.jit(ga.step)
    for _ in range(12):
        state, m = step(state)
    golden = {"fc": (0.03333333879709244, 0.27222225069999695),
              "pc": (0.011, 0.261)}  # PC (slow): measured earlier to 3 decimals only
    got = (first, float(state.best_fitness))
    assert got == pytest.approx(golden[kind], abs=1e-7 if kind == "fc" else 1e-3), got
    assert int(m["best_decision"]) == 0 and 22 <= int(m["best_neurons"]) <= 122
    check_invariants(c, state.population)
    with CheckpointStore(tmp_path / "ckpt") as store:  # the GA state of FC/PC checkpoints
        store.save(12, state, {"kind": kind})
        _, restored, meta = store.restore_latest(state)
    assert meta == {"kind": kind}
    for x, y in zip(jax.tree_util.tree_leaves(state.population),
                    jax.tree_util.tree_leaves(restored.population), strict=True):
        np.testing.assert_array_equal(x, y)
