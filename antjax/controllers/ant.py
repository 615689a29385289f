"""The Artificial Neural Tissue controller (SPEC §2) behind the controller protocol."""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp

from antjax.config import GENE_GRID, TissueConfig
from antjax.controllers.packing import Packed, pack, scaled
from antjax.controllers.protocol import Controller, over_population
from antjax.tissue import develop as _develop
from antjax.tissue import forward, variation
from antjax.tissue import genome as _genome
from antjax.tissue.develop import Phenotype
from antjax.tissue.genome import Genome
from antjax.tissue.init import init_genome

# The native engine's view of a tissue (``pack_tissue``): the header's positions of its fields
# (decision and motor neuron counts, then per decision neuron its input weights u [41] and
# encoded activation [4], per alive motor neuron its site, its field concentrations [D] and,
# per site, activation [4], weights [9] and behaviour tag) and of its sizes.
(ANT_DEC_N, ANT_MOT_N, ANT_DEC_U, ANT_DEC_CMP, ANT_MOT_SITE, ANT_FIELD, ANT_MOT_CMP, ANT_W,
 ANT_TAG, ANT_X, ANT_Y, ANT_Z, ANT_K, ANT_D, ANT_S) = range(15)


def _comparisons(act, inv) -> jax.Array:
    """int32[..., 4]: (sign, lo, hi, invert) of an encoded activation (``develop.activation``
    form: ``act`` float32[3, ...], ``inv`` bool[...]) with thresholds in units of 1/128."""
    return jnp.stack([act[0].astype(jnp.int32), scaled(act[1], GENE_GRID),
                      scaled(act[2], GENE_GRID), inv.astype(jnp.int32)], axis=-1)


def pack_tissue(ph: Phenotype, n_behaviours: int) -> Packed:
    """Developed tissues [P] in the native engine's slot (genes in units of 1/128, SPEC §6.8):
    the motor arrays of ``field`` indexed by position in the site-ordered list of alive motor
    neurons, the other motor arrays by site."""
    p, n_sites = ph.motor.shape
    mot_site = jax.vmap(lambda m: jnp.nonzero(m, size=n_sites, fill_value=0)[0])(ph.motor)
    field = jnp.take_along_axis(ph.field, mot_site[:, :, None], axis=1)  # [P, S, D] by list
    w = ph.w.transpose(0, 1, 3, 4, 2).reshape(p, n_sites, 9)  # [P, Z, 9, Y, X] -> [P, S, 9]
    fields = {ANT_DEC_N: jnp.sum(ph.dec_valid, -1), ANT_MOT_N: jnp.sum(ph.motor, -1),
              ANT_DEC_U: scaled(ph.dec_u, GENE_GRID),
              ANT_DEC_CMP: _comparisons(jnp.moveaxis(ph.dec_act, 1, 0), ph.dec_inv),
              ANT_MOT_SITE: mot_site, ANT_FIELD: scaled(field, GENE_GRID),
              ANT_MOT_CMP: _comparisons(jnp.moveaxis(ph.mot_act, 1, 0), ph.mot_inv),
              ANT_W: scaled(w, GENE_GRID), ANT_TAG: ph.tag}
    return pack([fields[k] for k in range(len(fields))],
                (*ph.lattice, n_behaviours, ph.dec_u.shape[1], n_sites))


@dataclass(frozen=True)
class ANTController(Controller):
    """ANT with K behaviours. ``evolve_order``: the genome's behaviour permutation is random at
    initialisation, mutated, and used as the execution order (behaviour primitives, SPEC §1.5);
    when False, ``behaviour_order`` is always ``arange(K)`` and the order is never mutated."""

    cfg: TissueConfig
    n_behaviours: int
    evolve_order: bool = False

    @property
    def grid_genes(self) -> bool:
        return True

    def init(self, key: jax.Array) -> Genome:
        return init_genome(key, self.cfg, self.n_behaviours, random_order=self.evolve_order)

    def develop(self, genome: Genome) -> Phenotype:
        return _develop.develop(genome, self.cfg)

    def act(self, phenotype: Phenotype, inputs: jax.Array) -> jax.Array:
        return forward.act(phenotype, inputs)

    def act_population(self, phenotypes: Phenotype, inputs: jax.Array,
                       form: str | None = None) -> jax.Array:
        """``vmap(act)`` values in the backend's form (one individual at a time on a CPU)."""
        return over_population(forward.act, phenotypes, inputs, form)

    def behaviour_order(self, genome: Genome) -> jax.Array:
        if self.evolve_order:
            return genome.order
        return jnp.arange(self.n_behaviours, dtype=jnp.int32)

    def mutate(self, key: jax.Array, genome: Genome) -> Genome:
        return variation.mutate(key, genome, self.cfg, mutate_order=self.evolve_order)

    def crossover(self, key: jax.Array, a: Genome, b: Genome) -> Genome:
        return variation.crossover(key, a, b, self.cfg)

    native_kind = "ant"

    def native_pack(self, phenotypes: Phenotype) -> Packed:
        return pack_tissue(phenotypes, self.n_behaviours)

    def describe(self, genome: Genome) -> dict[str, jax.Array]:
        return {
            "neurons": _genome.n_neurons(genome),
            "decision": _genome.n_decision(genome),
            "motor": _genome.n_motor(genome),
            "output": _genome.n_output(genome),
        }
