"""The controller protocol shared by every controller kind (ANT, FC, PC, NEAT).

The GA, the evaluator and the tools are written once against this protocol. A controller is a
frozen (hashable) dataclass of static settings, so it can be passed to ``jax.jit`` as a static
argument; every method is a pure function of arrays and keys, jit/vmap-compatible, acting on
*one* genome (``jax.vmap`` the methods for a population). Genomes and phenotypes are pytrees
of fixed-shape arrays, so a population is one pytree with a leading axis.

Performance note: ``act`` evaluates any number of robots that share one phenotype (leading
axes of ``inputs``). Call it once per individual with all its robots × scenarios rather than
vmapping it over robots (a controller may lay its work out with the robot axis innermost), and
for the whole population use ``act_population(controller, phenotypes, inputs[P, ..., 41])``:
it takes the controller's own ``act_population`` method when it has one (ANT: one individual
at a time, faster on CPU) and ``jax.vmap(controller.act)`` otherwise. Both give equal values.

A controller may also have ``world(params, genome) -> WorldParams``: the world that genome is
scored in (co-evolved task cues, ``antjax/controllers/cued.py``). ``has_own_world`` tells, and
``world_of`` gives that world, or ``params`` for controllers without the method.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import jax

from antjax.world.state import WorldParams

Genome = Any  # a pytree of fixed-shape arrays
Phenotype = Any  # a pytree of fixed-shape arrays


@runtime_checkable
class Controller(Protocol):
    """What the GA needs from a controller kind."""

    @property
    def n_behaviours(self) -> int:
        """K, the number of behaviour bits ``act`` returns."""
        ...

    def init(self, key: jax.Array) -> Genome:
        """A random genome of the initial population."""
        ...

    def develop(self, genome: Genome) -> Phenotype:
        """Everything ``act`` needs, computed once per evaluation (outside the time loop)."""
        ...

    def act(self, phenotype: Phenotype, inputs: jax.Array) -> jax.Array:
        """bool[..., K] triggered behaviours for inputs bool/uint8[..., 41]."""
        ...

    def behaviour_order(self, genome: Genome) -> jax.Array:
        """int32[K]: the execution order of the behaviours (a permutation of 0..K−1)."""
        ...

    def mutate(self, key: jax.Array, genome: Genome) -> Genome:
        """A mutated copy (all mutation operators of the controller kind)."""
        ...

    def crossover(self, key: jax.Array, a: Genome, b: Genome) -> Genome:
        """One offspring of parents ``a`` and ``b``."""
        ...

    def describe(self, genome: Genome) -> dict[str, jax.Array]:
        """Size metrics as int32 scalars, at least ``neurons`` (and ``decision`` where the
        controller kind has decision neurons; 0 otherwise)."""
        ...


def act_population(controller: Controller, phenotypes: Phenotype, inputs: jax.Array) -> jax.Array:
    """bool[P, ..., K] for phenotypes with a leading axis P and inputs bool/uint8[P, ..., 41]."""
    own = getattr(controller, "act_population", None)
    if own is not None:
        return own(phenotypes, inputs)
    return jax.vmap(controller.act)(phenotypes, inputs)


def has_own_world(controller: Controller) -> bool:
    """Whether each genome of ``controller`` brings its own world (``world`` method)."""
    return hasattr(controller, "world")


def world_of(controller: Controller, params: WorldParams, genome: Genome) -> WorldParams:
    """The world ``genome`` is scored in: ``controller.world(params, genome)`` when the
    controller has one (co-evolved cues), else ``params`` unchanged."""
    return controller.world(params, genome) if has_own_world(controller) else params
