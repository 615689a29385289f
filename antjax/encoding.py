"""The numbers every engine agrees on: the controller's input bits and the episode counters.

The 41 input bits (SPEC §1.4, §6.4) are laid out as ``INPUT`` names them:

    V 0–3 | C 4–19 (one-hot FLOOR, BLUE, RED, ORANGE per cell) | S 20–21 | LP 22–24 (L, C, R)
    | LD 25–35 (one-hot 0..10) | M 36–39 | bias 40

The world's JAX sensors (``antjax.world.sensors``) write them, the controllers read them, the
native engine's kernels (``antjax.engine.kernels``) read and write them by the same names; code
that reads bits by meaning uses ``INPUT`` (``obs[..., INPUT.LP]``), never indices. ``COUNTERS``
are a world state's event counters in the one order every engine keeps them in (the JAX step's
tuple, the kernels' buffer, the metrics). A ground-floor module: it imports nothing of antjax,
so every floor (and numba's kernels, as compile-time constants) can take its numbers from here.
"""

from __future__ import annotations

from typing import NamedTuple

N_INPUTS = 41  # SPEC §1.4: the controller input vector, bias included
N_VIEW = 4  # cells of the row ahead (V1..V4, C1..C4)
N_COLOURS = 4  # FLOOR, BLUE, RED, ORANGE: the one-hot of each C cell
LP_LEFT, LP_CENTER, LP_RIGHT = 0, 1, 2  # the light's direction, LP's one-hot
LD_LEVELS = 11  # the light's distance levels 0..10, LD's one-hot
N_MEMORY_BITS = 4  # M1..M4


class InputLayout(NamedTuple):
    """Where each reading sits in the controller's input bits (SPEC §1.4, §6.4).

    Each field is the slice of its bits (``BIAS`` the index of the constant 1):
    ``V`` units ahead (left to right); ``C`` colours one-hot, cell-major, so cell j's colour c
    is bit ``C.start + N_COLOURS·j + c``; ``S`` sonar S1, S2; ``LP`` Left, Center, Right;
    ``LD`` one-hot distance level, bit ``LD.start + level``; ``M`` memory bits.
    """

    V: slice = slice(0, N_VIEW)
    C: slice = slice(N_VIEW, N_VIEW + N_VIEW * N_COLOURS)
    S: slice = slice(20, 22)
    LP: slice = slice(22, 25)
    LD: slice = slice(25, 25 + LD_LEVELS)
    M: slice = slice(36, 36 + N_MEMORY_BITS)
    BIAS: int = 40
    size: int = N_INPUTS

    def span(self, name: str) -> slice:
        """The slice of field ``name`` (``BIAS`` as a one-bit slice)."""
        v = getattr(self, name)
        return v if isinstance(v, slice) else slice(v, v + 1)

    def names(self) -> tuple[str, ...]:
        """The fields in bit order."""
        fields = [name for name in self._fields if name != "size"]
        return tuple(sorted(fields, key=lambda n: self.span(n).start))


INPUT = InputLayout()

# A world state's event counters (antjax.world.state.WorldState, SPEC §1.7 / §6.6 and
# docs/decisions.md), in the order of every engine; their indices in that order.
COUNTERS = ("handoffs", "delivered", "removed", "attempted", "blocked", "relayed")
HANDOFFS, DELIVERED, REMOVED, ATTEMPTED, BLOCKED, RELAYED = range(len(COUNTERS))
# An episode's integer totals: units inside the dumping area, units in the world, the counters.
COUNTS = ("inside", "total_units", *COUNTERS)
