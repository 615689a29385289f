"""One timestep of SPEC §1.6 / §6.5: sequential actuation of every robot's triggered behaviours.

Robots act one after another (``robot_order``); each runs its triggered behaviours in execution
order, seeing earlier robots' new positions. Every non-memory behaviour is executed by one
branch-free function driven by a row of ``behaviours.MOTION``; memory writes have no effect
within the step, so they are applied afterwards in closed form (the later in execution order
wins).

Speed: the acting robot is selected with a one-hot mask (elementwise, fusable) rather than a
dynamic index, and every grid access is one gather and one scatter of the two front-row cells
of the packed grid (units and last dropper share an int32, see ``state.pack_cells``).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from antjax.world import behaviours, geometry
from antjax.world.state import (
    DROPPER_BITS,
    MAX_ROBOTS,
    WorldParams,
    WorldState,
    cell_dropper,
    cell_units,
)


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class _Acting:
    """Mutable view of the world while robots act (all arrays; grid flat)."""

    cells: jax.Array  # int32[H·W] packed units / last dropper
    pos: jax.Array  # int32[N, 2]
    heading: jax.Array  # int32[N]
    carried: jax.Array  # int32[N]
    counters: jax.Array  # int32[5]: delivered, handoffs, removed, attempted, blocked


DELIVERED, HANDOFFS, REMOVED, ATTEMPTED, BLOCKED = range(5)
ROBOT_UNROLL = 4  # robots per unrolled loop iteration: ~25 % faster, longer compile


def _pick(sel, x):
    """Row of ``x`` [N, ...] selected by the one-hot ``sel`` bool[N]."""
    mask = sel.reshape(sel.shape + (1,) * (x.ndim - 1))
    return jnp.sum(jnp.where(mask, x, 0), axis=0)


def _put(sel, x, value):
    """``x`` with the row selected by ``sel`` replaced by ``value``."""
    mask = sel.reshape(sel.shape + (1,) * (x.ndim - 1))
    return jnp.where(mask, value, x)


def _block_free(params: WorldParams, pos, sel, dest):
    """bool[]: the 2 × 2 block at ``dest`` is inside the grid and overlaps no other robot."""
    inside = ((dest[0] >= 0) & (dest[0] <= params.width - 2)
              & (dest[1] >= 0) & (dest[1] <= params.height - 2))
    overlap = jnp.all(jnp.abs(pos - dest[None, :]) <= 1, axis=-1) & ~sel
    return inside & ~overlap.any()


def _front_row(params: WorldParams, pos_i, heading_i):
    """Front-left and front-right cells: flat indices int32[2] and dumping-area flags bool[2]."""
    xy = pos_i[None, :] + jnp.asarray(geometry.FRONT_ROW_OFFSETS)[heading_i]
    x, y = xy[:, 0], xy[:, 1]
    return y * params.width + x, params.in_dump_xy(x, y)


def _dump(params: WorldParams, a: _Acting, i, sel, active) -> _Acting:
    """If ``active``: drop every carried unit on the front row, alternating from the left."""
    idx, in_dump = _front_row(params, _pick(sel, a.pos), _pick(sel, a.heading))
    load = jnp.where(active, _pick(sel, a.carried), 0)
    amounts = jnp.stack([(load + 1) // 2, load // 2])
    old = a.cells[idx]
    dropper = jnp.where(amounts > 0, i + 1, old & MAX_ROBOTS)
    new = ((cell_units(old) + amounts) << DROPPER_BITS) | dropper
    return dataclasses.replace(
        a, cells=a.cells.at[idx].set(new, unique_indices=True),
        carried=_put(sel, a.carried, _pick(sel, a.carried) - load),
        counters=a.counters.at[DELIVERED].add(jnp.sum(jnp.where(in_dump, amounts, 0))))


def _pickup(params: WorldParams, a: _Acting, i, sel, active) -> _Acting:
    """If ``active``: fill the scoop from the front-left cell, then the front-right (§6.5)."""
    idx, in_dump = _front_row(params, _pick(sel, a.pos), _pick(sel, a.heading))
    old = a.cells[idx]
    piles, last = cell_units(old), cell_dropper(old)
    carried = _pick(sel, a.carried)
    room = jnp.where(active, params.capacity - carried, 0)
    take_left = jnp.minimum(piles[0], room)
    take = jnp.stack([take_left, jnp.minimum(piles[1], room - take_left)])
    handed = (~in_dump) & (last >= 0) & (last != i)
    counters = (a.counters.at[HANDOFFS].add(jnp.sum(jnp.where(handed, take, 0)))
                .at[REMOVED].add(jnp.sum(jnp.where(in_dump, take, 0))))
    return dataclasses.replace(
        a, cells=a.cells.at[idx].set(old - (take << DROPPER_BITS), unique_indices=True),
        carried=_put(sel, a.carried, carried + jnp.sum(take)), counters=counters)


def _row(b):
    """The behaviour's (lateral, forward, turn, pickup): Python ints when ``b`` is static."""
    if isinstance(b, int):
        return tuple(int(v) for v in behaviours.MOTION[b])
    return tuple(jnp.asarray(behaviours.MOTION)[b, k] for k in range(4))


def _run_behaviour(params: WorldParams, b, triggered, i, sel, a: _Acting) -> _Acting:
    """Execute behaviour ``b`` for robot ``i`` (one-hot ``sel``) if ``triggered``.

    ``b`` is a Python int (static execution order: code for effects the behaviour cannot have
    is not emitted) or a traced index (evolved execution order).
    """
    lateral, forward, turn, pickup = _row(b)
    static = isinstance(b, int)
    is_dump = triggered & (b == behaviours.DUMP)
    if not static or b == behaviours.DUMP:
        a = _dump(params, a, i, sel, is_dump)

    pos_i, h = _pick(sel, a.pos), _pick(sel, a.heading)
    translates = triggered & ((lateral != 0) | (forward != 0))
    moved = translates
    if not static or lateral or forward:
        dest = (pos_i + lateral * jnp.asarray(geometry.RIGHT)[h]
                + forward * jnp.asarray(geometry.FORWARD)[h])
        moved = translates & _block_free(params, a.pos, sel, dest)
        a = dataclasses.replace(
            a, pos=_put(sel, a.pos, jnp.where(moved, dest, pos_i)),
            counters=a.counters.at[ATTEMPTED].add(translates).at[BLOCKED].add(
                translates & ~moved))
    if not static or turn:
        turns = triggered & (~translates | moved | is_dump)
        new_h = jnp.where(turns, (h + turn) % 4, h)
        a = dataclasses.replace(a, heading=_put(sel, a.heading, new_h))
    if not static or pickup:
        a = _pickup(params, a, i, sel, moved & (pickup > 0))
    return a


def _motion_order(behaviour_order):
    """int32[K − 8]: the non-memory behaviours in execution order."""
    is_memory = jnp.asarray(behaviours.IS_MEMORY)[behaviour_order]
    keep = jnp.argsort(is_memory, stable=True)[: behaviour_order.shape[0] - 8]
    return behaviour_order[keep]


def _memory_after(memory, bits, behaviour_order):
    """bool[N, 4]: memory bits after the step; the last triggered write of a bit wins."""
    k = behaviour_order.shape[0]
    rank = jnp.zeros(k, jnp.int32).at[behaviour_order].set(jnp.arange(k, dtype=jnp.int32))
    out = []
    for bit in range(behaviours.N_MEMORY_BITS):
        s, c = 4 + 2 * bit, 5 + 2 * bit
        set_on, clear_on = bits[:, s], bits[:, c]
        set_wins = set_on & (~clear_on | (rank[s] > rank[c]))
        out.append(jnp.where(set_wins, True, jnp.where(clear_on, False, memory[:, bit])))
    return jnp.stack(out, axis=-1)


def robot_order_from(key_or_order, n_robots: int):
    """int32[N]: an explicit robot order, or a random permutation drawn from a PRNG key."""
    x = jnp.asarray(key_or_order)
    if jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key) or x.dtype == jnp.uint32:
        return jnp.argsort(jax.random.bits(x, (n_robots,))).astype(jnp.int32)
    return x.astype(jnp.int32)


def step(params: WorldParams, state: WorldState, bits, key_or_order,
         behaviour_order=None) -> WorldState:
    """Advance one timestep.

    ``bits`` bool[N, K] triggered behaviours (from ``observe`` of this state); ``key_or_order``
    a PRNG key (random robot order) or int[N] with ``order[j]`` the j-th robot to act;
    ``behaviour_order`` int[K], the execution order (default 0..K−1, the basis order).
    """
    n, k = state.n_robots, params.n_behaviours
    bits = jnp.asarray(bits, bool).reshape(n, k)
    order = robot_order_from(key_or_order, n)
    static_order = behaviour_order is None
    if static_order:
        behaviour_order = jnp.arange(k, dtype=jnp.int32)
        motion = [b for b in range(k) if not behaviours.IS_MEMORY[b]]
    else:
        behaviour_order = jnp.asarray(behaviour_order, jnp.int32)
        motion = _motion_order(behaviour_order)

    def act(j, a):
        i = order[j]
        sel = jnp.arange(n) == i
        bits_i = _pick(sel, bits)
        if static_order:  # unrolled, each behaviour's code specialised
            for b in motion:
                a = _run_behaviour(params, b, bits_i[b], i, sel, a)
            return a
        return jax.lax.fori_loop(  # one generic body keeps compile time small
            0, motion.shape[0],
            lambda p, a: _run_behaviour(params, motion[p], bits_i[motion[p]], i, sel, a), a)

    a = _Acting(cells=state.cells.reshape(-1), pos=state.pos, heading=state.heading,
                carried=state.carried,
                counters=jnp.stack([state.delivered, state.handoffs, state.removed,
                                    state.attempted, state.blocked]).astype(jnp.int32))
    a = jax.lax.fori_loop(0, n, act, a, unroll=min(n, ROBOT_UNROLL))
    c = a.counters
    return dataclasses.replace(
        state, cells=a.cells.reshape(state.cells.shape), pos=a.pos, heading=a.heading,
        carried=a.carried, memory=_memory_after(state.memory, bits, behaviour_order),
        t=state.t + 1, delivered=c[DELIVERED], handoffs=c[HANDOFFS], removed=c[REMOVED],
        attempted=c[ATTEMPTED], blocked=c[BLOCKED])
