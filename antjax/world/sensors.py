"""Sensors of SPEC §1.4 / §6.2–6.4 and the 41-bit controller input.

``observe(params, state)`` reads every robot at once from the state at the start of a step
(synchronous perception) and returns bool[N, 41]:

    V 0–3 | C 4–19 (one-hot FLOOR, BLUE, RED, ORANGE per cell) | S 20–21 | LP 22–24 (L, C, R)
    | LD 25–35 (one-hot 0..10) | M 36–39 | bias 40
"""

from __future__ import annotations

import jax.numpy as jnp

from antjax.world import geometry
from antjax.world.layout import ORANGE
from antjax.world.state import WorldParams, WorldState

LP_LEFT, LP_CENTER, LP_RIGHT = 0, 1, 2
LD_LEVELS = 11
# Angle comparisons accept exact boundary cases (φ = 45°, 90°) despite float rounding.
ANGLE_TOLERANCE_DEG = 1e-4


def _cells(pos, heading, offsets):
    """int32[N, C, 2] grid cells (x, y) of local cells given by offsets int32[4, C, 2]."""
    return pos[:, None, :] + jnp.asarray(offsets)[heading]


def _read(grid, cells, outside):
    """Grid values at cells int32[..., 2]; cells outside the grid read ``outside``."""
    h, w = grid.shape
    x, y = cells[..., 0], cells[..., 1]
    inside = (x >= 0) & (x < w) & (y >= 0) & (y < h)
    return jnp.where(inside, grid[jnp.clip(y, 0, h - 1), jnp.clip(x, 0, w - 1)], outside)


def occupied_by_other(pos, cells):
    """bool[N, C]: cell ``cells[i, c]`` lies in the block of a robot other than i."""
    n = pos.shape[0]
    d = cells[:, :, None, :] - pos[None, None, :, :]  # [N, C, N, 2]
    inside = jnp.all((d >= 0) & (d <= 1), axis=-1)
    other = ~jnp.eye(n, dtype=bool)[:, None, :]
    return jnp.any(inside & other, axis=-1)


def vision(params: WorldParams, state: WorldState):
    """V bool[N, 4] (units present) and C int32[N, 4] (floor colour) of the row ahead."""
    cells = _cells(state.pos, state.heading, geometry.ROW_AHEAD_OFFSETS)
    v = _read(state.resources, cells, 0) > 0
    c = _read(params.colour.astype(jnp.int32), cells, ORANGE)
    return v, c


def sonar(params: WorldParams, state: WorldState):
    """S bool[N, 2]: an obstacle (wall or another robot) within ``sonar_range`` ahead."""
    r = params.sonar_range
    offsets = geometry.local_cell_offsets(geometry.sonar_cells(r))
    cells = _cells(state.pos, state.heading, offsets)
    wall = ~_read(jnp.ones((params.height, params.width), bool), cells, False)
    hit = wall | occupied_by_other(state.pos, cells)
    return jnp.stack([hit[:, :r].any(-1), hit[:, r:].any(-1)], axis=-1)


def light(params: WorldParams, state: WorldState):
    """LP int32[N] (0 Left, 1 Center, 2 Right) and LD int32[N] (0..10), SPEC §6.3."""
    return light_of(params, params.beacon[None, :] - (state.pos + 1), state.heading)


def light_of(params: WorldParams, v, heading):
    """(LP, LD) int32[...] of robots whose centre sees the beacon at offset ``v`` int32[..., 2]
    (beacon − centre, grid units) with ``heading`` int32[...] (SPEC §6.3)."""
    f = jnp.asarray(geometry.FORWARD)[heading]
    r = jnp.asarray(geometry.RIGHT)[heading]
    vf, vr = jnp.sum(v * f, -1), jnp.sum(v * r, -1)
    phi = jnp.degrees(jnp.arctan2(vr.astype(jnp.float32), vf.astype(jnp.float32)))
    visible = params.beacon_on & (jnp.abs(phi) <= params.fov_half + ANGLE_TOLERANCE_DEG)
    centre = jnp.abs(phi) <= params.center_half + ANGLE_TOLERANCE_DEG
    lp = jnp.where(centre | ~visible, LP_CENTER, jnp.where(phi > 0, LP_RIGHT, LP_LEFT))
    d2 = jnp.sum(v * v, -1)
    diag2 = params.width**2 + params.height**2
    k = jnp.arange(1, LD_LEVELS, dtype=jnp.int32)
    within = 100 * d2[..., None] <= k ** 2 * diag2  # [..., 10]
    level = jnp.where(within.any(-1), jnp.argmax(within, -1) + 1, LD_LEVELS - 1)
    return lp.astype(jnp.int32), jnp.where(visible, level, 0).astype(jnp.int32)


def encode(v, c, s, lp, ld, memory):
    """bool[N, 41] controller input bits from the raw readings (SPEC §1.4 / §6.4)."""
    one_hot = lambda x, n: x[..., None] == jnp.arange(n)  # noqa: E731
    n = v.shape[0]
    return jnp.concatenate([
        v, one_hot(c, 4).reshape(n, 16), s, one_hot(lp, 3), one_hot(ld, LD_LEVELS),
        memory, jnp.ones((n, 1), bool),
    ], axis=-1)


def observe(params: WorldParams, state: WorldState):
    """bool[N, 41]: every robot's input bits, read from ``state``."""
    v, c = vision(params, state)
    lp, ld = light(params, state)
    return encode(v, c, sonar(params, state), lp, ld, state.memory)
