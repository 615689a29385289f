"""Variation operators of SPEC §2.6 on one genome (vmap for a population).

Every operator takes an explicit key, is jit/vmap-compatible (no Python control flow on traced
values), keeps at least one neuron and at most ``max_decision`` decision neurons, and keeps every
gene in range and every float gene on the 1/128 grid of SPEC §6.8: a point mutation adds the
Gaussian noise, clips to the range and rounds to the nearest grid value, ties to even
(``genome.to_grid``); fresh genes are drawn on the grid; crossover and division copy genes. A
structural change with no room is a no-op. All randomness of one call comes from one PRNG draw
(``antjax.draws.uniforms``); the ``*_from`` forms take those draws (``*_draws`` gives their
shapes) so composite operators and loops draw once.

Choices where SPEC §2.6 is silent:
- Point mutation touches alive sites only (the genes of empty sites are never read).
- ``mutation_unit = "neuron"`` (the other reading of the paper's p_m, docs/decisions.md):
  each alive neuron is hit with probability ``p_mutation`` and every gene element of a hit
  neuron, its ``kind`` included, mutates as above; ``order`` keeps its per-entry swaps.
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

from antjax.config import NEURON, TissueConfig
from antjax.draws import normal_u, prefixed, randint_u, uniforms, unprefixed
from antjax.tissue.genome import (
    DECISION,
    GRID_UNITS,
    HIDDEN,
    MOTOR,
    N_FN,
    SITE_FIELDS,
    Genome,
    gene_draws,
    n_decision,
    n_neurons,
    random_genes_from,
    select,
    site_coords,
    to_grid,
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


def _pick(u: jax.Array, mask: jax.Array) -> jax.Array:
    """Uniform random index among the True entries of ``mask`` (0 when none); u uniforms."""
    return jnp.argmax(jnp.where(mask, u, -1.0))


_PER_ELEMENT = ("theta", "w", "u", "conc", "fn", "tag", "radius")


def gene_mutation_draws(n: int, cfg: TissueConfig) -> dict[str, tuple[int, ...]]:
    """The uniforms ``mutate_genes_from`` needs for ``n`` sites: a hit and a value per gene
    element, and per site a hit when the rate is per neuron."""
    shapes = gene_draws(n)
    per_site = {"hit_site": (n,)} if cfg.mutation_unit == NEURON else {}
    return {**prefixed("hit_", shapes), **prefixed("val_", shapes), **per_site}


def _hits(d: dict[str, jax.Array], name: str, cfg: TissueConfig) -> jax.Array:
    """bool[n, ...] (or bool[n] per site): which of gene ``name``'s elements mutate, by the
    rate's unit — each element on its own, or every element of a hit neuron."""
    if cfg.mutation_unit == NEURON:
        return d["hit_site"] < cfg.p_mutation
    return d["hit_" + name] < cfg.p_mutation


def mutate_genes_from(d: dict[str, jax.Array], genes: dict[str, jax.Array], cfg: TissueConfig,
                      n_behaviours: int, mask: jax.Array) -> dict[str, jax.Array]:
    """Point-mutate the per-element genes (all but ``alive`` and ``kind``) of sites in ``mask``.

    genes: arrays with a leading site axis [n, ...]; mask: bool[n]; d: ``gene_mutation_draws``.
    """
    out = dict(genes)
    for name in _PER_ELEMENT:
        x, val = genes[name], d["val_" + name]
        hit = _hits(d, name, cfg)
        hit = hit.reshape(hit.shape + (1,) * (x.ndim - hit.ndim)) & mask.reshape(
            mask.shape + (1,) * (x.ndim - 1))
        if name in GRID_UNITS:
            new = to_grid(x + cfg.mutation_sigma * normal_u(val), name)
        elif name == "fn":
            new = randint_u(val, 0, N_FN)
        elif name == "tag":
            new = randint_u(val, HIDDEN, n_behaviours)
        else:  # radius: ±1 with equal probability, clipped
            new = jnp.clip(x + jnp.where(val < 0.5, -1, 1), 0, cfg.max_radius).astype(jnp.int32)
        out[name] = jnp.where(hit, new, x)
    return out


def _mutate_kind(d: dict[str, jax.Array], g: Genome, cfg: TissueConfig) -> jax.Array:
    """int32[S]: kinds after resampling, within the decision cap."""
    hit = _hits(d, "kind", cfg) & g.alive
    val_u = d["val_kind"]
    to_dec = val_u < cfg.p_decision
    demote = hit & (g.kind == DECISION) & ~to_dec
    promote = hit & (g.kind == MOTOR) & to_dec
    room = cfg.max_decision - (n_decision(g) - jnp.sum(demote, dtype=jnp.int32))
    promote = promote & (jnp.cumsum(promote, dtype=jnp.int32) <= room)
    return jnp.where(demote, MOTOR, jnp.where(promote, DECISION, g.kind)).astype(jnp.int32)


def swap_order_from(hit_u: jax.Array, val_u: jax.Array, order: jax.Array, p: float) -> jax.Array:
    """Each entry, with probability ``p``, swaps with another uniformly chosen entry."""
    k = order.shape[-1]
    if k < 2:
        return order
    hits = hit_u < p
    partner = (jnp.arange(k) + randint_u(val_u, 1, k)) % k

    def body(i, o):
        j = partner[i]
        swapped = o.at[i].set(o[j]).at[j].set(o[i])
        return jnp.where(hits[i], swapped, o)

    return jax.lax.fori_loop(0, k, body, order)


def point_mutation_draws(cfg: TissueConfig, n_behaviours: int) -> dict[str, tuple[int, ...]]:
    """The uniforms ``point_mutate_from`` needs."""
    s = cfg.n_sites
    return {**gene_mutation_draws(s, cfg), "hit_kind": (s,), "val_kind": (s,),
            "hit_order": (n_behaviours,), "val_order": (n_behaviours,)}


def point_mutate_from(d: dict, g: Genome, cfg: TissueConfig, mutate_order: bool = True) -> Genome:
    """``point_mutate`` with the draws given."""
    genes = {f: getattr(g, f) for f in SITE_FIELDS if f != "alive"}
    genes = mutate_genes_from(d, genes, cfg, g.n_behaviours, g.alive)
    genes["kind"] = _mutate_kind(d, g, cfg)
    order = g.order
    if mutate_order:
        order = swap_order_from(d["hit_order"], d["val_order"], g.order, cfg.p_mutation)
    return g.replace(order=order, **genes)


def point_mutate(key: jax.Array, g: Genome, cfg: TissueConfig,
                 mutate_order: bool = True) -> Genome:
    """Point mutation of every gene of every alive neuron, plus the ``order`` swap."""
    return point_mutate_from(uniforms(key, point_mutation_draws(cfg, g.n_behaviours)), g, cfg,
                             mutate_order)


def divide_draws(cfg: TissueConfig) -> dict[str, tuple[int, ...]]:
    """The uniforms ``divide_from`` needs."""
    return {"parent": (cfg.n_sites,), "site": (26,), "kind": (),
            **prefixed("m", gene_mutation_draws(1, cfg)), **prefixed("f", gene_draws(1))}


def divide_from(d: dict, g: Genome, cfg: TissueConfig) -> Genome:
    """``divide`` with the draws given."""
    nb_idx, nb_ok = (jnp.asarray(a) for a in neighbours(cfg))
    parent = _pick(d["parent"], g.alive)
    nb, ok = nb_idx[parent], nb_ok[parent]
    empty = ok & ~g.alive[nb]
    room = jnp.any(empty)
    child = nb[_pick(d["site"], empty)]
    want_dec = (d["kind"] < cfg.p_decision) & (n_decision(g) < cfg.max_decision)
    kind = jnp.where(want_dec, DECISION, MOTOR).astype(jnp.int32)
    names = [f for f in SITE_FIELDS if f not in ("alive", "kind")]
    parent_genes = {f: getattr(g, f)[parent][None] for f in names}
    copy = mutate_genes_from(unprefixed("m", d), parent_genes, cfg, g.n_behaviours,
                             jnp.ones((1,), bool))
    fresh = random_genes_from(unprefixed("f", d), cfg, g.n_behaviours)
    same = kind == g.kind[parent]
    changes = {}
    for f in names:
        new = jnp.where(same, copy[f][0], fresh[f][0])
        old = getattr(g, f)
        changes[f] = old.at[child].set(jnp.where(room, new, old[child]))
    changes["kind"] = g.kind.at[child].set(jnp.where(room, kind, g.kind[child]))
    changes["alive"] = g.alive.at[child].set(g.alive[child] | room)
    return g.replace(**changes)


def divide(key: jax.Array, g: Genome, cfg: TissueConfig) -> Genome:
    """Cell division: a random neuron places a child in a random empty 26-neighbour.

    The child is DECISION with probability ``p_decision`` while under the cap, else MOTOR; a
    child of the parent's kind is a point-mutated copy, one of the other kind gets fresh genes.
    No empty neighbour: no-op.
    """
    return divide_from(uniforms(key, divide_draws(cfg)), g, cfg)


def delete_draws(cfg: TissueConfig) -> dict[str, tuple[int, ...]]:
    """The uniforms ``delete_from`` needs."""
    return {"victim": (cfg.n_sites,)}


def delete_from(d: dict, g: Genome) -> Genome:
    """``delete`` with the draws given."""
    victim = _pick(d["victim"], g.alive)
    keep = n_neurons(g) <= 1
    return g.replace(alive=g.alive.at[victim].set(g.alive[victim] & keep))


def delete(key: jax.Array, g: Genome) -> Genome:
    """Deletion: a random neuron becomes empty, unless it is the last one."""
    return delete_from(uniforms(key, {"victim": g.alive.shape}), g)


def mutate(key: jax.Array, g: Genome, cfg: TissueConfig, mutate_order: bool = True) -> Genome:
    """Point mutation, then division with ``p_grow``, then deletion with ``p_shrink``."""
    d = uniforms(key, {**prefixed("p", point_mutation_draws(cfg, g.n_behaviours)),
                       **prefixed("d", divide_draws(cfg)), **prefixed("x", delete_draws(cfg)),
                       "grow": (), "shrink": ()})
    g = point_mutate_from(unprefixed("p", d), g, cfg, mutate_order)
    g = select(d["grow"] < cfg.p_grow, divide_from(unprefixed("d", d), g, cfg), g)
    return select(d["shrink"] < cfg.p_shrink, delete_from(unprefixed("x", d), g), g)


def repair_decision_cap(g: Genome, cfg: TissueConfig) -> Genome:
    """Empty the decision neurons beyond ``max_decision``, highest site index first."""
    dec = g.alive & (g.kind == DECISION)
    excess = dec & (jnp.cumsum(dec, dtype=jnp.int32) > cfg.max_decision)
    return g.replace(alive=g.alive & ~excess)


def crossover_mask(key: jax.Array, cfg: TissueConfig) -> jax.Array:
    """bool[S]: the sites an offspring takes from parent A (one side of a random cut plane)."""
    axes = [i for i, n in enumerate(cfg.lattice) if n >= 2]
    d = uniforms(key, {"axis": (), "cut": (), "side": ()})
    which = randint_u(d["axis"], 0, len(axes))
    axis = jnp.asarray(axes, jnp.int32)[which]
    length = jnp.asarray([cfg.lattice[a] for a in axes], jnp.int32)[which]
    cut = randint_u(d["cut"], 1, length)
    coord = jnp.asarray(site_coords(cfg))[:, axis]
    return (coord < cut) ^ (d["side"] < 0.5)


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
