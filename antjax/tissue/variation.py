"""Variation operators of SPEC §2.6 on one genome (vmap for a population).

Every operator takes an explicit key, is jit/vmap-compatible (no Python control flow on traced
values), keeps at least one neuron and at most ``max_decision`` decision neurons, and keeps every
gene in range. A structural change with no room is a no-op.

Choices where SPEC §2.6 is silent (also in the module docs of the final report):
- Point mutation touches alive sites only (the genes of empty sites are never read).
- A resampled ``kind`` is DECISION with probability ``p_decision`` (as for a division child);
  motor→decision changes that would exceed the cap are dropped, lowest site index kept first.
- ``order``: each entry, with probability ``p_mutation``, is swapped with another uniformly
  chosen entry (swaps applied in entry order).
- ``mutate`` applies point mutation, then division (``p_grow``), then deletion (``p_shrink``).
- A division child of the parent's kind is the parent's genes after point mutation (kind kept).
- Crossover: the axis is uniform over the axes with ≥ 2 sites, the cut uniform over the
  interior planes ``1..L−1`` (sites with coordinate < cut on one side); which side comes from
  parent A is a fair coin; an offspring with no neuron is replaced by a copy of A.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from antjax.config import TissueConfig
from antjax.tissue.genome import (
    CONC_MAX,
    CONC_MIN,
    DECISION,
    HIDDEN,
    MOTOR,
    N_FN,
    SITE_FIELDS,
    Genome,
    n_decision,
    n_neurons,
    random_genes,
    select,
    site_coords,
)


def neighbours(cfg: TissueConfig) -> tuple[np.ndarray, np.ndarray]:
    """(int32[S, 26] site index, bool[S, 26] inside the lattice) of each 26-neighbourhood."""
    nx, ny, nz = cfg.lattice
    xyz = site_coords(cfg)
    offs = np.array([(dx, dy, dz) for dz in (-1, 0, 1) for dy in (-1, 0, 1) for dx in (-1, 0, 1)
                     if (dx, dy, dz) != (0, 0, 0)], np.int32)
    q = xyz[:, None, :] + offs[None]
    ok = np.all((q >= 0) & (q < np.array([nx, ny, nz])), axis=-1)
    q = np.clip(q, 0, np.array([nx, ny, nz]) - 1)
    idx = q[..., 2] * nx * ny + q[..., 1] * nx + q[..., 0]
    return idx.astype(np.int32), ok


def _pick(key: jax.Array, mask: jax.Array) -> jax.Array:
    """Uniform random index among the True entries of ``mask`` (0 when none)."""
    noise = jax.random.uniform(key, mask.shape)
    return jnp.argmax(jnp.where(mask, noise, -1.0))


def mutate_genes(key: jax.Array, genes: dict[str, jax.Array], cfg: TissueConfig,
                 n_behaviours: int, mask: jax.Array) -> dict[str, jax.Array]:
    """Point-mutate the per-element genes (all but ``alive`` and ``kind``) of sites in ``mask``.

    genes: arrays with a leading site axis [n, ...]; mask: bool[n].
    """
    p, sigma = cfg.p_mutation, cfg.mutation_sigma
    ks = iter(jax.random.split(key, 16))

    def hit(shape):
        m = mask.reshape(mask.shape + (1,) * (len(shape) - mask.ndim))
        return jax.random.bernoulli(next(ks), p, shape) & m

    def gauss(x, lo, hi):
        noisy = jnp.clip(x + sigma * jax.random.normal(next(ks), x.shape, x.dtype), lo, hi)
        return jnp.where(hit(x.shape), noisy, x)

    def resample(x, lo, hi):
        return jnp.where(hit(x.shape), jax.random.randint(next(ks), x.shape, lo, hi, x.dtype), x)

    step = jnp.where(jax.random.bernoulli(next(ks), 0.5, genes["radius"].shape), 1, -1)
    radius = jnp.where(hit(genes["radius"].shape),
                       jnp.clip(genes["radius"] + step, 0, cfg.max_radius), genes["radius"])
    return {
        **genes,
        "theta": gauss(genes["theta"], -1.0, 1.0),
        "w": gauss(genes["w"], -1.0, 1.0),
        "u": gauss(genes["u"], -1.0, 1.0),
        "conc": gauss(genes["conc"], CONC_MIN, CONC_MAX),
        "fn": resample(genes["fn"], 0, N_FN),
        "tag": resample(genes["tag"], HIDDEN, n_behaviours),
        "radius": radius.astype(jnp.int32),
    }


def _mutate_kind(key: jax.Array, g: Genome, cfg: TissueConfig) -> jax.Array:
    """int32[S]: kinds after resampling, within the decision cap."""
    k_hit, k_new = jax.random.split(key)
    hit = jax.random.bernoulli(k_hit, cfg.p_mutation, g.kind.shape) & g.alive
    to_dec = jax.random.bernoulli(k_new, cfg.p_decision, g.kind.shape)
    demote = hit & (g.kind == DECISION) & ~to_dec
    promote = hit & (g.kind == MOTOR) & to_dec
    room = cfg.max_decision - (n_decision(g) - jnp.sum(demote, dtype=jnp.int32))
    promote = promote & (jnp.cumsum(promote, dtype=jnp.int32) <= room)
    return jnp.where(demote, MOTOR, jnp.where(promote, DECISION, g.kind)).astype(jnp.int32)


def swap_order(key: jax.Array, order: jax.Array, p: float) -> jax.Array:
    """Each entry, with probability ``p``, swaps with another uniformly chosen entry."""
    k = order.shape[-1]
    if k < 2:
        return order
    k_hit, k_off = jax.random.split(key)
    hits = jax.random.bernoulli(k_hit, p, (k,))
    partner = (jnp.arange(k) + jax.random.randint(k_off, (k,), 1, k)) % k

    def body(i, o):
        j = partner[i]
        swapped = o.at[i].set(o[j]).at[j].set(o[i])
        return jnp.where(hits[i], swapped, o)

    return jax.lax.fori_loop(0, k, body, order)


def point_mutate(key: jax.Array, g: Genome, cfg: TissueConfig,
                 mutate_order: bool = True) -> Genome:
    """Point mutation of every gene of every alive neuron, plus the ``order`` swap."""
    k_genes, k_kind, k_order = jax.random.split(key, 3)
    genes = {f: getattr(g, f) for f in SITE_FIELDS if f != "alive"}
    genes = mutate_genes(k_genes, genes, cfg, g.n_behaviours, g.alive)
    genes["kind"] = _mutate_kind(k_kind, g, cfg)
    order = swap_order(k_order, g.order, cfg.p_mutation) if mutate_order else g.order
    return g.replace(order=order, **genes)


def divide(key: jax.Array, g: Genome, cfg: TissueConfig) -> Genome:
    """Cell division: a random neuron places a child in a random empty 26-neighbour.

    The child is DECISION with probability ``p_decision`` while under the cap, else MOTOR; a
    child of the parent's kind is a point-mutated copy, one of the other kind gets fresh genes.
    No empty neighbour: no-op.
    """
    k_par, k_site, k_kind, k_mut, k_fresh = jax.random.split(key, 5)
    nb_idx, nb_ok = (jnp.asarray(a) for a in neighbours(cfg))
    parent = _pick(k_par, g.alive)
    nb, ok = nb_idx[parent], nb_ok[parent]
    empty = ok & ~g.alive[nb]
    room = jnp.any(empty)
    child = nb[_pick(k_site, empty)]
    want_dec = jax.random.bernoulli(k_kind, cfg.p_decision) & (n_decision(g) < cfg.max_decision)
    kind = jnp.where(want_dec, DECISION, MOTOR).astype(jnp.int32)
    names = [f for f in SITE_FIELDS if f not in ("alive", "kind")]
    parent_genes = {f: getattr(g, f)[parent][None] for f in names}
    copy = mutate_genes(k_mut, parent_genes, cfg, g.n_behaviours, jnp.ones((1,), bool))
    fresh = random_genes(k_fresh, cfg, g.n_behaviours, 1)
    same = kind == g.kind[parent]
    changes = {}
    for f in names:
        new = jnp.where(same, copy[f][0], fresh[f][0])
        old = getattr(g, f)
        changes[f] = old.at[child].set(jnp.where(room, new, old[child]))
    changes["kind"] = g.kind.at[child].set(jnp.where(room, kind, g.kind[child]))
    changes["alive"] = g.alive.at[child].set(g.alive[child] | room)
    return g.replace(**changes)


def delete(key: jax.Array, g: Genome) -> Genome:
    """Deletion: a random neuron becomes empty, unless it is the last one."""
    victim = _pick(key, g.alive)
    keep = n_neurons(g) <= 1
    return g.replace(alive=g.alive.at[victim].set(g.alive[victim] & keep))


def mutate(key: jax.Array, g: Genome, cfg: TissueConfig, mutate_order: bool = True) -> Genome:
    """Point mutation, then division with ``p_grow``, then deletion with ``p_shrink``."""
    k_pm, k_grow, k_div, k_shrink, k_del = jax.random.split(key, 5)
    g = point_mutate(k_pm, g, cfg, mutate_order)
    g = select(jax.random.bernoulli(k_grow, cfg.p_grow), divide(k_div, g, cfg), g)
    return select(jax.random.bernoulli(k_shrink, cfg.p_shrink), delete(k_del, g), g)


def repair_decision_cap(g: Genome, cfg: TissueConfig) -> Genome:
    """Empty the decision neurons beyond ``max_decision``, highest site index first."""
    dec = g.alive & (g.kind == DECISION)
    excess = dec & (jnp.cumsum(dec, dtype=jnp.int32) > cfg.max_decision)
    return g.replace(alive=g.alive & ~excess)


def crossover_mask(key: jax.Array, cfg: TissueConfig) -> jax.Array:
    """bool[S]: the sites an offspring takes from parent A (one side of a random cut plane)."""
    axes = [i for i, n in enumerate(cfg.lattice) if n >= 2]
    k_axis, k_cut, k_side = jax.random.split(key, 3)
    which = jax.random.randint(k_axis, (), 0, len(axes))
    axis = jnp.asarray(axes, jnp.int32)[which]
    length = jnp.asarray([cfg.lattice[a] for a in axes], jnp.int32)[which]
    cut = jax.random.randint(k_cut, (), 1, length)
    coord = jnp.asarray(site_coords(cfg))[:, axis]
    return (coord < cut) ^ jax.random.bernoulli(k_side)


def crossover(key: jax.Array, a: Genome, b: Genome, cfg: TissueConfig) -> Genome:
    """Cut-plane crossover: sites from A on one side, from B on the other, ``order`` from A,
    then the decision-cap repair. An empty offspring becomes a copy of A."""
    from_a = crossover_mask(key, cfg)

    def take(x, y):
        m = from_a.reshape(from_a.shape + (1,) * (x.ndim - 1))
        return jnp.where(m, x, y)

    fields = {f: take(getattr(a, f), getattr(b, f)) for f in SITE_FIELDS}
    child = a.replace(**fields)
    child = select(n_neurons(child) > 0, child, a)
    return repair_decision_cap(child, cfg)
