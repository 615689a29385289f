"""The Artificial Neural Tissue controller (SPEC §2) behind the controller protocol."""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp

from antjax.config import TissueConfig
from antjax.controllers.protocol import Controller, over_population
from antjax.tissue import develop as _develop
from antjax.tissue import forward, variation
from antjax.tissue import genome as _genome
from antjax.tissue.develop import Phenotype
from antjax.tissue.genome import Genome
from antjax.tissue.init import init_genome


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

    def describe(self, genome: Genome) -> dict[str, jax.Array]:
        return {
            "neurons": _genome.n_neurons(genome),
            "decision": _genome.n_decision(genome),
            "motor": _genome.n_motor(genome),
            "output": _genome.n_output(genome),
        }
