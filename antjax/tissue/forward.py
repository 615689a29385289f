"""One ANT control step (SPEC §2.4, §6.7) over a developed ``Phenotype``.

``act(phenotype, inputs[..., 41])`` evaluates any number of robots that share one phenotype; it
is the fast path: call it with all robots × scenarios of an individual at once, and for a
population use ``ANTController.act_population``, which picks the backend's layout
(``act_population`` here is the CPU one: ``lax.map`` over individuals, faster there than
``vmap(act)``, which gives the same values and is the accelerators' layout). Internally the
robot axis N is the *last* axis of every intermediate (``[D, N]``, ``[S, N]``, ``[Y, X, N]``),
so the per-site work is long contiguous vector loops and the decision/field/vote stages are
matmuls. ``control_step`` is the one-robot form; it vmaps over robots, scenarios and individuals
too (slower than one ``act`` call over them all).

Active motor sites: with ``field`` zero off alive motor sites (develop), ``c ≥ 0`` everywhere
and ``c_max = max c`` is the maximum over alive motor sites; ``c > 0`` excludes the other
sites and the case ``c_max = 0``.

Step (per robot): decision ``d = f(Σ u·s / max(1, Σ s))`` (bias bit included); concentration
``c = field @ d``; ``c_max`` over alive motor sites; active motor sites are those with
``c > 0`` and ``c == c_max`` (exact equality); motor layers z = 1..Z read the zero-padded 3 × 3
window below (sensor image for z = 1), ``m = f(Σ w·x / max(1, Σ x))`` and inhibited → 0; vote
``v_k = Σ_active-tagged-k (1 + 2(S+1)(2m − 1)) = n_act + 2(S+1)(2 n_on − n_act)``, and
behaviour k fires iff ``v_k > 0`` ⟺ ``n_act > 0`` and ``2 n_on ≥ n_act``.

Exact arithmetic (SPEC §6.8): the genes are multiples of 1/128 (develop puts them on the grid),
so every sum is exact in float32 in any order: ``Σ u·s`` and ``Σ w·x`` (≤ 41 grid values),
``c`` (≤ D concentrations k/128, k ≤ 128), the counts ``Σ s`` and the vote. No division is
made: ``f(num / n)`` is evaluated as the comparisons ``lo·n ≤ sign·num < hi·n``
(``develop.apply_activation``), which give the bits of the exact quotient; a compiler's
``num · (1/n)`` with a rounded reciprocal could put a net input lying exactly on a threshold on
the wrong side. The matmul inputs of the decision and field stages are 0/1 or grid values,
which bfloat16 and TF32 hold exactly (≤ 8 significant bits), so a lower default matmul
precision changes nothing; the one-matmul vote's entries ``±(2S + 3)`` do not fit 8 bits, so
that matmul is pinned to HIGHEST precision.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from antjax.config import N_INPUTS
from antjax.tissue.develop import Phenotype, apply_activation

# Largest S for which the one-matmul vote above is exact in float32 (|v| < 2**24).
_MAX_S_ONE_MATMUL = 2800


def _trace(ph: Phenotype, inputs: jax.Array) -> dict[str, jax.Array]:
    """All intermediates for robots ``inputs`` bool/uint8[N, 41], robot axis last.

    Returns d bool[D, N], c float32[S, N], active bool[S, N], state bool[S, N],
    bits bool[K, N].
    """
    nx, ny, nz = ph.lattice
    n_sites = nx * ny * nz
    n = inputs.shape[0]
    bits_in = (inputs != 0).T.astype(jnp.float32)  # [41, N]
    sensor = jnp.pad(bits_in, ((0, nx * ny - N_INPUTS), (0, 0)))  # [X·Y, N] layer 0, row-major
    u = jnp.pad(ph.dec_u, ((0, 0), (0, nx * ny - N_INPUTS)))  # [D, X·Y]
    n_bits = jnp.maximum(1.0, jnp.sum(sensor, axis=0, keepdims=True))  # [1, N]
    d = apply_activation(u @ sensor, n_bits, ph.dec_act[..., None], ph.dec_inv[:, None])
    d = d & ph.dec_valid[:, None]  # [D, N]
    c = ph.field @ d.astype(jnp.float32)  # [S, N], zero off alive motor sites
    active = (c > 0.0) & (c == jnp.max(c, axis=0, keepdims=True))

    def layer(prev, per_layer):
        """Motor layer z from layer z − 1 (``prev`` bool[Y, X, N]; the sensors for z = 1)."""
        w, act, inv, active_z = per_layer
        pad = jnp.pad(prev, ((1, 1), (1, 1), (0, 0))).astype(jnp.float32)
        rows = pad[:, :-2] + pad[:, 1:-1] + pad[:, 2:]
        count = rows[:-2] + rows[1:-1] + rows[2:]  # [Y, X, N] exact small integers
        num = w[0, :, :, None] * pad[:ny, :nx]
        for j in range(1, 9):
            dy, dx = divmod(j, 3)
            num = num + w[j, :, :, None] * pad[dy:dy + ny, dx:dx + nx]
        out = apply_activation(num, jnp.maximum(1.0, count), act, inv) & active_z
        return out, out

    # one layer body for all Z layers (compiled once; the same arithmetic as Z copies)
    per_layer = (ph.w, ph.mot_act.reshape(3, nz, ny, nx, 1).transpose(1, 0, 2, 3, 4),
                 ph.mot_inv.reshape(nz, ny, nx, 1), active.reshape(nz, ny, nx, n))
    _, states = jax.lax.scan(layer, sensor.reshape(ny, nx, n) > 0, per_layer)
    state = states.reshape(n_sites, n)

    act_f = active.astype(jnp.float32)
    if n_sites <= _MAX_S_ONE_MATMUL:
        scale = 2.0 * (n_sites + 1)
        e = act_f * (1.0 + scale * (2.0 * state.astype(jnp.float32) - 1.0))
        bits = jnp.matmul(ph.vote, e, precision=jax.lax.Precision.HIGHEST) > 0.0
    else:
        n_act = ph.vote @ act_f
        n_on = ph.vote @ state.astype(jnp.float32)
        bits = (n_act > 0.0) & (2.0 * n_on >= n_act)
    return {"d": d, "c": c, "active": active, "state": state, "bits": bits}


def _flat(inputs: jax.Array) -> tuple[jax.Array, tuple[int, ...]]:
    lead = inputs.shape[:-1]
    return inputs.reshape(-1, inputs.shape[-1]), lead


def act_with_active(ph: Phenotype, inputs: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(bits bool[..., K], active bool[..., S]) for robots inputs bool/uint8[..., 41]."""
    flat, lead = _flat(inputs)
    t = _trace(ph, flat)
    return t["bits"].T.reshape(*lead, -1), t["active"].T.reshape(*lead, -1)


def act(ph: Phenotype, inputs: jax.Array) -> jax.Array:
    """bits bool[..., K]: triggered behaviours of robots inputs bool/uint8[..., 41]."""
    flat, lead = _flat(inputs)
    return _trace(ph, flat)["bits"].T.reshape(*lead, -1)


def act_population(ph: Phenotype, inputs: jax.Array) -> jax.Array:
    """bits bool[P, ..., K] for a population: ``ph`` with a leading axis P, inputs
    bool/uint8[P, ..., 41] (the robots of individual i share ``ph[i]``).

    Same values as ``jax.vmap(act)``, computed one individual at a time (``lax.map``) so each
    individual's intermediates stay in cache: about 1.5–2× faster on CPU at P × robots = 40,000.
    """
    return jax.lax.map(lambda a: act(*a), (ph, inputs))


def control_step(ph: Phenotype, inputs: jax.Array) -> tuple[jax.Array, jax.Array]:
    """One robot: (bits bool[K], active bool[S]) for inputs bool/uint8[41]."""
    bits, active = act_with_active(ph, inputs[None])
    return bits[0], active[0]


def trace(ph: Phenotype, inputs: jax.Array) -> dict[str, jax.Array]:
    """One robot's intermediates (for plots and tests): d bool[D], c float32[S],
    active bool[S], state bool[S], bits bool[K]."""
    return {k: v[..., 0] for k, v in _trace(ph, inputs[None]).items()}
