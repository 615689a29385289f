"""Property tests of the genome operators (SPEC §2.5, §2.6) over many random keys, and golden
values for one seeded genome and input."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from xla_compile import OPTIMISED

from antjax.config import N_INPUTS, TissueConfig
from antjax.draws import uniforms
from antjax.tissue import forward, variation
from antjax.tissue.develop import develop
from antjax.tissue.genome import (
    DECISION,
    MOTOR,
    Genome,
    n_decision,
    n_neurons,
    seed_genome,
    seed_mask,
    site_coords,
)
from antjax.tissue.init import init_genome

CFG = TissueConfig()
S = CFG.n_sites
K = 12
N_KEYS = 200
tmap = jax.tree_util.tree_map


def keys(seed: int, n: int = N_KEYS) -> jax.Array:
    return jax.random.split(jax.random.key(seed), n)


def as_np(g: Genome) -> dict[str, np.ndarray]:
    return {k: np.asarray(v) for k, v in g.to_dict().items()}


def check_invariants(g: Genome, cfg: TissueConfig = CFG, k: int = K) -> None:
    """Every invariant of a population of genomes (leading axis)."""
    a = as_np(g)
    n_sites = cfg.n_sites
    shapes = dict(alive=(n_sites,), kind=(n_sites,), fn=(n_sites,), theta=(n_sites, 2),
                  w=(n_sites, 9), u=(n_sites, N_INPUTS), conc=(n_sites,), radius=(n_sites,),
                  tag=(n_sites,), order=(k,))
    for name, shape in shapes.items():
        assert a[name].shape[1:] == shape, name
    assert a["alive"].dtype == bool
    for name in ("kind", "fn", "radius", "tag", "order"):
        assert a[name].dtype == np.int32, name
    for name in ("theta", "w", "u", "conc"):
        assert a[name].dtype == np.float32, name
    count = a["alive"].sum(-1)
    assert (count >= 1).all() and (count <= n_sites).all()
    assert ((a["alive"] & (a["kind"] == DECISION)).sum(-1) <= cfg.max_decision).all()
    assert np.isin(a["kind"], (MOTOR, DECISION)).all()
    assert ((a["fn"] >= 0) & (a["fn"] <= 3)).all()
    for name in ("theta", "w", "u"):
        assert ((a[name] >= -1) & (a[name] <= 1)).all(), name
    assert ((a["conc"] >= 2 / 128) & (a["conc"] <= 1)).all()
    for name in ("theta", "w", "u", "conc"):  # SPEC §6.8: multiples of 1/128, every site
        units = a[name] * 128
        assert (units == np.round(units)).all(), name
    assert ((a["radius"] >= 0) & (a["radius"] <= cfg.max_radius)).all()
    assert ((a["tag"] >= -1) & (a["tag"] < k)).all()
    assert (np.sort(a["order"], axis=-1) == np.arange(k)).all()


# run-bound (each genome's initial growth): optimised, 7 s to run at XLA level 0
_init = jax.jit(jax.vmap(lambda key: init_genome(key, CFG, K)), compiler_options=OPTIMISED)


@pytest.fixture(scope="module")
def population() -> Genome:
    return _init(keys(0))


def test_seed_culture():
    g = as_np(jax.jit(lambda key: seed_genome(key, CFG, K))(jax.random.key(1)))
    assert g["alive"].sum() == 18
    np.testing.assert_array_equal(g["alive"], seed_mask(CFG))
    xyz = site_coords(CFG)[g["alive"]]
    assert set(xyz[:, 0]) == {2, 3, 4} and set(xyz[:, 1]) == set(range(1, 7))
    assert set(xyz[:, 2]) == {0}
    assert (g["kind"][g["alive"]] == MOTOR).all()
    assert g["tag"][g["alive"]].tolist() == [i % K for i in range(18)]


def test_init_invariants_and_size_range(population):
    check_invariants(population)
    more = _init(keys(1, 400))
    check_invariants(more)
    sizes = np.concatenate([np.asarray(n_neurons(population)), np.asarray(n_neurons(more))])
    lo, hi = CFG.init_size
    assert sizes.min() >= lo and sizes.max() <= hi
    assert sizes.min() <= lo + 2 and sizes.max() >= hi - 2
    assert len(np.unique(sizes)) > 80  # the whole range is covered, not a few sizes
    assert (np.asarray(population.order) == np.arange(K)).all()
    # initial float genes are drawn from every grid value (SPEC §6.8), about equally often (the
    # ends too; loose bounds: division copies genes, so the samples are not independent)
    for name, lo, hi in (("u", -128, 128), ("conc", 2, 128)):
        k, count = np.unique(np.asarray(getattr(population, name)) * 128, return_counts=True)
        np.testing.assert_array_equal(k, np.arange(lo, hi + 1))
        assert count.min() > 0.65 * count.mean() and count.max() < 1.35 * count.mean(), name


def test_random_order_init():
    g = jax.jit(jax.vmap(lambda key: init_genome(key, CFG, 20, random_order=True)))(keys(2, 20))
    check_invariants(g, k=20)
    assert len({tuple(o) for o in np.asarray(g.order).tolist()}) > 1


@pytest.mark.parametrize("op", ["point_mutate", "divide", "delete", "mutate"])
def test_unary_operators_keep_invariants(population, op):
    fns = {
        "point_mutate": lambda key, g: variation.point_mutate(key, g, CFG),
        "divide": lambda key, g: variation.divide(key, g, CFG),
        "delete": variation.delete,
        "mutate": lambda key, g: variation.mutate(key, g, CFG),
    }
    out = jax.jit(jax.vmap(fns[op]))(keys(3), population)
    check_invariants(out)
    before, after = np.asarray(n_neurons(population)), np.asarray(n_neurons(out))
    if op == "divide":
        assert ((after == before) | (after == before + 1)).all() and (after > before).mean() > 0.9
        # the new neuron sits in the 26-neighbourhood of an old one
        new = np.asarray(out.alive & ~population.alive)
        xyz = site_coords(CFG)
        for i in np.nonzero(new.any(-1))[0][:20]:
            child = xyz[new[i]][0]
            old = xyz[np.asarray(population.alive[i])]
            assert (np.abs(old - child).max(-1) == 1).any()
    if op == "delete":
        assert (after == before - 1).all()
    if op == "point_mutate":
        np.testing.assert_array_equal(out.alive, population.alive)


def test_crossover_takes_each_site_from_exactly_one_parent(population):
    a = population
    b = tmap(lambda x: jnp.roll(x, 1, axis=0), population)
    child = jax.jit(jax.vmap(lambda key, x, y: variation.crossover(key, x, y, CFG)))(keys(4), a, b)
    check_invariants(child)
    ca, cb, cc = as_np(a), as_np(b), as_np(child)
    np.testing.assert_array_equal(cc["order"], ca["order"])
    genes = ("kind", "fn", "theta", "w", "u", "conc", "radius", "tag")

    def same(x, y):
        return np.all((x == y).reshape(N_KEYS, S, -1), axis=-1)

    from_a = np.all([same(cc[f], ca[f]) for f in genes], axis=0)
    from_b = np.all([same(cc[f], cb[f]) for f in genes], axis=0)
    assert (from_a | from_b).all()
    xyz = site_coords(CFG)
    for i in range(N_KEYS):
        takes_a = from_a[i] & ~from_b[i]
        takes_b = from_b[i] & ~from_a[i]
        if not cc["alive"][i].any() or not (takes_a.any() and takes_b.any()):
            continue
        # a cut plane separates the sites taken from A and from B
        assert any(xyz[takes_a, ax].max() < xyz[takes_b, ax].min()
                   or xyz[takes_b, ax].max() < xyz[takes_a, ax].min() for ax in range(3))
        src = np.where(takes_a, ca["alive"][i], cb["alive"][i])
        assert not (cc["alive"][i] & ~src & (takes_a | takes_b)).any()  # repair only removes


def test_crossover_repairs_the_decision_cap():
    base = tmap(lambda x: x[0], _init(keys(5, 1)))
    kind = np.zeros(S, np.int32)
    kind[np.arange(0, S, 4)] = DECISION  # 48 decision sites spread over the lattice
    full = base.replace(alive=jnp.ones(S, bool), kind=jnp.asarray(kind))
    cross = jax.jit(jax.vmap(lambda key: variation.crossover(key, full, full, CFG)))
    child = cross(keys(6, 50))
    check_invariants(child)
    dec = np.asarray(child.alive & (child.kind == DECISION))
    assert (dec.sum(-1) == CFG.max_decision).all()
    kept = np.nonzero(dec[0])[0]
    np.testing.assert_array_equal(kept, np.arange(0, S, 4)[:CFG.max_decision])  # lowest kept
    assert np.asarray(child.alive)[:, kind == MOTOR].all()


def test_no_room_is_a_no_op(population):
    g = tmap(lambda x: x[0], population)
    full = g.replace(alive=jnp.ones(S, bool))
    grown = jax.jit(jax.vmap(lambda key: variation.divide(key, full, CFG)))(keys(7, 20))
    for name, value in full.to_dict().items():
        np.testing.assert_array_equal(getattr(grown, name), np.broadcast_to(value, (20,) +
                                                                           value.shape))
    single = g.replace(alive=jnp.zeros(S, bool).at[5].set(True))
    shrunk = jax.jit(jax.vmap(lambda key: variation.delete(key, single)))(keys(8, 20))
    assert (np.asarray(n_neurons(shrunk)) == 1).all()


def _repeat(cfg: TissueConfig, steps: int, pop: Genome) -> Genome:
    n = pop.alive.shape[0]

    def body(g, key):
        return jax.vmap(lambda kk, gg: variation.mutate(kk, gg, cfg))(
            jax.random.split(key, n), g), None

    out, _ = jax.jit(lambda g: jax.lax.scan(body, g, keys(9, steps)),
                     compiler_options=OPTIMISED)(pop)  # run-bound: optimised
    return out


def test_growth_to_capacity_and_shrink_to_one(population):
    grow = dataclasses.replace(CFG, p_grow=1.0, p_shrink=0.0, p_decision=0.5)
    big = _repeat(grow, 200, tmap(lambda x: x[:40], population))
    check_invariants(big)
    assert np.asarray(n_neurons(big)).max() >= 150
    assert (np.asarray(n_decision(big)) == CFG.max_decision).mean() > 0.9
    shrink = dataclasses.replace(CFG, p_grow=0.0, p_shrink=1.0)
    small = _repeat(shrink, 200, big)
    check_invariants(small)
    assert (np.asarray(n_neurons(small)) == 1).all()


def test_heavy_point_mutation_stays_in_range(population):
    heavy = dataclasses.replace(CFG, p_mutation=1.0, mutation_sigma=10.0, p_decision=1.0)
    out = jax.jit(jax.vmap(lambda key, g: variation.point_mutate(key, g, heavy)))(keys(10),
                                                                                   population)
    check_invariants(out)
    want = np.minimum(CFG.max_decision, np.asarray(n_neurons(population)))
    np.testing.assert_array_equal(n_decision(out), want)  # every kind resampled, capped
    a = as_np(out)
    assert (np.abs(a["w"][a["alive"]]) == 1).mean() > 0.5  # σ = 10 noise is clipped
    # order swaps keep a permutation; order untouched when not evolved
    fixed = jax.jit(jax.vmap(lambda key, g: variation.mutate(key, g, heavy, mutate_order=False)))
    np.testing.assert_array_equal(fixed(keys(11), population).order, population.order)
    assert (a["order"] != np.arange(K)).any()


PER_NEURON = dataclasses.replace(CFG, mutation_unit="neuron", p_mutation=0.5)
GENE_FIELDS = ("theta", "w", "u", "conc", "fn", "tag", "radius")


def test_per_neuron_mutation_mutates_every_gene_of_the_hit_neurons_only(population):
    """Hand-made draws: every element draw would hit (0 < p), the per-neuron draw hits two
    alive sites. The two take every gene of the all-elements mutation made from the same
    draws with the per-element rate; every other site keeps its genes."""
    g = tmap(lambda x: x[0], population)
    d = uniforms(jax.random.key(5), variation.point_mutation_draws(PER_NEURON, K))
    d = {k: (jnp.zeros_like(v) if k.startswith("hit_") else v) for k, v in d.items()}
    alive = np.nonzero(np.asarray(g.alive))[0]
    hit = np.zeros(S, bool)
    hit[alive[[0, len(alive) // 2]]] = True
    d["hit_site"] = jnp.where(jnp.asarray(hit), 0.0, 1.0).astype(jnp.float32)
    ours = variation.point_mutate_from(d, g, PER_NEURON, mutate_order=False)
    every = variation.point_mutate_from(d, g, dataclasses.replace(PER_NEURON, mutation_unit="gene"),
                                        mutate_order=False)
    for name in GENE_FIELDS:
        got, want, old = (np.asarray(getattr(x, name)) for x in (ours, every, g))
        np.testing.assert_array_equal(got[hit], want[hit], err_msg=name)
        np.testing.assert_array_equal(got[~hit], old[~hit], err_msg=name)
    np.testing.assert_array_equal(np.asarray(ours.kind)[~hit], np.asarray(g.kind)[~hit])
    changed = np.stack([np.any(np.asarray(getattr(ours, f) != getattr(g, f)).reshape(S, -1), 1)
                        for f in ("theta", "w", "u")]).any(0)
    assert changed[hit].all()  # the noise moved them (σ 0.2 on the 1/128 grid)


def test_the_rate_is_per_neuron_or_per_gene_element(population):
    """At p = 0.3 per neuron about 30 % of the alive neurons change, each in most of its
    elements; per gene element nearly every neuron changes, in about 30 % of its elements."""
    def changes(cfg):
        out = jax.jit(jax.vmap(lambda key, gg: variation.point_mutate(key, gg, cfg)))(
            keys(12), population)
        alive = np.asarray(population.alive)
        u = np.asarray(out.u != population.u)[alive]  # [alive sites, 41]
        return u.any(-1).mean(), u[u.any(-1)].mean()
    neuron_sites, neuron_elements = changes(dataclasses.replace(PER_NEURON, p_mutation=0.3))
    gene_sites, gene_elements = changes(dataclasses.replace(CFG, p_mutation=0.3))
    assert abs(neuron_sites - 0.3) < 0.02 and neuron_elements > 0.8
    assert gene_sites > 0.99 and abs(gene_elements - 0.3) < 0.05
    heavy = jax.jit(jax.vmap(lambda key, gg: variation.mutate(key, gg, PER_NEURON)))
    check_invariants(heavy(keys(13), population))


def test_golden_values():
    """Pinned numbers for one seeded genome and input (update only on purpose; SPEC §6.8's grid
    changed w_sum −8.008 → −8.086 and conc_sum 35.944 → 36.219, nothing else)."""
    g = jax.jit(lambda key: init_genome(key, CFG, K))(jax.random.key(42))
    inputs = jnp.zeros(N_INPUTS, bool).at[jnp.array([1, 6, 9, 21, 23, 31, 37, 40])].set(True)
    a = as_np(g)
    bits, active = jax.jit(lambda gg, s: forward.control_step(develop(gg, CFG), s))(g, inputs)
    got = dict(
        neurons=int(a["alive"].sum()), decision=int(n_decision(g)),
        alive_sites=np.nonzero(a["alive"])[0][:8].tolist(),
        w_sum=round(float(a["w"][a["alive"]].sum(dtype=np.float64)), 3),
        conc_sum=round(float(a["conc"][a["alive"]].sum(dtype=np.float64)), 3),
        bits=np.nonzero(np.asarray(bits))[0].tolist(),
        active=np.nonzero(np.asarray(active))[0].tolist(),
    )
    assert got == GOLDEN


GOLDEN = {"neurons": 83, "decision": 16, "alive_sites": [10, 11, 12, 18, 19, 20, 26, 27],
          "w_sum": -8.086, "conc_sum": 36.219, "bits": [1, 4], "active": [11, 19, 75]}
