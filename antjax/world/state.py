"""World parameters and state as JAX pytrees (SPEC §1, §6).

``WorldParams`` splits what sets array shapes (static: grid size, robot count, capacity, K,
number of resources, episode length) from what may be traced or vmapped (the floor layout, the
beacon). ``WorldState`` is everything that changes during an episode, plus the running metric
counters of SPEC §1.7 / §6.6.

Conventions: grids are indexed ``[y, x]``; a robot's pose is the north-west cell ``(x, y)`` of
its 2 × 2 block and a heading in {0: N, 1: E, 2: S, 3: W}.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import jax
import jax.numpy as jnp
import numpy as np

from antjax.config import WorldConfig
from antjax.pytree import static_field
from antjax.world import layout

NO_DROPPER = -1
NO_LOAD = -1  # load_from of a robot that carries nothing (or a load of unknown origin)
# A cell packs (units << 9) | (offered << 8) | (last dropper + 1): one gather per cell access.
DROPPER_BITS = 8
MAX_ROBOTS = (1 << DROPPER_BITS) - 1
OFFERED = 1 << DROPPER_BITS  # the cell's last drop was a relay offer (docs/decisions.md)
UNIT_SHIFT = DROPPER_BITS + 1
DROP_MASK = OFFERED | MAX_ROBOTS  # the bits that describe the cell's last drop


def pack_cells(resources, last_dropper, offered=False):
    """int32[H, W] cells from unit counts, last droppers (−1 = none) and offered flags."""
    resources = jnp.asarray(resources, jnp.int32)
    flag = jnp.asarray(offered, bool).astype(jnp.int32) << DROPPER_BITS
    return (resources << UNIT_SHIFT) | flag | (jnp.asarray(last_dropper, jnp.int32) + 1)


def cell_units(cells):
    """Unit counts of packed cells."""
    return cells >> UNIT_SHIFT


def cell_dropper(cells):
    """Last dropper (−1 = none) of packed cells."""
    return (cells & MAX_ROBOTS) - 1


def cell_offered(cells):
    """Whether the last drop onto packed cells was a relay offer."""
    return (cells & OFFERED) != 0


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class WorldParams:
    """Constants of a world. Static fields fix shapes; array fields may be traced."""

    width: int = static_field()
    height: int = static_field()
    n_robots: int = static_field()
    n_resources: int = static_field()
    capacity: int = static_field()
    n_behaviours: int = static_field()
    sonar_range: int = static_field()
    timesteps: int = static_field()
    colour: jax.Array = None  # int8[H, W] floor colour codes (layout.FLOOR..ORANGE)
    dump_box: jax.Array = None  # int32[4] dumping area x0, y0, x1, y1 (end exclusive)
    beacon: jax.Array = None  # int32[2] grid vertex (x, y)
    beacon_on: jax.Array = None  # bool[]
    handoffs_on: jax.Array = None  # bool[]: robots may pick up units others dropped outside
    relays_on: jax.Array = None  # bool[]: ... and units from others' relay offers
    relay_ring: jax.Array = None  # int32[] cells: the nearest ring a relay offer may lie in
    fov_half: jax.Array = None  # float32[] half field of view, degrees
    center_half: jax.Array = None  # float32[] |bearing| read as Center, degrees
    beacon_reach2: jax.Array = None  # int32[] largest d² (cells²) the beacon is seen at; −1: any

    def in_dump_xy(self, x, y):
        """bool: cell (x, y) lies in the dumping area (rings included); broadcasts."""
        x0, y0, x1, y1 = (self.dump_box[k] for k in range(4))
        return (x >= x0) & (x < x1) & (y >= y0) & (y < y1)

    def dump_distance_xy(self, x, y):
        """int32: Chebyshev distance of cell (x, y) to the dumping area (0 inside, 1 on the
        ring of cells just outside, ...); broadcasts."""
        x0, y0, x1, y1 = (self.dump_box[k] for k in range(4))
        dx = jnp.maximum(jnp.maximum(x0 - x, x - (x1 - 1)), 0)
        dy = jnp.maximum(jnp.maximum(y0 - y, y - (y1 - 1)), 0)
        return jnp.maximum(dx, dy)

    @property
    def in_dump(self):
        """bool[H, W] dumping-area mask."""
        ys, xs = jnp.mgrid[0:self.height, 0:self.width]
        return self.in_dump_xy(xs, ys)

    @classmethod
    def from_config(cls, cfg: WorldConfig) -> WorldParams:
        colour = layout.paint_colours(cfg.width, cfg.height, cfg.dump_origin, cfg.dump_size,
                                      cfg.partitions)
        (ox, oy), size = cfg.dump_origin, cfg.dump_size
        return cls(
            width=cfg.width, height=cfg.height, n_robots=cfg.n_robots,
            n_resources=cfg.n_resources, capacity=cfg.capacity,
            n_behaviours=cfg.n_behaviours, sonar_range=cfg.sonar_range,
            timesteps=cfg.timesteps,
            colour=jnp.asarray(colour, jnp.int8),
            dump_box=jnp.asarray([ox, oy, ox + size, oy + size], jnp.int32),
            beacon=jnp.asarray(cfg.beacon_vertex, jnp.int32),
            beacon_on=jnp.asarray(cfg.beacon_on),
            handoffs_on=jnp.asarray(cfg.handoffs),
            relays_on=jnp.asarray(cfg.relays),
            relay_ring=jnp.asarray(cfg.relay_ring, jnp.int32),
            fov_half=jnp.asarray(cfg.fov / 2, jnp.float32),
            center_half=jnp.asarray(cfg.center_halfwidth, jnp.float32),
            beacon_reach2=jnp.asarray(cfg.beacon_reach2, jnp.int32),
        )


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class WorldState:
    """One world at one instant. N robots, H × W grid; all counters are episode totals."""

    cells: jax.Array  # int32[H, W] packed units, offered flag, last dropper (see pack_cells)
    pos: jax.Array  # int32[N, 2] north-west cell (x, y) of each robot's block
    heading: jax.Array  # int32[N] 0 N, 1 E, 2 S, 3 W
    carried: jax.Array  # int32[N] units in the scoop
    load_from: jax.Array  # int32[N] min dump distance of its load's pickup cells, or NO_LOAD
    relay_load: jax.Array  # int32[N] units in the scoop taken from relay offers
    memory: jax.Array  # bool[N, 4] memory bits M1..M4
    t: jax.Array  # int32[] timesteps taken
    total_units: jax.Array  # int32[] units in the world (fitness denominator)
    handoffs: jax.Array  # int32[] units picked outside the dump from another robot's drop
    delivered: jax.Array  # int32[] units dropped onto dumping-area cells (gross)
    removed: jax.Array  # int32[] units picked up from dumping-area cells (antagonism)
    attempted: jax.Array  # int32[] translation attempts
    blocked: jax.Array  # int32[] blocked translation attempts
    relayed: jax.Array  # int32[] relayed units delivered into the dump (docs/decisions.md)

    @property
    def n_robots(self) -> int:
        return self.pos.shape[-2]

    @property
    def resources(self):
        """int32[..., H, W] units on the floor per cell."""
        return cell_units(self.cells)

    @property
    def last_dropper(self):
        """int32[..., H, W] robot that last dropped units on the cell, or −1."""
        return cell_dropper(self.cells)

    @property
    def offered(self):
        """bool[..., H, W] whether the cell's last drop was a relay offer."""
        return cell_offered(self.cells)


def state_from_arrays(resources, pos, heading, carried=None, memory=None, last_dropper=None,
                      offered=None, load_from=None, relay_load=None) -> WorldState:
    """Build a state from explicit arrays (for hand-worked cases and reference checks).

    ``resources`` int[H, W], ``pos`` int[N, 2] as (x, y), ``heading`` int[N]; ``carried`` int[N]
    and ``memory`` bool[N, 4] default to zeros, ``last_dropper`` to -1 everywhere, ``offered``
    bool[H, W] to False (no offers), ``load_from`` int[N] to ``NO_LOAD`` (a load of unknown
    origin: its drops are no offers) and ``relay_load`` int[N] to zeros (nothing carried
    through relays). Counters start at 0 and the fitness denominator is floor plus carried
    units.
    """
    resources = jnp.asarray(resources, jnp.int32)
    pos = jnp.asarray(pos, jnp.int32).reshape(-1, 2)
    n = pos.shape[0]

    def per_robot(v, fill):
        return jnp.full(n, fill, jnp.int32) if v is None else jnp.asarray(v, jnp.int32).reshape(n)

    carried = per_robot(carried, 0)
    memory = jnp.zeros((n, 4), bool) if memory is None else jnp.asarray(memory, bool)
    if last_dropper is None:
        last_dropper = jnp.full(resources.shape, NO_DROPPER, jnp.int32)
    offered = jnp.zeros(resources.shape, bool) if offered is None else offered
    zero = jnp.zeros((), jnp.int32)
    return WorldState(
        cells=pack_cells(resources, last_dropper, offered), pos=pos,
        heading=jnp.asarray(heading, jnp.int32).reshape(n), carried=carried,
        load_from=per_robot(load_from, NO_LOAD), relay_load=per_robot(relay_load, 0),
        memory=memory, t=zero, total_units=resources.sum() + carried.sum(), handoffs=zero,
        delivered=zero, removed=zero, attempted=zero, blocked=zero, relayed=zero,
    )


def state_dict(state: WorldState) -> dict:
    """A state as a dict of NumPy arrays with unpacked ``resources``, ``last_dropper`` and
    ``offered``."""
    out = {f.name: np.asarray(getattr(state, f.name)) for f in fields(state) if f.name != "cells"}
    return out | {"resources": np.asarray(state.resources),
                  "last_dropper": np.asarray(state.last_dropper),
                  "offered": np.asarray(state.offered)}


def to_numpy(tree):
    """A pytree of JAX arrays as NumPy arrays (for the reference and for rendering)."""
    return jax.tree_util.tree_map(np.asarray, tree)
