"""The ANT genome (SPEC §2.1–2.2, §2.5, §6.4) as a fixed-capacity masked pytree.

Layout (shared with the NumPy reference ``antjax/reference/tissue.py``; keep it exact):
``S = X·Y·Z`` sites, site index ``s = z·X·Y + y·X + x`` with ``z = 0..Z−1`` meaning tissue
layers ``1..Z`` (the sensor layer 0 is not stored). Sensor bit ``i`` sits at layer-0 position
``(x = i mod X, y = i div X)``. Every site always holds a complete, in-range set of genes; a
neuron's unused genes (``u`` of a motor neuron, ``w`` of a decision neuron, genes of empty sites)
are carried but ignored.

Grid (SPEC §6.8): every float gene is a multiple of 1/128 (``GENE_GRID``): ``u``, ``w`` and
``theta`` are k/128 with k = −128..128, ``conc`` is k/128 with k = 2..128 (``GRID_UNITS``).
``to_grid`` puts any float onto it: clip to the range, round to the nearest grid value (ties to
even, ``jnp.round``). Every operator keeps genomes on the grid; ``snap_to_grid`` (used by
``develop``) is the identity on them and puts any other genome (e.g. an ES sample) onto it.

Random genes (``random_genes_from``): weights ``w``, ``u`` and thresholds ``theta`` uniform over
their 257 grid values, ``conc`` uniform over its 127, ``radius`` uniform in 0..max_radius,
``fn`` uniform over the 4 functions, ``tag`` uniform over the K + 1 values −1..K−1 (a fresh
neuron is hidden with probability 1/(K+1), an output neuron for each behaviour with
probability 1/(K+1) each).
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from antjax.config import CONC_UNITS, GENE_GRID, N_INPUTS, WEIGHT_UNITS, TissueConfig
from antjax.draws import randint_u, uniforms

MOTOR, DECISION = 0, 1
DOWN, UP, DITCH, MOUND = 0, 1, 2, 3
N_FN = 4
HIDDEN = -1
# Grid units (k of k/GENE_GRID, inclusive range) of every float gene (SPEC §6.8).
GRID_UNITS = {"theta": WEIGHT_UNITS, "w": WEIGHT_UNITS, "u": WEIGHT_UNITS, "conc": CONC_UNITS}

# Per-site gene fields (leading axis S) in a fixed order; ``order`` is the one global gene.
SITE_FIELDS = ("alive", "kind", "fn", "theta", "w", "u", "conc", "radius", "tag")


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class Genome:
    """One tissue. Shapes are for one genome; a population adds leading axes.

    alive bool[S] · kind int32[S] (MOTOR 0 / DECISION 1) · fn int32[S] (DOWN 0, UP 1, DITCH 2,
    MOUND 3) · theta float32[S, 2] (θ1, θ2) · w float32[S, 9] (motor window, j = 3(dy+1)+(dx+1))
    · u float32[S, 41] (decision weights over the input bits) · conc float32[S] · radius int32[S]
    · tag int32[S] (−1 hidden, k output for behaviour k) · order int32[K] (a permutation).
    """

    alive: jax.Array
    kind: jax.Array
    fn: jax.Array
    theta: jax.Array
    w: jax.Array
    u: jax.Array
    conc: jax.Array
    radius: jax.Array
    tag: jax.Array
    order: jax.Array

    @property
    def n_behaviours(self) -> int:
        return self.order.shape[-1]

    def replace(self, **changes) -> Genome:
        return Genome(**{**self.to_dict(), **changes})

    def to_dict(self) -> dict[str, jax.Array]:
        """Field name -> array (the format of the NumPy reference)."""
        return {name: getattr(self, name) for name in (*SITE_FIELDS, "order")}


def site_coords(cfg: TissueConfig) -> np.ndarray:
    """int32[S, 3]: (x, y, z) of every site, z = 0 for tissue layer 1."""
    nx, ny, nz = cfg.lattice
    s = np.arange(nx * ny * nz)
    return np.stack([s % nx, (s // nx) % ny, s // (nx * ny)], axis=1).astype(np.int32)


def seed_mask(cfg: TissueConfig) -> np.ndarray:
    """bool[S]: the 3 × 6 seed culture of SPEC §2.5 in tissue layer 1."""
    nx, ny, _ = cfg.lattice
    x0, y0 = (nx - 3) // 2, (ny - 6) // 2
    xyz = site_coords(cfg)
    x, y, z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    return (z == 0) & (x >= x0) & (x < x0 + 3) & (y >= y0) & (y < y0 + 6)


def to_grid(x: jax.Array, name: str) -> jax.Array:
    """float32: ``x`` clipped to gene ``name``'s range and rounded to the nearest multiple of
    1/128 (ties to even). Exact: scaling by a power of two and rounding lose nothing else."""
    lo, hi = GRID_UNITS[name]
    return jnp.clip(jnp.round(x * GENE_GRID), lo, hi).astype(jnp.float32) / GENE_GRID


def grid_uniform(u: jax.Array, name: str) -> jax.Array:
    """float32: a value uniform over gene ``name``'s grid values, from uniforms ``u``."""
    lo, hi = GRID_UNITS[name]
    return randint_u(u, lo, hi + 1).astype(jnp.float32) / GENE_GRID


def snap_to_grid(g: Genome) -> Genome:
    """``g`` with every float gene put onto the grid (``to_grid``); identity on grid genomes."""
    return g.replace(**{name: to_grid(getattr(g, name), name) for name in GRID_UNITS})


def gene_draws(n: int) -> dict[str, tuple[int, ...]]:
    """The uniforms ``random_genes_from`` needs for ``n`` sites."""
    return {"fn": (n,), "theta": (n, 2), "w": (n, 9), "u": (n, N_INPUTS), "conc": (n,),
            "radius": (n,), "tag": (n,)}


def random_genes_from(d: dict[str, jax.Array], cfg: TissueConfig,
                      n_behaviours: int) -> dict[str, jax.Array]:
    """Fresh random genes (every field but ``alive``; kind = MOTOR) from ``gene_draws``."""
    n = d["fn"].shape[0]
    return {
        "kind": jnp.full((n,), MOTOR, jnp.int32),
        "fn": randint_u(d["fn"], 0, N_FN),
        **{name: grid_uniform(d[name], name) for name in GRID_UNITS},
        "radius": randint_u(d["radius"], 0, cfg.max_radius + 1),
        "tag": randint_u(d["tag"], HIDDEN, n_behaviours),
    }


def seed_genome(key: jax.Array, cfg: TissueConfig, n_behaviours: int,
                random_order: bool = False) -> Genome:
    """The seed culture: 18 motor output neurons, tags round-robin over K in site order.

    ``order`` is ``arange(K)`` unless ``random_order`` (then a uniform random permutation).
    """
    d = uniforms(key, {**gene_draws(cfg.n_sites), "order": (n_behaviours,)})
    genes = random_genes_from(d, cfg, n_behaviours)
    seed = seed_mask(cfg)
    rank = np.cumsum(seed) - 1
    tag = jnp.where(seed, jnp.asarray(rank % n_behaviours, jnp.int32), genes["tag"])
    order = jnp.arange(n_behaviours, dtype=jnp.int32)
    if random_order:
        order = jnp.argsort(d["order"]).astype(jnp.int32)
    return Genome(alive=jnp.asarray(seed), order=order, **{**genes, "tag": tag})


def select(pred: jax.Array, a: Genome, b: Genome) -> Genome:
    """``a`` where ``pred`` (a scalar bool) else ``b``, field by field."""
    return jax.tree_util.tree_map(lambda x, y: jnp.where(pred, x, y), a, b)


def n_neurons(genome: Genome) -> jax.Array:
    """int32[...]: alive sites."""
    return jnp.sum(genome.alive, axis=-1, dtype=jnp.int32)


def n_decision(genome: Genome) -> jax.Array:
    """int32[...]: alive decision neurons."""
    return jnp.sum(genome.alive & (genome.kind == DECISION), axis=-1, dtype=jnp.int32)


def n_motor(genome: Genome) -> jax.Array:
    """int32[...]: alive motor neurons (hidden and output)."""
    return jnp.sum(genome.alive & (genome.kind == MOTOR), axis=-1, dtype=jnp.int32)


def n_output(genome: Genome) -> jax.Array:
    """int32[...]: alive motor neurons with an output tag."""
    return jnp.sum(genome.alive & (genome.kind == MOTOR) & (genome.tag >= 0), axis=-1,
                   dtype=jnp.int32)
