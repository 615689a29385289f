"""Develop a genome into the constant arrays of its control step (SPEC §2.4 cost note, §6.7).

``develop`` runs once per evaluation, outside the time loop. It first puts the genome's float
genes onto the 1/128 grid of SPEC §6.8 (``genome.snap_to_grid``: the identity for every genome
the tissue operators make; it makes a genome from elsewhere, e.g. an ES sample, evaluate
exactly too), so every array below holds grid values. Everything the per-timestep step needs
that depends only on the genome is folded in here, so ``forward.act`` is dense masked
arithmetic with no ``lax.cond``:

- the alive decision neurons gathered into ``max_decision`` slots (lowest site index first);
- the ``S × max_decision`` field matrix ``field[q, p] = conc_p·[‖q − p‖∞ ≤ radius_p]`` over the
  tissue lattice (clipped by it, own site included; SPEC §6.7), zero for empty slots;
- the motor weights arranged per layer as ``[Z, 9, Y, X]`` images, zeroed outside the lattice
  and at sites that hold no motor neuron, so the 3 × 3 window is a zero-padded shifted slice
  (``window_indices`` gives the same window as explicit gather indices + mask);
- every activation function encoded as ``(sign, lo, hi, invert)`` so that
  ``out = (lo ≤ sign·x < hi) XOR invert`` equals SPEC §2.3 exactly (``activation``); at a net
  input ``x = num / n`` it is evaluated without division as ``lo·n ≤ sign·num < hi·n``
  (``apply_activation``), exact in float32 on the grid (SPEC §6.8);
- the vote matrix ``vote[k, s] = 1`` for alive motor output neurons tagged ``k``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from antjax.config import TissueConfig
from antjax.pytree import static_field
from antjax.tissue.genome import (
    DECISION,
    DITCH,
    DOWN,
    MOTOR,
    MOUND,
    UP,
    Genome,
    site_coords,
    snap_to_grid,
)


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class Phenotype:
    """The developed tissue of one genome (a population adds leading axes to the arrays).

    D = max_decision slots, S sites, K behaviours, (X, Y, Z) the lattice.
    """

    lattice: tuple[int, int, int] = static_field()
    dec_valid: jax.Array = None  # bool[D] slot holds an alive decision neuron
    dec_site: jax.Array = None  # int32[D] its site (0 for empty slots)
    dec_u: jax.Array = None  # float32[D, 41] weights (0 for empty slots)
    dec_fn: jax.Array = None  # int32[D]
    dec_theta: jax.Array = None  # float32[D, 2]
    dec_conc: jax.Array = None  # float32[D] (0 for empty slots)
    dec_act: jax.Array = None  # float32[3, D] (sign, lo, hi) of the activation
    dec_inv: jax.Array = None  # bool[D] invert flag of the activation
    field: jax.Array = None  # float32[S, D] conc_p · [q in the cube of p], 0 off motor sites
    motor: jax.Array = None  # bool[S] alive motor neuron (hidden or output)
    w: jax.Array = None  # float32[Z, 9, Y, X] masked motor window weights
    mot_act: jax.Array = None  # float32[3, S] (sign, lo, hi) of the motor activations
    mot_inv: jax.Array = None  # bool[S]
    tag: jax.Array = None  # int32[S] output tag of alive motor neurons, else −1
    vote: jax.Array = None  # float32[K, S] one-hot tags of alive motor output neurons


def activation(fn: jax.Array, theta: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Encode SPEC §2.3 as ``((sign, lo, hi) float32[3, ...], invert bool[...])``.

    ``f(x) = (lo ≤ sign·x < hi) XOR invert``: down = [−∞ ≤ x < θ1]; up = [−∞ ≤ −x < −θ2]
    (x > θ2); ditch = NOT [min ≤ x < max]; mound = [−max ≤ −x < −min] (min < x ≤ max).
    fn: int32[...]; theta: float32[..., 2]. Exact: only negations, no rounding.
    """
    t1, t2 = theta[..., 0], theta[..., 1]
    lo, hi = jnp.minimum(t1, t2), jnp.maximum(t1, t2)
    inf = jnp.full_like(t1, jnp.inf)
    sign = jnp.where((fn == UP) | (fn == MOUND), -1.0, 1.0).astype(jnp.float32)
    a = jnp.select([fn == DOWN, fn == UP, fn == DITCH], [-inf, -inf, lo], -hi)
    b = jnp.select([fn == DOWN, fn == UP, fn == DITCH], [t1, -t2, hi], -lo)
    return jnp.stack([sign, a, b]), fn == DITCH


def apply_activation(num: jax.Array, n: jax.Array, act: jax.Array, inv: jax.Array) -> jax.Array:
    """bool: the encoded activation (``act`` float32[3, ...], ``inv``) at net input
    ``x = num / n`` for ``n ≥ 1``, without a division: ``(lo·n ≤ sign·num < hi·n) XOR inv``
    (``lo = −∞`` gives ``−∞``). Arrays broadcast.

    Exact on the grid of SPEC §6.8: ``num`` (a sum of at most 41 grid values times 0/1) and
    ``lo·n``, ``hi·n`` (a grid value times an integer n ≤ 41) are multiples of 1/128 of
    magnitude ≤ 41, i.e. k/128 with |k| ≤ 5248 < 2**24, which float32 holds exactly whatever the
    summation order; so each comparison is the exact comparison of the rationals.
    """
    y = act[0] * num
    return ((y >= act[1] * n) & (y < act[2] * n)) != inv


def field_matrix(g: Genome, cfg: TissueConfig, slots: jax.Array,
                 valid: jax.Array) -> jax.Array:
    """float32[S, D]: concentration released at every site q by each decision slot p."""
    xyz = jnp.asarray(site_coords(cfg))
    p = xyz[slots]  # [D, 3]
    dist = jnp.max(jnp.abs(xyz[:, None, :] - p[None, :, :]), axis=-1)  # [S, D]
    inside = dist <= g.radius[slots][None, :]
    return jnp.where(inside & valid[None, :], g.conc[slots][None, :], 0.0)


def window_indices(cfg: TissueConfig) -> tuple[np.ndarray, np.ndarray]:
    """(int32[S, 9], bool[S, 9]): for each site, the layer-below window position j =
    3(dy+1)+(dx+1) as an index into the layer below (X·Y positions; the sensor layer for
    tissue layer 1) and whether it lies inside the lattice."""
    nx, ny, _ = cfg.lattice
    xyz = site_coords(cfg)
    dy, dx = np.divmod(np.arange(9), 3)
    qx, qy = xyz[:, :1] + dx[None] - 1, xyz[:, 1:2] + dy[None] - 1
    ok = (qx >= 0) & (qx < nx) & (qy >= 0) & (qy < ny)
    idx = np.clip(qy, 0, ny - 1) * nx + np.clip(qx, 0, nx - 1)
    return idx.astype(np.int32), ok


# Jitted here, its configuration static: one trace per configuration for every program that
# develops genomes (scoring, champions, the memory check).
@functools.partial(jax.jit, static_argnames=("cfg",))
def develop(g: Genome, cfg: TissueConfig) -> Phenotype:
    """Phenotype of one genome (vmap for a population), its float genes put onto the grid
    first. Pure; jit/vmap-compatible."""
    nx, ny, nz = cfg.lattice
    g = snap_to_grid(g)
    is_dec = g.alive & (g.kind == DECISION)
    motor = g.alive & (g.kind == MOTOR)
    (slots,) = jnp.nonzero(is_dec, size=cfg.max_decision, fill_value=0)
    valid = jnp.arange(cfg.max_decision) < jnp.sum(is_dec)
    dec_fn, dec_theta = g.fn[slots], g.theta[slots]
    dec_act, dec_inv = activation(dec_fn, dec_theta)
    mot_act, mot_inv = activation(g.fn, g.theta)
    _, ok = window_indices(cfg)
    w = jnp.where(jnp.asarray(ok) & motor[:, None], g.w, 0.0)  # [S, 9]
    w = w.reshape(nz, ny, nx, 9).transpose(0, 3, 1, 2)
    tag = jnp.where(motor, g.tag, -1)
    vote = (tag[None, :] == jnp.arange(g.n_behaviours)[:, None]).astype(jnp.float32)
    return Phenotype(
        lattice=cfg.lattice,
        dec_valid=valid, dec_site=jnp.where(valid, slots, 0).astype(jnp.int32),
        dec_u=jnp.where(valid[:, None], g.u[slots], 0.0),
        dec_fn=dec_fn, dec_theta=dec_theta,
        dec_conc=jnp.where(valid, g.conc[slots], 0.0),
        dec_act=dec_act, dec_inv=dec_inv,
        field=jnp.where(motor[:, None], field_matrix(g, cfg, slots, valid), 0.0),
        motor=motor, w=w, mot_act=mot_act, mot_inv=mot_inv, tag=tag, vote=vote,
    )
