"""Start states that exercise the relay tracking (docs/decisions.md, issue 13) from step one.

Random behaviour bits rarely relay a unit (which is the point of the rule), so the parity tests
start some episodes from ``reset`` states given random loads of random origin and a floor with
random last droppers and offered flags: drops then become offers, pickups relay pickups, and
relayed deliveries happen within a few dozen steps. No robot starts with a relay load, so
relayed ≤ hand-offs still holds (tests/invariants.py).
"""

from __future__ import annotations

import jax
import numpy as np

from antjax.world.state import NO_LOAD, WorldState, state_dict, state_from_arrays

MAX_ORIGIN = 8  # load origins are drawn from 0..MAX_ORIGIN cells from the dumping area


def busy_starts(start: WorldState, capacity: int, rng: np.random.Generator) -> WorldState:
    """``start`` (states [B] from ``reset``) with a random load in 0..``capacity`` per robot
    picked up 0..``MAX_ORIGIN`` cells from the dump, a random last dropper (or none) on every
    cell holding units and the offered flag on about half of those with a dropper."""
    s = state_dict(start)
    b, n = s["carried"].shape
    carried = rng.integers(0, capacity + 1, (b, n))
    load_from = np.where(carried > 0, rng.integers(0, MAX_ORIGIN + 1, (b, n)), NO_LOAD)
    dropper = np.where(s["resources"] > 0, rng.integers(-1, n, s["resources"].shape), -1)
    offered = (dropper >= 0) & (rng.random(dropper.shape) < 0.5)
    return jax.vmap(state_from_arrays)(s["resources"], s["pos"], s["heading"], carried,
                                       s["memory"], dropper, offered, load_from,
                                       np.zeros((b, n), np.int32))
