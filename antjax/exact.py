"""Float reductions that give the same bits on every device.

XLA is free to sum a reduction in any order, and does so differently per backend (a CPU
vectorises a row, a GPU sums in a tree of warps and blocks), so a float32 ``jnp.sum`` or
``jnp.mean`` may differ in its last bit between a CPU and a GPU run of the same seed, and the
GA's selection could then diverge. :func:`mean_last` adds in one fixed pairwise order written as
elementwise adds (``x[:h] + x[h:2h]``, which XLA never reassociates: IEEE addition is
correctly rounded everywhere and XLA does not enable fast math), then multiplies once by the
float32 reciprocal of n.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np


def sum_last(x: jnp.ndarray) -> jnp.ndarray:
    """Sum over the last axis in a fixed pairwise order: while more than one column is left,
    column j gets column j + h added for j < h = ⌊n / 2⌋ (an odd last column carried)."""
    while x.shape[-1] > 1:
        h = x.shape[-1] // 2
        rest = x[..., 2 * h:]
        x = jnp.concatenate([x[..., :h] + x[..., h:2 * h], rest], axis=-1)
    return x[..., 0]


def mean_last(x: jnp.ndarray) -> jnp.ndarray:
    """float32 mean over the last axis, the same bits on every device: :func:`sum_last` times
    the float32 reciprocal of n. A division by the constant n is not used because XLA may
    rewrite it into that multiplication on one backend and keep the division on another."""
    x = x.astype(jnp.float32)
    return sum_last(x) * (np.float32(1) / np.float32(x.shape[-1]))
