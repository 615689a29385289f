"""Robot-local geometry (SPEC §1.3, §6.2): headings, frames and the cells a robot senses.

A robot's block is 2 × 2 cells with its centre on the grid vertex (x+1, y+1), where (x, y) is
the block's north-west cell. A cell is named in the robot's frame by doubled half-integer
offsets (A, B) = (2a, 2b): lateral to the right and forward, each odd. In the grid that cell is

    (x + (A·r_x + B·f_x + 1) / 2,  y + (A·r_y + B·f_y + 1) / 2)

with f the forward and r the right unit vector of the heading. All tables are NumPy constants,
indexed by heading, so the simulator gathers them instead of branching.
"""

from __future__ import annotations

import numpy as np

N, E, S, W = 0, 1, 2, 3
FORWARD = np.array([(0, -1), (1, 0), (0, 1), (-1, 0)], dtype=np.int32)  # f[h] as (dx, dy)
RIGHT = np.roll(FORWARD, -1, axis=0)  # r[h]: f turned 90° clockwise

FRONT_LEFT, FRONT_RIGHT = (-1, 1), (1, 1)  # doubled local offsets of the block's front row
ROW_AHEAD = ((-3, 3), (-1, 3), (1, 3), (3, 3))  # V1..V4 / C1..C4, left to right


def local_cell_offsets(cells: tuple[tuple[int, int], ...]) -> np.ndarray:
    """int32[4, len(cells), 2]: per heading, (dx, dy) of each local cell from the NW cell."""
    out = np.zeros((4, len(cells), 2), dtype=np.int32)
    for h in range(4):
        f, r = FORWARD[h], RIGHT[h]
        for k, (a2, b2) in enumerate(cells):
            out[h, k] = (a2 * r + b2 * f + 1) // 2
    return out


def sonar_cells(sonar_range: int) -> tuple[tuple[int, int], ...]:
    """Doubled local offsets of the sonar cells: S1 (a = −½) then S2 (a = +½), b = ½ + k."""
    ahead = [1 + 2 * k for k in range(1, sonar_range + 1)]
    return tuple((-1, b) for b in ahead) + tuple((1, b) for b in ahead)


ROW_AHEAD_OFFSETS = local_cell_offsets(ROW_AHEAD)  # int32[4, 4, 2]
FRONT_ROW_OFFSETS = local_cell_offsets((FRONT_LEFT, FRONT_RIGHT))  # int32[4, 2, 2]
