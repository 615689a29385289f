"""Sensors of SPEC §1.4 / §6.2–6.4 and the 41-bit controller input.

``observe(params, state)`` reads every robot at once from the state at the start of a step
(synchronous perception) and returns bool[N, 41], laid out as ``INPUT`` names it:

    V 0–3 | C 4–19 (one-hot FLOOR, BLUE, RED, ORANGE per cell) | S 20–21 | LP 22–24 (L, C, R)
    | LD 25–35 (one-hot 0..10) | M 36–39 | bias 40

The layout and its constants live in ``antjax.encoding`` (the native engine reads the same
names); code that reads input bits uses ``INPUT`` (``obs[..., INPUT.LP]``) instead of indices.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np

from antjax.encoding import INPUT, LD_LEVELS, LP_CENTER, LP_LEFT, LP_RIGHT, N_COLOURS, N_VIEW
from antjax.world import geometry
from antjax.world.layout import ORANGE
from antjax.world.state import WorldParams, WorldState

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
    """LP int32[N] (0 Left, 1 Center, 2 Right) and LD int32[N] (0..10), SPEC §6.3.

    Read from :func:`host_light_table` when the world's light settings are known at trace
    time (the JAX engine's evaluation, ``rollout`` of a fixed world), so no device's float32
    ``atan2`` can flip a reading; computed in place by ``light_of`` when they are traced."""
    v = params.beacon[None, :] - (state.pos + 1)
    table = host_light_table(params)
    if table is None:
        return light_of(params, v, state.heading)
    packed = table[state.heading, v[:, 1] + params.height, v[:, 0] + params.width]
    return packed & 3, packed >> 2


def host_light_table(params: WorldParams) -> jax.Array | None:
    """int32[4, 2H + 1, 2W + 1]: ``LP | LD << 2`` of ``light_of`` for heading h and
    beacon − centre (vx, vy) at ``[h, vy + H, vx + W]``, computed once on the host CPU
    (None when ``beacon_on``, ``fov_half``, ``center_half`` or ``beacon_reach2`` are traced)."""
    fields = (params.beacon_on, params.fov_half, params.center_half, params.beacon_reach2)
    if any(isinstance(a, jax.core.Tracer) for a in fields):
        return None
    key = (params.width, params.height, *(np.asarray(a).item() for a in fields))
    return jnp.asarray(_light_table(*key))


@functools.lru_cache(maxsize=64)
def _light_table(width: int, height: int, beacon_on: bool, fov_half: float,
                 center_half: float, beacon_reach2: int) -> np.ndarray:
    # compiled ahead of time and called on CPU-committed arrays, so that inside a trace it
    # runs now (a jit call there would be staged, ensure_compile_time_eval runs op by op)
    on_cpu = jax.sharding.SingleDeviceSharding(jax.local_devices(backend="cpu")[0])
    args = [np.asarray(beacon_on, bool), np.float32(fov_half), np.float32(center_half),
            np.int32(beacon_reach2)]
    program = _light_program.lower(width, height, *(
        jax.ShapeDtypeStruct((), a.dtype, sharding=on_cpu) for a in args)).compile()
    return np.asarray(program(*args))


@functools.partial(jax.jit, static_argnums=(0, 1))
def _light_program(width, height, beacon_on, fov_half, center_half, beacon_reach2):
    """The packed table of ``host_light_table`` as one compiled program (a few ms; cached)."""
    p = WorldParams(width=width, height=height, n_robots=1, n_resources=0, capacity=1,
                    n_behaviours=1, sonar_range=1, timesteps=1, beacon_on=beacon_on,
                    fov_half=fov_half, center_half=center_half, beacon_reach2=beacon_reach2)
    vy, vx = np.mgrid[-height:height + 1, -width:width + 1]
    v = jnp.asarray(np.stack([vx, vy], -1), jnp.int32)
    lp, ld = jax.vmap(lambda h: light_of(p, v, jnp.full(v.shape[:-1], h)))(jnp.arange(4))
    return lp | (ld << 2)


def light_of(params: WorldParams, v, heading):
    """(LP, LD) int32[...] of robots whose centre sees the beacon at offset ``v`` int32[..., 2]
    (beacon − centre, grid units) with ``heading`` int32[...] (SPEC §6.3)."""
    f = jnp.asarray(geometry.FORWARD)[heading]
    r = jnp.asarray(geometry.RIGHT)[heading]
    vf, vr = jnp.sum(v * f, -1), jnp.sum(v * r, -1)
    phi = jnp.degrees(jnp.arctan2(vr.astype(jnp.float32), vf.astype(jnp.float32)))
    d2 = jnp.sum(v * v, -1)
    in_reach = (params.beacon_reach2 < 0) | (d2 <= params.beacon_reach2)
    visible = (params.beacon_on & (jnp.abs(phi) <= params.fov_half + ANGLE_TOLERANCE_DEG)
               & in_reach)
    centre = jnp.abs(phi) <= params.center_half + ANGLE_TOLERANCE_DEG
    lp = jnp.where(centre | ~visible, LP_CENTER, jnp.where(phi > 0, LP_RIGHT, LP_LEFT))
    diag2 = params.width**2 + params.height**2
    k = jnp.arange(1, LD_LEVELS, dtype=jnp.int32)
    within = 100 * d2[..., None] <= k ** 2 * diag2  # [..., 10]
    level = jnp.where(within.any(-1), jnp.argmax(within, -1) + 1, LD_LEVELS - 1)
    return lp.astype(jnp.int32), jnp.where(visible, level, 0).astype(jnp.int32)


def encode(v, c, s, lp, ld, memory):
    """bool[N, 41] controller input bits from the raw readings, laid out as ``INPUT``."""
    one_hot = lambda x, n: x[..., None] == jnp.arange(n)  # noqa: E731
    n = v.shape[0]
    parts = {"V": v, "C": one_hot(c, N_COLOURS).reshape(n, N_VIEW * N_COLOURS), "S": s,
             "LP": one_hot(lp, 3), "LD": one_hot(ld, LD_LEVELS), "M": memory,
             "BIAS": jnp.ones((n, 1), bool)}
    end = 0
    for name in INPUT.names():  # the fields tile 0..size−1 in bit order (checked at trace time)
        span = INPUT.span(name)
        assert span.start == end and parts[name].shape[-1] == span.stop - span.start, name
        end = span.stop
    assert end == INPUT.size
    return jnp.concatenate([parts[name] for name in INPUT.names()], axis=-1)


def observe(params: WorldParams, state: WorldState):
    """bool[N, 41]: every robot's input bits, read from ``state``."""
    v, c = vision(params, state)
    lp, ld = light(params, state)
    return encode(v, c, sonar(params, state), lp, ld, state.memory)
