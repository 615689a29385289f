"""The behaviour table of SPEC §1.5 / §6.5.

Every behaviour is one row of numbers, so a single branch-free function executes any of them:
a translation in the robot's frame (lateral cells to the right, forward cells), a quarter turn
(+1 right, −1 left), whether a pickup follows a successful move, whether it is Dump, and for the
memory behaviours which bit they write and the value.
"""

from __future__ import annotations

import numpy as np

from antjax.encoding import N_MEMORY_BITS  # noqa: F401  (M1..M4, set and cleared here)

NAMES = (
    "dump", "move_forward", "turn_right", "turn_left",
    "set_bit_1", "clear_bit_1", "set_bit_2", "clear_bit_2",
    "set_bit_3", "clear_bit_3", "set_bit_4", "clear_bit_4",
    "slide_left", "slide_right", "diagonal_forward_left", "diagonal_forward_right",
    "pivot_left_front", "pivot_right_front", "pivot_left_rear", "pivot_right_rear",
)
DUMP = 0

# name: (lateral, forward, turn, pickup)
_MOTION = {
    "dump": (0, -1, -1, 0),  # drop, back one cell (no pickup), turn left even if blocked
    "move_forward": (0, 1, 0, 1),
    "turn_right": (0, 0, 1, 0),
    "turn_left": (0, 0, -1, 0),
    "slide_left": (-1, 0, 0, 1),
    "slide_right": (1, 0, 0, 1),
    "diagonal_forward_left": (-1, 1, 0, 1),
    "diagonal_forward_right": (1, 1, 0, 1),
    "pivot_left_front": (0, 1, -1, 1),  # rotation about the front-left cell's centre
    "pivot_right_front": (0, 1, 1, 1),  # ... front-right
    "pivot_left_rear": (-1, 0, -1, 1),  # ... rear-left
    "pivot_right_rear": (1, 0, 1, 1),  # ... rear-right
}


def _table() -> np.ndarray:
    rows = [(_MOTION[name] if name in _MOTION else (0, 0, 0, 0)) for name in NAMES]
    return np.array(rows, dtype=np.int32)


MOTION = _table()  # int32[20, 4]: lateral, forward, turn, pickup
IS_MEMORY = np.array([name.endswith(tuple(f"bit_{i}" for i in range(1, 5))) for name in NAMES])
MEMORY_BIT = np.array([(b - 4) // 2 if IS_MEMORY[b] else -1 for b in range(len(NAMES))])
