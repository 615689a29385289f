"""The controller protocols: :class:`Policy` (can be scored) and :class:`Breedable` (can be bred).

Every controller kind is a ``Policy`` (``develop``, ``act``, ``behaviour_order``, ``describe``):
the evaluator, the engines, champions and the tools need nothing more. The kinds this package
breeds (ANT, FC, PC, and the cue wrapper around them) are also ``Breedable`` (``init``,
``mutate``, ``crossover``): a :class:`Controller` is both, and the GA and ES take one. NEAT is a
``Policy`` only (neat-python breeds it, ``antjax.evolve.neat``); code that needs genome operators
asks ``isinstance(controller, Breedable)``. A controller is a
frozen (hashable) dataclass of static settings, so it can be passed to ``jax.jit`` as a static
argument; every method is a pure function of arrays and keys, jit/vmap-compatible, acting on
*one* genome (``jax.vmap`` the methods for a population). Genomes and phenotypes are pytrees
of fixed-shape arrays, so a population is one pytree with a leading axis.

Performance note: ``act`` evaluates any number of robots that share one phenotype (leading
axes of ``inputs``). Call it once per individual with all its robots × scenarios rather than
vmapping it over robots (a controller may lay its work out with the robot axis innermost), and
for the whole population use ``controller.act_population(phenotypes, inputs[P, ..., 41])``:
``jax.vmap(act)`` by default; ANT, FC and PC lay the population out in the backend's
``population_form()`` (one place decides: one individual at a time on a CPU, where each
individual's intermediates stay in cache; one batched kernel chain on accelerators, where P
sequential chains per timestep would leave the device idle). Every form gives the same bits
(their arithmetic is exact, SPEC §6.8); ``form=`` forces one (tests).

Every member a controller may have is declared here, with its default where it has one:
``act_population(phenotypes, inputs, form=None)``; ``has_own_world`` /
``world(params, genome)``, the world a genome is scored in (co-evolved task cues,
``antjax/controllers/cued.py``; default: every genome is scored in ``params``);
``cue_layout(genome)``, the cue layout a genome carries in plain Python (default None);
``native_kind`` / ``native_pack(phenotypes)``, the kind's control step in the native engine and
its phenotypes packed for it (default: none, the JAX engine scores the kind); ``keyed``, whether
``act`` also takes the step's policy key (the gene-less baselines, ``controllers/baselines.py``;
their ``native_words(words)`` is what the native kernel is given);
``grid_genes``, whether the float genes live on SPEC §6.8's 1/128 grid.
"""

from __future__ import annotations

import abc
from typing import Any

import jax

from antjax.controllers.packing import Packed
from antjax.world.state import WorldParams

Genome = Any  # a pytree of fixed-shape arrays
Phenotype = Any  # a pytree of fixed-shape arrays

POPULATION_FORMS = ("map", "vmap")


def population_form() -> str:
    """How ``act_population`` lays out the population on the default backend: ``"map"``
    (``lax.map``, one individual at a time) on a CPU, ``"vmap"`` (all individuals batched)
    on accelerators."""
    return "map" if jax.default_backend() == "cpu" else "vmap"


def over_population(act, phenotypes, inputs, form: str | None = None, batched=None):
    """``act(phenotype, inputs)`` for every individual (leading axis P of both) in ``form``
    (default ``population_form()``): ``lax.map`` for "map"; ``batched(phenotypes, inputs)``
    (default ``jax.vmap(act)``) for "vmap"."""
    form = population_form() if form is None else form
    if form == "map":
        return jax.lax.map(lambda a: act(*a), (phenotypes, inputs))
    if form == "vmap":
        return (batched or jax.vmap(act))(phenotypes, inputs)
    raise ValueError(f"form = {form!r} is not allowed: must be one of {POPULATION_FORMS}")


class Policy(abc.ABC):
    """What scoring needs from a controller kind (the base of every kind)."""

    n_behaviours: int  # K, the number of behaviour bits ``act`` returns

    @abc.abstractmethod
    def develop(self, genome: Genome) -> Phenotype:
        """Everything ``act`` needs, computed once per evaluation (outside the time loop)."""

    @abc.abstractmethod
    def act(self, phenotype: Phenotype, inputs: jax.Array) -> jax.Array:
        """bool[..., K] triggered behaviours for inputs bool/uint8[..., 41]."""

    @abc.abstractmethod
    def behaviour_order(self, genome: Genome) -> jax.Array:
        """int32[K]: the execution order of the behaviours (a permutation of 0..K−1)."""

    @abc.abstractmethod
    def describe(self, genome: Genome) -> dict[str, jax.Array]:
        """Size metrics as int32 scalars, at least ``neurons`` (and ``decision`` where the
        controller kind has decision neurons; 0 otherwise)."""

    def act_population(self, phenotypes: Phenotype, inputs: jax.Array,
                       form: str | None = None) -> jax.Array:
        """bool[P, ..., K] for phenotypes with a leading axis P and inputs
        bool/uint8[P, ..., 41]; ``jax.vmap(act)`` unless a kind has a faster layout (``form``:
        see :func:`over_population`; ignored by kinds without one)."""
        return jax.vmap(self.act)(phenotypes, inputs)

    @property
    def has_own_world(self) -> bool:
        """Whether each genome brings its own world (``world`` differs from ``params``)."""
        return False

    def world(self, params: WorldParams, genome: Genome) -> WorldParams:
        """The world ``genome`` is scored in (default: ``params`` unchanged)."""
        return params

    def cue_layout(self, genome: Genome) -> dict[str, Any] | None:
        """The cue layout ``genome`` carries, in plain Python (None: it carries none)."""
        return None

    native_kind: str | None = None  # its control step in the native engine's kernels, if any
    # Whether ``act`` draws random numbers: ``act(phenotype, inputs, key)`` with the step's
    # policy key, one scenario's robots at a time (the hand-designed baselines).
    keyed: bool = False

    def native_pack(self, phenotypes: Phenotype) -> Packed:
        """Phenotypes [P] as the native engine's one generic slot (``antjax.controllers.packing``)
        for the kernel ``native_kind`` names; kinds without one are scored by JAX."""
        raise NotImplementedError(f"{type(self).__name__} has no native control step")

    @property
    def grid_genes(self) -> bool:
        """Whether the genome's float genes live on SPEC §6.8's 1/128 grid (the ANT), so a
        checkpoint written before §6.8 cannot be continued."""
        return False


class Breedable(abc.ABC):
    """The genome operators of a kind the package's GA and ES breed."""

    @abc.abstractmethod
    def init(self, key: jax.Array) -> Genome:
        """A random genome of the initial population."""

    @abc.abstractmethod
    def mutate(self, key: jax.Array, genome: Genome) -> Genome:
        """A mutated copy (all mutation operators of the controller kind)."""

    @abc.abstractmethod
    def crossover(self, key: jax.Array, a: Genome, b: Genome) -> Genome:
        """One offspring of parents ``a`` and ``b``."""


class Controller(Policy, Breedable):
    """A controller kind that can be scored and bred (ANT, FC, PC, cues): what GA and ES
    take."""
