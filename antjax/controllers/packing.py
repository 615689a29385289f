"""A controller kind's face to the native engine: its phenotypes as one block of integers.

The native engine (``antjax.engine``) runs every controller kind through one generic slot: a
kind name (``Policy.native_kind``, which picks the kernel's control step) and a
:class:`Packed` — each individual's fields flattened into one row of int32 words, and a header
of the fields' offsets in that row followed by the kind's sizes. A kind lists its fields in an
order its kernel names (``ANT_FIELDS`` in ``antjax.controllers.ant`` and so on) and packs them
with :func:`pack`; the kernel reads field f of individual p at ``words[p, header[f] + i]``. Gene
values are integers in the kind's exact units (SPEC §6.8's 1/128 for the tissue, 2**-14 for
FC / PC, 2**-10 for NEAT), so both engines compute the same bits.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

BIG = 1 << 30  # stands for ±∞ thresholds (every net input in these units is below 2**20)


class Packed(NamedTuple):
    """One kind's phenotypes [P] for the native kernels (a pytree of int32 arrays)."""

    words: jax.Array  # int32[P, G]: each individual's fields, flattened, in the kind's order
    header: jax.Array  # int32[F + E]: the F fields' offsets in a row of words, then E sizes


def pack(fields: list, sizes: tuple[int, ...] = ()) -> Packed:
    """``Packed`` of ``fields`` (int arrays with a leading axis P, in the kind's field order)
    and the kind's ``sizes`` (static ints its kernel needs: lattice, counts of neurons…)."""
    p = fields[0].shape[0]
    flat = [jnp.asarray(f, jnp.int32).reshape(p, -1) for f in fields]
    offsets = np.cumsum([0] + [f.shape[1] for f in flat[:-1]])
    return Packed(jnp.concatenate(flat, axis=1), jnp.asarray([*offsets, *sizes], jnp.int32))


def scaled(x: jax.Array, scale: float) -> jax.Array:
    """int32 ``x · scale`` (exact for grid values), with ±∞ as ±``BIG``."""
    x = jnp.where(jnp.isposinf(x), BIG, jnp.where(jnp.isneginf(x), -BIG, jnp.round(x * scale)))
    return x.astype(jnp.int32)
