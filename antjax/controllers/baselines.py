"""The hand-designed baselines as controllers without genes, scored like any controller.

``random``, ``greedy`` and ``designer`` (``antjax.world.scripted``) are ``Policy`` kinds whose
genome and phenotype are empty arrays: a "population" of one, scored by the evaluator
(``antjax.evolve.evaluate``) on either engine exactly as a champion is. Their decisions draw
one random word per robot each step from the step's policy key (``sim.policy_words``, as
``sim.rollout`` replays them), so they are ``keyed``: ``act`` takes the step's key. The native
engine is given those words (``native_words``): ``random``'s behaviour bits are the words' low
K bits (kernel ``given``), the greedy controller and the designer decide from their sensors and
the word in the kernel (``greedy``, ``designer``).
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from antjax.controllers.packing import Packed
from antjax.controllers.protocol import Genome, Phenotype, Policy
from antjax.world.scripted import baseline_policy

NATIVE_KINDS = {"random": "given", "greedy": "greedy", "designer": "designer"}
# Every baseline's genome: nothing to evolve. A NumPy array, so that importing antjax never
# starts JAX's backend (``jax.distributed.initialize`` must come first).
GENOME = np.zeros((0,), np.int32)


@dataclass(frozen=True)
class BaselineController(Policy):
    """Baseline ``name`` (one of ``scripted.BASELINES``) in a world of K behaviours."""

    name: str
    n_behaviours: int

    def __post_init__(self) -> None:
        baseline_policy(self.name, self.n_behaviours)  # refuse an unknown name here

    keyed = True

    def develop(self, genome: Genome) -> Phenotype:
        return genome

    def act(self, phenotype: Phenotype, inputs: jax.Array, key: jax.Array) -> jax.Array:
        """bool[N, K] for the N robots' inputs bool[N, 41] of one scenario and the step's
        policy key."""
        return baseline_policy(self.name, self.n_behaviours)(inputs, key)

    def behaviour_order(self, genome: Genome) -> jax.Array:
        return jnp.arange(self.n_behaviours, dtype=jnp.int32)

    def describe(self, genome: Genome) -> dict[str, jax.Array]:
        return {"neurons": jnp.zeros((), jnp.int32), "decision": jnp.zeros((), jnp.int32)}

    @property
    def native_kind(self) -> str:
        return NATIVE_KINDS[self.name]

    def native_pack(self, phenotypes: Phenotype) -> Packed:
        p = phenotypes.shape[0]
        return Packed(jnp.zeros((p, 0), jnp.int32), jnp.zeros((0,), jnp.int32))

    def native_words(self, words: jax.Array) -> jax.Array:
        """What the native kernel is given for the robots' random words uint32[...]: the
        behaviour bits themselves for ``random`` (``sim.random_policy``: bit k → behaviour
        k), the words for the others."""
        if self.name == "random":
            return words & jnp.uint32((1 << self.n_behaviours) - 1)
        return words
