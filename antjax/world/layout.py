"""Floor layout of SPEC §1.1 / §6.1: perimeter, template partition lines, dumping area rings.

Painted with NumPy once per configuration (it is a constant of a world, not of a timestep); the
result is handed to the JAX simulator as arrays, so a layout can also be traced: ``paint_lines``
paints lines given as (traced) column / row masks on the line-free layout, for co-evolved cues.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

FLOOR, BLUE, RED, ORANGE = 0, 1, 2, 3
COLOUR_NAMES = ("floor", "blue", "red", "orange")


def dump_mask(width: int, height: int, origin: tuple[int, int], size: int) -> np.ndarray:
    """bool[height, width]: the ``size × size`` dumping-area cells, rings included."""
    mask = np.zeros((height, width), dtype=bool)
    ox, oy = origin
    mask[oy:oy + size, ox:ox + size] = True
    return mask


def partition_lines(width: int, height: int, partitions: int) -> tuple[list[int], list[int]]:
    """Columns and rows of the BLUE template lines: ``floor(k·W/n)``, k = 1..n−1, n = √parts."""
    n = int(round(np.sqrt(partitions)))
    return [k * width // n for k in range(1, n)], [k * height // n for k in range(1, n)]


def paint_colours(width: int, height: int, origin: tuple[int, int], size: int,
                  partitions: int) -> np.ndarray:
    """int8[height, width] floor colours, painted lines → perimeter → dumping area (SPEC §6.1)."""
    colour = np.full((height, width), FLOOR, dtype=np.int8)
    cols, rows = partition_lines(width, height, partitions)
    for c in cols:
        colour[1:height - 1, c] = BLUE
    for r in rows:
        colour[r, 1:width - 1] = BLUE
    colour[0, :] = colour[-1, :] = ORANGE
    colour[:, 0] = colour[:, -1] = ORANGE
    ox, oy = origin
    ys, xs = np.mgrid[0:size, 0:size]
    ring = np.minimum(np.minimum(xs, ys), np.minimum(size - 1 - xs, size - 1 - ys))
    colour[oy:oy + size, ox:ox + size] = np.select([ring == 0, ring == 1], [BLUE, RED], FLOOR)
    return colour


def line_free(width: int, height: int, origin: tuple[int, int], size: int) -> np.ndarray:
    """bool[height, width]: where a template line may be painted (SPEC §6.1): inside the
    perimeter ring and outside the dumping area."""
    inside = np.zeros((height, width), dtype=bool)
    inside[1:height - 1, 1:width - 1] = True
    return inside & ~dump_mask(width, height, origin, size)


def line_mask(positions: jax.Array, on: jax.Array, n: int) -> jax.Array:
    """bool[n]: the indices 0..n−1 holding a line of an on slot (``positions`` int[L],
    ``on`` bool[L]; equal positions paint one line)."""
    return jnp.any(on[:, None] & (positions[:, None] == jnp.arange(n)), axis=0)


def paint_lines(width: int, height: int, origin: tuple[int, int], size: int,
                columns: jax.Array, rows: jax.Array) -> jax.Array:
    """int8[height, width] floor colours with BLUE lines at the columns / rows whose mask is
    True (``columns`` bool[width], ``rows`` bool[height], may be traced), painted as SPEC §6.1
    says: lines, then the perimeter ring, then the dumping area over them. Equals
    ``paint_colours`` for the columns and rows of ``partition_lines``."""
    base = paint_colours(width, height, origin, size, 1)
    free = line_free(width, height, origin, size)
    line = jnp.asarray(columns, bool)[None, :] | jnp.asarray(rows, bool)[:, None]
    return jnp.where(line & free, jnp.int8(BLUE), jnp.asarray(base, jnp.int8))
