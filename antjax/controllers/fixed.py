"""The fixed-topology baselines of SPEC §4: FC and PC networks of threshold units.

Architecture [decision; the paper gives only "fixed topology, fully / partially connected,
10..110 neurons"]:

- A feed-forward network with one hidden layer: the 41 input bits (SPEC §1.4, bias bit
  included) feed ``size`` hidden units, the hidden units feed K output units, one per behaviour;
  behaviour k is triggered iff output unit k outputs 1 (SPEC §4). No input→output skips.
- Every unit is a threshold unit: output 1 iff its net input ``Σ w·x`` (x the 0/1 outputs of
  its sources, no normalisation) is ≥ its threshold θ, i.e. ``step(Σ w·x − θ)`` with
  ``step(0) = 1``.
- ``size``, the number of hidden units, is drawn uniformly from ``init_size`` (default
  [10, 110]) when the individual is created and never changes (fixed topology). The genome has
  room for ``max_neurons`` hidden units (slots); the alive ones are slots ``0..size−1``. The K
  output units always exist, so an individual has ``size + K`` threshold units
  (``describe()["neurons"]``; ``"hidden"`` is ``size``).
- FC: every alive hidden unit reads all 41 inputs, every output unit reads all alive hidden
  units. PC: every unit has at most ``max_inputs`` (default 9) incoming connections, drawn at
  creation uniformly without replacement from its possible sources (hidden: the 41 inputs,
  output: the alive hidden units) — exactly ``min(max_inputs, sources)`` of them — and fixed
  thereafter.
- Weights and thresholds start uniform in [−1, 1].

Genome invariants (every operator keeps them): connection masks are False into and out of dead
hidden slots; FC masks are exactly "alive"; PC masks have at most ``max_inputs`` True per unit;
weights are 0 where the mask is False and the thresholds of dead slots are 0; every weight and
threshold is in [−1, 1].

Variation [decision]:
- Mutation changes weights and thresholds only, never ``size`` or a mask: every existing
  connection weight and every threshold of an existing unit (alive hidden, all outputs)
  independently, with probability ``p_mutation``, gets Gaussian noise (σ = ``mutation_sigma``)
  and is clipped to [−1, 1].
- Crossover is uniform over whole units: a unit owns its incoming connections (mask and
  weights) and its threshold. The child has parent A's ``size``; each alive hidden slot of the
  child comes from B with probability ½ if B has that slot alive (else from A), each output unit
  from B with probability ½. An output unit taken from B keeps only its connections to hidden
  slots alive in the child (PC: it may then have fewer than ``max_inputs``; FC: it reads every
  alive slot, with weight 0 from slots B lacks).

Exact arithmetic: ``develop`` reads weights and thresholds at a resolution of 2**-14
(``QUANTUM``, rounded to nearest, ties to even). Every partial sum of a net input is then a
multiple of 2**-14 of magnitude ≤ fan-in ≤ 1023 < 2**10, which float32 (24-bit significand)
holds exactly, so the forward pass is exact and independent of summation order and device
(the matmuls run at HIGHEST precision so GPUs do not drop to TF32); the NumPy reference
(``antjax/reference/fixed.py``) computes the same bits in integers.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp

from antjax.config import FIXED_MAX_FAN_IN, N_INPUTS, FixedConfig
from antjax.controllers.packing import Packed, pack, scaled
from antjax.controllers.protocol import Controller, over_population
from antjax.draws import normal_u, randint_u, uniforms

QUANTUM_BITS = 14
QUANTUM = 2.0 ** -QUANTUM_BITS  # resolution at which weights and thresholds are read
MAX_FAN_IN = 2 ** (24 - QUANTUM_BITS) - 1  # largest fan-in with exact float32 net inputs
# The native engine's view (``FCController.native_pack``): the header's positions of the fields
# w_in [41, H], th_hidden [H], w_out [H, K], th_out [K] and of the sizes H, K.
FIXED_W_IN, FIXED_TH_HIDDEN, FIXED_W_OUT, FIXED_TH_OUT, FIXED_H, FIXED_K = range(6)
assert MAX_FAN_IN == FIXED_MAX_FAN_IN
W_MIN, W_MAX = -1.0, 1.0
_HIGHEST = jax.lax.Precision.HIGHEST


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class FixedGenome:
    """One FC / PC network (H = ``max_neurons`` hidden slots, K behaviours, 41 inputs).

    size int32[] alive hidden units (slots 0..size−1) · w_in float32[H, 41] hidden weights ·
    m_in bool[H, 41] hidden connections · th_hidden float32[H] · w_out float32[K, H] output
    weights · m_out bool[K, H] output connections · th_out float32[K].
    """

    size: jax.Array
    w_in: jax.Array
    m_in: jax.Array
    th_hidden: jax.Array
    w_out: jax.Array
    m_out: jax.Array
    th_out: jax.Array

    def replace(self, **changes) -> FixedGenome:
        return FixedGenome(**{**self.to_dict(), **changes})

    def to_dict(self) -> dict[str, jax.Array]:
        """Field name -> array (the format of the NumPy reference)."""
        return {name: getattr(self, name) for name in
                ("size", "w_in", "m_in", "th_hidden", "w_out", "m_out", "th_out")}


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class FixedPhenotype:
    """What ``act`` needs: quantised, masked weights laid out for ``inputs @ w``.

    w_in float32[41, H] · th_hidden float32[H] (+inf on dead slots) · w_out float32[H, K] ·
    th_out float32[K].
    """

    w_in: jax.Array
    th_hidden: jax.Array
    w_out: jax.Array
    th_out: jax.Array


def quantise(x: jax.Array) -> jax.Array:
    """``x`` rounded to the nearest multiple of ``QUANTUM`` (ties to even), float32."""
    return jnp.round(x.astype(jnp.float32) * (1.0 / QUANTUM)) * QUANTUM


def _choose(u: jax.Array, valid: jax.Array, m: int) -> jax.Array:
    """bool like ``valid``: per row (last axis), ``min(m, #valid)`` of the valid entries,
    uniformly without replacement (the valid entries of the ``m`` smallest uniforms ``u``)."""
    n = valid.shape[-1]
    _, idx = jax.lax.top_k(jnp.where(valid, -u, -2.0), min(m, n))
    picked = jnp.any(idx[..., None] == jnp.arange(n), axis=-2)
    return valid & picked


def _perturb(hit_u: jax.Array, val_u: jax.Array, x: jax.Array, where: jax.Array, p: float,
             sigma: float) -> jax.Array:
    """Each entry of ``x`` with ``where`` True, with probability ``p``: + N(0, σ), clipped."""
    noisy = jnp.clip(x + sigma * normal_u(val_u), W_MIN, W_MAX)
    return jnp.where((hit_u < p) & where, noisy, x)


@dataclass(frozen=True)
class FCController(Controller):
    """FC (``partial=False``) or PC (``partial=True``) baseline with K behaviours (see the
    module docstring for the architecture). The behaviour order is always ``arange(K)``."""

    cfg: FixedConfig
    n_behaviours: int
    partial: bool = False

    @property
    def kind(self) -> str:
        return "pc" if self.partial else "fc"

    def alive(self, genome: FixedGenome) -> jax.Array:
        """bool[H]: the alive hidden slots."""
        return jnp.arange(self.cfg.max_neurons) < genome.size

    def _full_masks(self, alive: jax.Array) -> tuple[jax.Array, jax.Array]:
        """FC masks of hidden slots ``alive``: (m_in [H, 41], m_out [K, H])."""
        h, k = self.cfg.max_neurons, self.n_behaviours
        return (jnp.broadcast_to(alive[:, None], (h, N_INPUTS)),
                jnp.broadcast_to(alive[None, :], (k, h)))

    def _shapes(self) -> dict[str, tuple[int, ...]]:
        h, k = self.cfg.max_neurons, self.n_behaviours
        return {"w_in": (h, N_INPUTS), "th_hidden": (h,), "w_out": (k, h), "th_out": (k,)}

    def init(self, key: jax.Array) -> FixedGenome:
        h, k = self.cfg.max_neurons, self.n_behaviours
        lo, hi = self.cfg.init_size
        shapes = self._shapes()
        u = uniforms(key, {"size": (), **shapes, "sel_in": (h, N_INPUTS), "sel_out": (k, h)})
        size = randint_u(u["size"], lo, hi + 1)
        alive = jnp.arange(h) < size
        if self.partial:
            m = self.cfg.max_inputs
            m_in = _choose(u["sel_in"], jnp.broadcast_to(alive[:, None], (h, N_INPUTS)), m)
            m_out = _choose(u["sel_out"], jnp.broadcast_to(alive[None, :], (k, h)), m)
        else:
            m_in, m_out = self._full_masks(alive)
        w = {name: W_MIN + (W_MAX - W_MIN) * u[name] for name in shapes}
        return FixedGenome(
            size=size,
            w_in=jnp.where(m_in, w["w_in"], 0.0),
            m_in=m_in,
            th_hidden=jnp.where(alive, w["th_hidden"], 0.0),
            w_out=jnp.where(m_out, w["w_out"], 0.0),
            m_out=m_out,
            th_out=w["th_out"],
        )

    def develop(self, genome: FixedGenome) -> FixedPhenotype:
        alive = self.alive(genome)
        return FixedPhenotype(
            w_in=quantise(jnp.where(genome.m_in, genome.w_in, 0.0)).T,
            th_hidden=jnp.where(alive, quantise(genome.th_hidden), jnp.inf),
            w_out=quantise(jnp.where(genome.m_out, genome.w_out, 0.0)).T,
            th_out=quantise(genome.th_out),
        )

    def act(self, phenotype: FixedPhenotype, inputs: jax.Array) -> jax.Array:
        lead = inputs.shape[:-1]
        x = (inputs != 0).astype(jnp.float32).reshape(-1, inputs.shape[-1])
        hidden = (jnp.matmul(x, phenotype.w_in, precision=_HIGHEST)
                  >= phenotype.th_hidden).astype(jnp.float32)
        out = jnp.matmul(hidden, phenotype.w_out, precision=_HIGHEST) >= phenotype.th_out
        return out.reshape(*lead, self.n_behaviours)

    def act_population(self, phenotypes: FixedPhenotype, inputs: jax.Array,
                       form: str | None = None) -> jax.Array:
        """``vmap(act)`` values for phenotypes [P] and inputs [P, ..., 41] in the backend's
        form: on a CPU one individual at a time (``lax.map``: about 1.5× faster there than
        batched matmuls at P × robots = 40,000), on accelerators ``act_batched``. The
        arithmetic is exact, so both give the same bits."""
        return over_population(self.act, phenotypes, inputs, form, batched=self.act_batched)

    def act_batched(self, phenotypes: FixedPhenotype, inputs: jax.Array) -> jax.Array:
        """``act_population`` as two batched matmuls over the whole population."""
        p, lead = inputs.shape[0], inputs.shape[1:-1]
        x = (inputs != 0).astype(jnp.float32).reshape(p, -1, inputs.shape[-1])
        hidden = (jnp.einsum("pmi,pih->pmh", x, phenotypes.w_in, precision=_HIGHEST)
                  >= phenotypes.th_hidden[:, None, :]).astype(jnp.float32)
        out = (jnp.einsum("pmh,phk->pmk", hidden, phenotypes.w_out, precision=_HIGHEST)
               >= phenotypes.th_out[:, None, :])
        return out.reshape(p, *lead, self.n_behaviours)

    def behaviour_order(self, genome: FixedGenome) -> jax.Array:
        return jnp.arange(self.n_behaviours, dtype=jnp.int32)

    def mutate(self, key: jax.Array, genome: FixedGenome) -> FixedGenome:
        shapes = self._shapes()
        u = uniforms(key, {**{f"hit_{n}": s for n, s in shapes.items()},
                           **{f"val_{n}": s for n, s in shapes.items()}})
        where = {"w_in": genome.m_in, "th_hidden": self.alive(genome), "w_out": genome.m_out,
                 "th_out": jnp.ones(shapes["th_out"], bool)}
        return genome.replace(**{
            name: _perturb(u[f"hit_{name}"], u[f"val_{name}"], getattr(genome, name),
                           where[name], self.cfg.p_mutation, self.cfg.mutation_sigma)
            for name in shapes})

    def crossover(self, key: jax.Array, a: FixedGenome, b: FixedGenome) -> FixedGenome:
        alive = self.alive(a)
        u = uniforms(key, {"hidden": alive.shape, "out": a.th_out.shape})
        from_b = (u["hidden"] < 0.5) & alive & self.alive(b)
        out_b = u["out"] < 0.5

        def rows(sel, x, y):
            return jnp.where(sel.reshape(sel.shape + (1,) * (x.ndim - 1)), y, x)

        if self.partial:
            m_in = rows(from_b, a.m_in, b.m_in)
            m_out = rows(out_b, a.m_out, b.m_out) & alive[None, :]
        else:
            m_in, m_out = self._full_masks(alive)
        return a.replace(
            w_in=jnp.where(m_in, rows(from_b, a.w_in, b.w_in), 0.0),
            m_in=m_in,
            th_hidden=rows(from_b, a.th_hidden, b.th_hidden),
            w_out=jnp.where(m_out, rows(out_b, a.w_out, b.w_out), 0.0),
            m_out=m_out,
            th_out=rows(out_b, a.th_out, b.th_out),
        )

    native_kind = "fixed"

    def native_pack(self, phenotypes: FixedPhenotype) -> Packed:
        """FC / PC phenotypes [P] in the native engine's slot, in units of 2**-14 (dead hidden
        slots' threshold ``packing.BIG``)."""
        scale = float(2 ** QUANTUM_BITS)
        ph = phenotypes
        fields = {FIXED_W_IN: scaled(ph.w_in, scale), FIXED_TH_HIDDEN: scaled(ph.th_hidden, scale),
                  FIXED_W_OUT: scaled(ph.w_out, scale), FIXED_TH_OUT: scaled(ph.th_out, scale)}
        return pack([fields[k] for k in range(len(fields))],
                    (ph.th_hidden.shape[-1], ph.th_out.shape[-1]))

    def describe(self, genome: FixedGenome) -> dict[str, jax.Array]:
        size = genome.size.astype(jnp.int32)
        return {
            "neurons": size + self.n_behaviours,
            "decision": jnp.zeros((), jnp.int32),
            "hidden": size,
            "output": jnp.asarray(self.n_behaviours, jnp.int32),
            "connections": (jnp.sum(genome.m_in) + jnp.sum(genome.m_out)).astype(jnp.int32),
        }


def PCController(cfg: FixedConfig, n_behaviours: int) -> FCController:  # noqa: N802
    """The PC baseline: ``FCController(cfg, n_behaviours, partial=True)``."""
    return FCController(cfg, n_behaviours, partial=True)
