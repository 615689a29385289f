"""One timestep of SPEC §1.6 / §6.5: sequential actuation of every robot's triggered behaviours.

Robots act one after another (``robot_order``); each runs its triggered behaviours in execution
order, seeing earlier robots' new positions. Every non-memory behaviour is executed by one
branch-free function driven by a row of ``behaviours.MOTION``; memory writes have no effect
within the step, so they are applied afterwards in closed form (the later in execution order
wins).

Speed (see docs/performance.md): per-robot values are split into one scalar per robot (tuples
below), so that under ``vmap`` every operation runs on a contiguous [worlds] vector instead of
a [worlds, N, 2] array with tiny minor dimensions; the acting robot is chosen by a chain of
selects over the static robot index and heading tables are select chains (no gathers). Motion
never depends on the grid, so a robot first moves through all its behaviours and records its
dumps and pickups as events; these are then applied with one gather and one scatter of all
their front-row cells (units, offered flag and last dropper share an int32, see
``state.pack_cells``).

Relays (docs/decisions.md, issue 13): each robot keeps ``load_from``, the least dump distance
of the cells its load was picked from, and ``relay_load``, the units of its load taken from
relay offers; a drop outside the dump is an offer when it lies ≥ 2 cells out and ≥ 2 cells
nearer than ``load_from``; a Dump into the dump delivers its relayed units (``relayed``).
"""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np

from antjax.config import AUTO
from antjax.encoding import ATTEMPTED, BLOCKED, COUNTERS, DELIVERED, HANDOFFS, RELAYED, REMOVED
from antjax.world import behaviours, geometry
from antjax.world.state import (
    DROP_MASK,
    MAX_ROBOTS,
    NO_LOAD,
    OFFERED,
    UNIT_SHIFT,
    WorldParams,
    WorldState,
)

RELAY_MIN = 2  # cells: an offer lies this much nearer the dump than its load's origin
CPU_ROBOT_UNROLL, ACCELERATOR_ROBOT_UNROLL = 1, 4


def robot_unroll(n_robots: int, unroll: int | str | None = None) -> int:
    """Robots per iteration of the robot loop: ``unroll`` (``evaluation.robot_unroll``) or,
    for None or "auto", the backend's default, at most ``n_robots``. Every value gives the
    same bits. On a CPU the rolled loop compiles faster and runs one unbatched world far
    faster, for a slower large batch; accelerators keep the unrolled form
    (docs/performance.md, "robot loop")."""
    if unroll is None or unroll == AUTO:
        cpu = jax.default_backend() == "cpu"
        unroll = CPU_ROBOT_UNROLL if cpu else ACCELERATOR_ROBOT_UNROLL
    return max(1, min(n_robots, unroll))


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class _Acting:
    """The world while robots act: flat grid, per-robot scalars, counters (tuples of int32[])."""

    cells: jax.Array  # int32[H·W] packed units / offered flag / last dropper
    x: tuple  # N × int32[]: north-west cell of each robot's block
    y: tuple  # N × int32[]
    heading: tuple  # N × int32[]
    carried: tuple  # N × int32[]
    load_from: tuple  # N × int32[]
    relay_load: tuple  # N × int32[]
    counters: tuple  # 6 × int32[]: the state's counters in ``encoding.COUNTERS`` order


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class _Robot:
    """The acting robot: its index, one-hot over robots, its pose and load (int32[])."""

    i: jax.Array  # int32[]
    sel: tuple  # N × bool[]: sel[r] = (r == i)
    x: jax.Array
    y: jax.Array
    heading: jax.Array
    carried: jax.Array
    load_from: jax.Array
    relay_load: jax.Array


@dataclasses.dataclass(frozen=True)
class _Event:
    """A grid access of the acting robot on its front row: a dump or a pickup."""

    dump: bool  # static: a dump (else a pickup)
    active: jax.Array  # bool[]: whether it happens
    idx: tuple  # 2 × int32[]: flat indices y·W + x of the front-left and front-right cells
    in_dump: tuple  # 2 × bool[]: whether those cells lie in the dumping area
    dist: tuple  # 2 × int32[]: their distances to the dumping area


def _materialise(tree):
    """``tree`` unchanged, computed into memory: a fusion boundary for XLA's CPU backend.

    Each int32 / bool leaf goes through a reduction with the identity (max with the dtype's
    minimum), which XLA does not duplicate into several consumers (it may still fuse it into a
    single one). Without such boundaries XLA fuses the long elementwise chains of a step into a
    few huge kernels that recompute shared values in each consumer and vectorise badly (several
    times slower, and minutes to compile); ``lax.optimization_barrier`` is removed by the CPU
    pipeline before fusion, so it does not help here.
    """
    def leaf(x):
        x = jnp.asarray(x)
        low = False if x.dtype == jnp.bool_ else jnp.iinfo(x.dtype).min
        return jnp.max(jnp.stack([x, jnp.full_like(x, low)]), axis=0)
    return jax.tree_util.tree_map(leaf, tree)


def _materialise_pose(me: _Robot) -> _Robot:
    """``me`` with its pose and load materialised (see ``_materialise``)."""
    x, y, heading, carried = _materialise((me.x, me.y, me.heading, me.carried))
    return dataclasses.replace(me, x=x, y=y, heading=heading, carried=carried)


def _select(sel, values):
    """``values[i]`` for the one-hot ``sel`` (N × bool[]) over N same-shaped arrays."""
    out = values[0]
    for s, v in zip(sel[1:], values[1:], strict=True):
        out = jnp.where(s, v, out)
    return out


def _by_heading(h, table):
    """``table[h]`` for int32[] ``h`` and a static table of 4 ints: selects, not a gather."""
    t = [int(v) for v in np.asarray(table).reshape(4)]
    if len(set(t)) == 1:
        return jnp.full_like(h, t[0])
    out = jnp.full_like(h, t[3])
    for k in (2, 1, 0):
        out = jnp.where(h == k, t[k], out)
    return out


def _block_free(params: WorldParams, a: _Acting, me: _Robot, dx, dy):
    """bool[]: the 2 × 2 block at (dx, dy) is inside the grid and overlaps no other robot."""
    free = (dx >= 0) & (dx <= params.width - 2) & (dy >= 0) & (dy <= params.height - 2)
    for s, x, y in zip(me.sel, a.x, a.y, strict=True):
        free = free & (s | (jnp.abs(x - dx) > 1) | (jnp.abs(y - dy) > 1))
    return free


def _front_row(params: WorldParams, me: _Robot) -> _Event:
    """The front-left and front-right cells of the acting robot (``active`` and ``dump`` unset)."""
    off = geometry.FRONT_ROW_OFFSETS  # [4 headings, 2 cells, (dx, dy)]
    idx, in_dump, dist = [], [], []
    for c in range(2):
        x = me.x + _by_heading(me.heading, off[:, c, 0])
        y = me.y + _by_heading(me.heading, off[:, c, 1])
        idx.append(y * params.width + x)
        in_dump.append(params.in_dump_xy(x, y))
        dist.append(params.dump_distance_xy(x, y))
    return _Event(dump=False, active=None, idx=tuple(idx), in_dump=tuple(in_dump),
                  dist=tuple(dist))


def _dump(params: WorldParams, e: _Event, i, load, old):
    """Drop the load (if ``e.active``) on the front row, alternating from the left.

    ``load``: the robot's (carried, load_from, relay_load); ``old``: the two cells' packed
    values. A drop outside the dump is marked offered when it is a relay offer (at least
    ``params.relay_ring`` cells out, ``RELAY_MIN`` nearer than the load's origin). Returns (new
    values, load, counter increments); the relayed units delivered are those of
    ``relay_load`` beyond the units that landed outside (conservative)."""
    carried, load_from, relay_load = load
    amount_all = jnp.where(e.active, carried, 0)
    new, delivered, outside = [], 0, 0
    for amount, o, in_dump, d in zip(((amount_all + 1) // 2, amount_all // 2), old, e.in_dump,
                                     e.dist, strict=True):
        offer = (~in_dump) & (d >= params.relay_ring) & (load_from - d >= RELAY_MIN)
        drop = jnp.where(amount > 0, jnp.where(offer, OFFERED, 0) | (i + 1), o & DROP_MASK)
        new.append((((o >> UNIT_SHIFT) + amount) << UNIT_SHIFT) | drop)
        delivered = delivered + jnp.where(in_dump, amount, 0)
        outside = outside + jnp.where(in_dump, 0, amount)
    dropped = amount_all > 0
    relayed = jnp.maximum(jnp.where(dropped, relay_load, 0) - outside, 0)
    load = (carried - amount_all, jnp.where(dropped, NO_LOAD, load_from),
            jnp.where(dropped, 0, relay_load))
    return new, load, {DELIVERED: delivered, RELAYED: relayed}


def _pickup(params: WorldParams, e: _Event, i, load, old):
    """Fill the scoop (if ``e.active``) from the front-left cell, then the front-right (§6.5).

    ``load``: the robot's (carried, load_from, relay_load); ``old``: the two cells' packed
    values. With hand-offs off (``params.handoffs_on``) a cell outside the dump that another
    robot dropped on last is skipped; with relays off (``params.relays_on``) only such a cell
    that holds a relay offer. Returns (new values, load, counter increments)."""
    carried, load_from, relay_load = load
    room = jnp.where(e.active, params.capacity - carried, 0)
    new, handoffs, removed = [], 0, 0
    for o, in_dump, d in zip(old, e.in_dump, e.dist, strict=True):
        last = (o & MAX_ROBOTS) - 1
        handed = (~in_dump) & (last >= 0) & (last != i)
        offered = (o & OFFERED) != 0
        left = handed & ~(params.handoffs_on & (params.relays_on | ~offered))
        take = jnp.minimum(jnp.where(left, 0, o >> UNIT_SHIFT), room)
        new.append(o - (take << UNIT_SHIFT))
        handoffs = handoffs + jnp.where(handed, take, 0)
        relay_load = relay_load + jnp.where(handed & offered, take, 0)
        removed = removed + jnp.where(in_dump, take, 0)
        load_from = jnp.where(take > 0, jnp.where(carried == 0, d, jnp.minimum(load_from, d)),
                              load_from)
        room, carried = room - take, carried + take
    return new, (carried, load_from, relay_load), {HANDOFFS: handoffs, REMOVED: removed}


def _apply_events(params: WorldParams, cells, i, load, counters, events):
    """Apply a robot's grid accesses in order with one gather and one scatter of all their cells.

    Between the gather and the scatter, each access sees the values written by the earlier
    ones (matched by cell). Flat indices behave exactly as in ``cells[idx]`` (negative ones
    count from the end, then clamped) and ``cells.at[idx].set`` (out of range: dropped).
    ``load``: the robot's (carried, load_from, relay_load). Returns (cells, load, counters).
    """
    size = cells.shape[0]
    raw = [q for e in events for q in e.idx]  # 2 cells per access
    norm = [jnp.where(q < 0, q + size, q) for q in raw]
    cell = [jnp.clip(q, 0, size - 1) for q in norm]  # the cell a slot reads
    writes = [(q >= 0) & (q < size) for q in norm]  # whether a write to the slot lands
    vals = list(cells[jnp.stack(raw)])
    for k, e in enumerate(events):
        slots = (2 * k, 2 * k + 1)
        new, load, inc = (_dump if e.dump else _pickup)(
            params, e, i, load, [vals[s] for s in slots])
        counters = _add(counters, inc)
        for s, v in zip(slots, new, strict=True):  # later slots on the same cell see it
            for t in range(2 * k, len(vals)):
                vals[t] = v if t == s else jnp.where(writes[s] & (cell[t] == cell[s]), v, vals[t])
    vals, load, counters = _materialise((vals, load, counters))
    # Write each cell once, from its last slot; every other slot goes out of range (dropped).
    target = []
    for s in range(len(vals)):
        later = [writes[t] & (cell[t] == cell[s]) for t in range(s + 1, len(vals))]
        keep = writes[s] & ~functools.reduce(jnp.logical_or, later, jnp.bool_(False))
        target.append(jnp.where(keep, norm[s], size))
    cells = cells.at[jnp.stack(target)].set(jnp.stack(vals), mode="drop")
    return cells, load, counters


def _add(counters, increments: dict):
    """``counters`` with ``increments`` {position: int or bool[]} added."""
    out = list(counters)
    for k, v in increments.items():
        out[k] = out[k] + jnp.asarray(v, jnp.int32)
    return tuple(out)


def _run_behaviour(params: WorldParams, b, row, triggered, a: _Acting, me: _Robot):
    """Move and turn the acting robot for behaviour ``b`` (its ``MOTION`` row) if ``triggered``.

    ``b`` and ``row`` are Python ints (static execution order: code for effects the behaviour
    cannot have is not emitted) or traced (evolved execution order). Grid accesses (dump before
    the motion, pickup after it) are returned as events for ``_apply_events``: motion never
    depends on the grid. Returns (me, counters, events).
    """
    lateral, forward, turn, pickup = row
    static = isinstance(b, int)
    is_dump = triggered & (b == behaviours.DUMP)
    counters, events = a.counters, []
    if not static or b == behaviours.DUMP:
        events.append(dataclasses.replace(_front_row(params, me), dump=True, active=is_dump))

    translates = triggered & ((lateral != 0) | (forward != 0))
    moved = translates
    h = me.heading
    if not static or lateral or forward:
        if static:
            dx = me.x + _by_heading(h, lateral * geometry.RIGHT[:, 0] + forward
                                    * geometry.FORWARD[:, 0])
            dy = me.y + _by_heading(h, lateral * geometry.RIGHT[:, 1] + forward
                                    * geometry.FORWARD[:, 1])
        else:
            dx = (me.x + lateral * _by_heading(h, geometry.RIGHT[:, 0])
                  + forward * _by_heading(h, geometry.FORWARD[:, 0]))
            dy = (me.y + lateral * _by_heading(h, geometry.RIGHT[:, 1])
                  + forward * _by_heading(h, geometry.FORWARD[:, 1]))
        moved = translates & _block_free(params, a, me, dx, dy)
        me = dataclasses.replace(me, x=jnp.where(moved, dx, me.x), y=jnp.where(moved, dy, me.y))
        counters = _add(counters, {ATTEMPTED: translates, BLOCKED: translates & ~moved})
    if not static or turn:
        turns = triggered & (~translates | moved | is_dump)
        me = dataclasses.replace(me, heading=jnp.where(turns, (h + turn) % 4, h))
    me = _materialise_pose(me)
    if not static or pickup:
        events.append(dataclasses.replace(_front_row(params, me), active=moved & (pickup > 0)))
    return me, counters, events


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


RANK_SORT_MAX = 16  # up to this many robots, argsort by pairwise comparisons (no sort)


def _argsort_small(v):
    """int32[N]: ``jnp.argsort(v)`` (stable) by counting: robot r's rank is the number of
    robots before it (smaller word, or equal word and smaller index), and the j-th robot to
    act is the one whose rank is j. No sort (slower per world and step on a CPU at these
    sizes), and [N, N] comparisons rather than N² scalar ones, so the program does not grow
    with N (docs/performance.md: a 16-robot world compiles in two thirds of the time)."""
    n = v.shape[0]
    idx = jnp.arange(n, dtype=jnp.int32)
    other, me = v[None, :], v[:, None]  # [r, s]: robot s against robot r
    before = (other < me) | ((other == me) & (idx[None, :] < idx[:, None]))
    rank = before.sum(axis=1, dtype=jnp.int32)
    return jnp.where(rank[:, None] == idx[None, :], idx[:, None], 0).sum(axis=0, dtype=jnp.int32)


def _is_key(x) -> bool:
    """Whether ``x`` is a PRNG key of one world: a typed key array of shape [] or a raw
    ``uint32`` key of the default implementation's key-data shape (``[2]`` for Threefry)."""
    if jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key):
        return x.shape == ()
    raw = jax.eval_shape(lambda: jax.random.key_data(jax.random.key(0))).shape
    return x.dtype == jnp.uint32 and x.shape == raw


def _describe(x) -> str:
    return f"{x.dtype}{list(x.shape)}"


def robot_order_from(key, n_robots: int):
    """int32[N]: the random robot order of one step drawn from a PRNG key.

    The permutation is ``argsort`` of ``n_robots`` random 32-bit words (stable). ``key`` must
    be a key (typed, or raw ``uint32`` key data); anything else is refused.
    """
    x = jnp.asarray(key)
    if not _is_key(x):
        raise ValueError(f"key must be a PRNG key (jax.random.key(...)), got an array "
                         f"{_describe(x)}; pass an explicit robot order as order= instead")
    words = jax.random.bits(x, (n_robots,))
    if n_robots <= RANK_SORT_MAX:
        return _argsort_small(words).astype(jnp.int32)
    return jnp.argsort(words).astype(jnp.int32)


def explicit_order(order, n_robots: int):
    """int32[N]: an explicit robot order checked for its kind and shape (and, when its values
    are known here rather than traced, for being a permutation of 0..N−1)."""
    x = jnp.asarray(order)
    if jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key):
        raise ValueError(f"order must be an integer array of shape [{n_robots}], got a PRNG "
                         "key; pass a key as key= for a random robot order")
    if not jnp.issubdtype(x.dtype, jnp.integer) or x.shape != (n_robots,):
        raise ValueError(f"order must be an integer array of shape [{n_robots}] (order[j] = "
                         f"the j-th robot to act), got {_describe(x)}")
    if not isinstance(order, jax.core.Tracer):
        values = sorted(np.asarray(order).tolist())
        if values != list(range(n_robots)):
            raise ValueError(f"order must be a permutation of 0..{n_robots - 1}, got "
                             f"{np.asarray(order).tolist()} (a key? pass it as key=)")
    return x.astype(jnp.int32)


def _acting_robot(a: _Acting, i) -> _Robot:
    """The robot ``i`` (int32[]) picked out of ``a``."""
    sel = tuple(i == r for r in range(len(a.x)))
    load_from, relay_load = _materialise((_select(sel, a.load_from), _select(sel, a.relay_load)))
    return _materialise_pose(_Robot(i=i, sel=sel, x=_select(sel, a.x), y=_select(sel, a.y),
                                    heading=_select(sel, a.heading),
                                    carried=_select(sel, a.carried), load_from=load_from,
                                    relay_load=relay_load))


def _put_back(a: _Acting, me: _Robot) -> _Acting:
    """``a`` with the acting robot's pose and load written back."""
    put = lambda old, v: tuple(jnp.where(s, v, o) for s, o in zip(me.sel, old, strict=True))  # noqa: E731
    return dataclasses.replace(a, x=put(a.x, me.x), y=put(a.y, me.y),
                               heading=put(a.heading, me.heading),
                               carried=put(a.carried, me.carried),
                               load_from=put(a.load_from, me.load_from),
                               relay_load=put(a.relay_load, me.relay_load))


def _grid(params: WorldParams, a: _Acting, me: _Robot, events) -> tuple[_Acting, _Robot]:
    """``a`` and ``me`` after the acting robot's grid accesses ``events`` (in order)."""
    if not events:
        return a, me
    load = (me.carried, me.load_from, me.relay_load)
    cells, load, counters = _apply_events(params, a.cells, me.i, load, a.counters, events)
    return (dataclasses.replace(a, cells=cells, counters=counters),
            dataclasses.replace(me, carried=load[0], load_from=load[1], relay_load=load[2]))


def step(params: WorldParams, state: WorldState, bits, *, key=None, order=None,
         behaviour_order=None, unroll: int | str | None = None) -> WorldState:
    """Advance one timestep.

    ``bits`` bool[N, K] triggered behaviours (from ``observe`` of this state). The robot order
    is given by exactly one of ``key``, a PRNG key (random order, ``robot_order_from``), or
    ``order``, int[N] with ``order[j]`` the j-th robot to act; both or neither, a key given
    as ``order`` or an order given as ``key`` raise ``ValueError``. ``behaviour_order`` int[K],
    the execution order (default 0..K−1, the basis order). ``unroll``: robots per unrolled
    iteration of the robot loop (``robot_unroll``; compile time and speed only, never bits).
    """
    n, k = state.n_robots, params.n_behaviours
    if (key is None) == (order is None):
        raise ValueError("step needs exactly one of key= (a PRNG key: random robot order) and "
                         "order= (int[N]: explicit robot order), got "
                         + ("both" if key is not None else "neither"))
    bits = jnp.asarray(bits, bool).reshape(n, k)
    order = robot_order_from(key, n) if order is None else explicit_order(order, n)
    static_order = behaviour_order is None
    if static_order:
        behaviour_order = jnp.arange(k, dtype=jnp.int32)
        motion = [b for b in range(k) if not behaviours.IS_MEMORY[b]]
        bits_by_robot = tuple(bits[r] for r in range(n))
    else:
        behaviour_order = jnp.asarray(behaviour_order, jnp.int32)
        motion = _motion_order(behaviour_order)
        rows = jnp.asarray(behaviours.MOTION)[motion]  # [K − 8, 4]
        bits_by_robot = tuple(bits[r][motion] for r in range(n))  # execution order

    def act(j, a):
        me = _acting_robot(a, order[j])
        bits_i = _select(me.sel, bits_by_robot)
        if static_order:  # unrolled, each behaviour's code specialised
            events = []
            for b in motion:
                row = tuple(int(v) for v in behaviours.MOTION[b])
                me, counters, ev = _run_behaviour(params, b, row, bits_i[b], a, me)
                a, events = dataclasses.replace(a, counters=counters), events + ev
            a, me = _grid(params, a, me, events)
        else:  # one generic body keeps compile time small
            def body(p, carry):
                a, me = carry
                me, counters, ev = _run_behaviour(params, motion[p], tuple(rows[p]),
                                                  bits_i[p], a, me)
                return _grid(params, dataclasses.replace(a, counters=counters), me, ev)
            a, me = jax.lax.fori_loop(0, motion.shape[0], body, (a, me))
        return _put_back(a, me)

    counters = tuple(getattr(state, name) for name in COUNTERS)
    a = _Acting(cells=state.cells.reshape(-1), x=tuple(state.pos[:, 0]),
                y=tuple(state.pos[:, 1]), heading=tuple(state.heading),
                carried=tuple(state.carried), load_from=tuple(state.load_from),
                relay_load=tuple(state.relay_load),
                counters=tuple(jnp.asarray(c, jnp.int32) for c in counters))
    a = jax.lax.fori_loop(0, n, act, a, unroll=robot_unroll(n, unroll))
    c = a.counters
    return dataclasses.replace(
        state, cells=a.cells.reshape(state.cells.shape),
        pos=jnp.stack([jnp.stack(a.x), jnp.stack(a.y)], axis=-1),
        heading=jnp.stack(a.heading), carried=jnp.stack(a.carried),
        load_from=jnp.stack(a.load_from), relay_load=jnp.stack(a.relay_load),
        memory=_memory_after(state.memory, bits, behaviour_order), t=state.t + 1,
        **dict(zip(COUNTERS, c, strict=True)))
