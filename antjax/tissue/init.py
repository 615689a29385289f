"""The initial genomes of SPEC §2.5: the seed culture grown by cell division (pre-growth)."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp

from antjax.config import TissueConfig
from antjax.draws import prefixed, randint_u, uniforms, unprefixed
from antjax.tissue.genome import Genome, n_neurons, seed_genome, select
from antjax.tissue.variation import delete_draws, delete_from, divide_draws, divide_from


# Jitted here, its configuration static: every program that builds genomes (a run's start, the
# abstract state a resume restores against, the memory check) reuses one trace per
# configuration instead of tracing the growth loop again.
@functools.partial(jax.jit, static_argnames=("cfg", "n_behaviours", "random_order"))
def init_genome(key: jax.Array, cfg: TissueConfig, n_behaviours: int,
                random_order: bool = False) -> Genome:
    """Seed culture + pre-growth (SPEC §2.5): a genome with a uniform target size in
    ``cfg.init_size``, grown by repeated cell division (or shrunk by deletion below 18).

    Growth runs in a ``lax.while_loop`` bounded by ``8·S`` steps; a division with no empty
    neighbour is a no-op and is retried, so the target is reached unless the tissue is jammed.
    jit/vmap-compatible (a vmapped call loops until the slowest genome is done).
    """
    k_seed, k_loop = jax.random.split(key)
    genome = seed_genome(k_seed, cfg, n_behaviours, random_order)
    lo, hi = cfg.init_size
    target = randint_u(uniforms(k_loop, {"t": ()})["t"], lo, hi + 1)
    max_steps = 8 * cfg.n_sites
    shapes = {**prefixed("d", divide_draws(cfg)), **prefixed("x", delete_draws(cfg))}

    def cond(carry):
        g, step = carry
        return (n_neurons(g) != target) & (step < max_steps)

    def body(carry):
        g, step = carry
        d = uniforms(jax.random.fold_in(k_loop, step), shapes)
        grown = divide_from(unprefixed("d", d), g, cfg)
        shrunk = delete_from(unprefixed("x", d), g)
        return select(n_neurons(g) < target, grown, shrunk), step + 1

    genome, _ = jax.lax.while_loop(cond, body, (genome, jnp.int32(0)))
    return genome
