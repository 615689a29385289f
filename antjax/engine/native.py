"""The native CPU engine behind a JAX interface: whole episodes in numba (``kernels``).

``episode_counts(params, worlds, controller, phenotypes, behaviour_orders, start, order_keys)``
has the contract of the JAX engine's time loop: the same start states [S] (from ``reset``), the
same per-step robot orders (from the scenario keys, derived here in JAX exactly as ``step``
derives them), the same developed phenotypes [P], and it returns the same integer episode totals
(``antjax.world.metrics.COUNTS``) as arrays [P, S]. The kernels run inside
``jax.pure_callback``, so the call jits, and everything above it (the GA, ES, champions,
studies) is unchanged.

Every controller kind meets the kernels through one face: its ``native_kind`` and
``native_pack(phenotypes)`` (``antjax.controllers.packing``: the phenotypes as int32 words in
the kind's exact units); the policies without genes (the baselines) take an empty slot. The
JAX side packs the world into integer tables too, the light sensor as a table of (LP, LD)
readings over every beacon offset and heading computed by the world's own ``light_of``, so
both engines read the same sensor bits by construction.
"""

from __future__ import annotations

import fcntl
import math
from pathlib import Path
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from antjax.controllers.packing import Packed
from antjax.controllers.protocol import Policy
from antjax.encoding import COUNTERS, INPUT, N_INPUTS
from antjax.engine import placement
from antjax.engine.kernels import control, driver
from antjax.engine.kernels import world as kworld
from antjax.world import behaviours, geometry
from antjax.world.sensors import light_of
from antjax.world.sim import policy_words
from antjax.world.state import WorldParams, WorldState
from antjax.world.step import robot_order_from

TABLE_BITS = 12  # memo table of 4096 inputs per work unit
MAX_TABLE_BITS = 24
UNITS_PER_THREAD = 4  # work units per thread when individuals are few (load balance)
EMPTY = Packed(np.zeros((1, 0), np.int32), np.zeros(0, np.int32))  # the slot of a gene-less kind


def light_table(params: WorldParams):
    """int32[4, 2H + 1, 2W + 1, 2]: (LP, LD) for heading h and beacon − centre (vx, vy) at
    ``[h, vy + H, vx + W]``, by ``sensors.light_of`` (jit-compatible)."""
    h, w = params.height, params.width
    vy, vx = jnp.mgrid[-h:h + 1, -w:w + 1]
    v = jnp.stack([vx, vy], -1).astype(jnp.int32)
    lp, ld = jax.vmap(lambda hd: light_of(params, v, jnp.full(v.shape[:-1], hd)))(jnp.arange(4))
    return jnp.stack([lp, ld], -1)


def geometry_table(sonar_range: int) -> np.ndarray:
    """int32[4, 16 + 4·range]: per heading the (dx, dy) columns of ``kernels.world.G_*``."""
    sonar = geometry.local_cell_offsets(geometry.sonar_cells(sonar_range))
    parts = [geometry.FORWARD[:, None], geometry.RIGHT[:, None], geometry.ROW_AHEAD_OFFSETS,
             geometry.FRONT_ROW_OFFSETS, sonar]
    return np.concatenate([x.reshape(4, -1) for x in parts], axis=1).astype(np.int32)


def world_buffer(params: WorldParams, state: WorldState):
    """int32[L]: the kernels' flat buffer of one state (jit/vmap-compatible)."""
    h, w = params.height, params.width
    cells = state.cells.reshape(-1)
    occ = jnp.zeros((h, w), jnp.int32)
    for dy in (0, 1):
        for dx in (0, 1):
            occ = occ.at[state.pos[:, 1] + dy, state.pos[:, 0] + dx].set(
                jnp.arange(1, state.n_robots + 1, dtype=jnp.int32))
    memory = jnp.sum(state.memory.astype(jnp.int32) << jnp.arange(4), axis=-1)
    counters = jnp.stack([getattr(state, name) for name in COUNTERS]).astype(jnp.int32)
    return jnp.concatenate([cells, occ.reshape(-1), state.pos[:, 0], state.pos[:, 1],
                            state.heading, state.carried, memory, state.load_from,
                            state.relay_load, counters]).astype(jnp.int32)


def state_from_buffers(params: WorldParams, buffers: np.ndarray, t, total_units) -> WorldState:
    """The ``WorldState`` [B] of kernel buffers int32[B, L] after ``t`` steps (NumPy leaves)."""
    h, w = params.height, params.width
    b = np.asarray(buffers)
    fields = kworld.N_ROBOT_FIELDS
    hw, n = h * w, (b.shape[-1] - 2 * h * w - kworld.N_COUNTERS) // fields
    robots = b[:, 2 * hw:2 * hw + fields * n].reshape(-1, fields, n)
    c = {name: b[:, 2 * hw + fields * n + k] for k, name in enumerate(COUNTERS)}
    return WorldState(
        cells=b[:, :hw].reshape(-1, h, w), pos=robots[:, :2].transpose(0, 2, 1),
        heading=robots[:, 2], carried=robots[:, 3],
        memory=(robots[:, 4, :, None] >> np.arange(4)) & 1 == 1, load_from=robots[:, 5],
        relay_load=robots[:, 6],
        t=np.broadcast_to(np.asarray(t, np.int32), b.shape[:1]),
        total_units=np.broadcast_to(np.asarray(total_units, np.int32), b.shape[:1]), **c)


def motion_rows(behaviour_orders: np.ndarray) -> tuple[np.ndarray, int, np.ndarray]:
    """(rows int32[P, M, 5], M, set_last bool[P, 4]) from behaviour orders int[P, K]: the
    non-memory behaviours in execution order with their ``MOTION`` rows, and for every memory
    bit whether its set behaviour runs after its clear behaviour."""
    orders = np.asarray(behaviour_orders)
    motion = np.stack([o[~behaviours.IS_MEMORY[o]] for o in orders])  # [P, M]
    rows = np.concatenate([motion[..., None], behaviours.MOTION[motion]], -1).astype(np.int32)
    rank = np.argsort(orders, axis=1)  # rank[p, b] = position of behaviour b
    bit = np.arange(behaviours.N_MEMORY_BITS)
    set_last = rank[:, 4 + 2 * bit] > rank[:, 5 + 2 * bit]
    return np.ascontiguousarray(rows), motion.shape[1], np.ascontiguousarray(set_last)


def _mask_table(lp_ld: np.ndarray) -> np.ndarray:
    """uint64 input-mask bits of the LP / LD one-hots (SPEC §6.4) of an (LP, LD) table."""
    lp, ld = lp_ld[..., 0].astype(np.uint64), lp_ld[..., 1].astype(np.uint64)
    return ((np.uint64(1) << (np.uint64(INPUT.LP.start) + lp))
            | (np.uint64(1) << (np.uint64(INPUT.LD.start) + ld)))


def _groups(n_individuals: int, n_scenarios: int) -> int:
    """Scenario groups per individual so that there are enough work units for every thread."""
    import numba

    want = UNITS_PER_THREAD * numba.get_num_threads()
    return max(1, min(n_scenarios, math.ceil(want / n_individuals)))


def pack_bits(bits) -> np.ndarray:
    """uint32[...]: bool[..., K] behaviour bits as masks (bit k = behaviour k)."""
    bits = np.asarray(bits, bool)
    weights = np.uint32(1) << np.arange(bits.shape[-1], dtype=np.uint32)
    return np.ascontiguousarray((bits * weights).sum(-1, dtype=np.uint32))


def _host(arrays, dtype=np.int32) -> tuple:
    """NumPy arrays for the kernels: C-contiguous and writable (numba types read-only arrays
    apart, which would compile a second specialisation)."""
    return tuple(np.require(np.asarray(a), dtype, ("C", "W")) for a in arrays)


def world_constants(params: WorldParams):
    """int32[12]: the ``kernels.world.W_*`` columns (jit-compatible)."""
    return jnp.concatenate([jnp.asarray([params.width, params.height, params.n_robots,
                                         params.capacity, params.sonar_range], jnp.int32),
                            params.dump_box.astype(jnp.int32),
                            jnp.asarray([params.handoffs_on, params.relays_on], jnp.int32),
                            jnp.asarray(params.relay_ring, jnp.int32)[None]])


class HostRun(NamedTuple):
    """What ``run_host`` returns: episode totals int32[P, S, 7], final buffers int32[P, S, L]
    (empty unless asked for) and each work unit's (control steps, computed control steps)
    int64[U, 2] (U = P · scenario groups)."""

    counts: np.ndarray
    final: np.ndarray
    memo: np.ndarray


def run_host(kind, packed, wc, lp_ld, colour, beacon, start, orders, behaviour_orders,
             final: bool = False, given=None, table_bits: int = TABLE_BITS) -> HostRun:
    """The kernels on NumPy arrays (``HostRun``; ``final``: keep the final buffers). ``kind``:
    a kernel number (``kernels.control.KINDS`` or ``kernels.driver.GIVEN``, ``GREEDY``,
    ``DESIGNER``), ``packed`` its ``Packed`` slot (``EMPTY`` for the kinds without genes).
    ``given``: behaviour bits for GIVEN, bool[S, T, N, K] or packed (``pack_bits``)
    uint32[S, T, N], or the random words of GREEDY / DESIGNER. ``table_bits``: the memo
    table's size, 2**table_bits inputs per work unit, 0 for none (the results are the same
    for every size)."""
    if not 0 <= table_bits <= MAX_TABLE_BITS:
        raise ValueError(f"table_bits = {table_bits} is not allowed: must be in "
                         f"0..{MAX_TABLE_BITS}")
    if not driver.episodes.signatures:  # this process's first call: compile or load them once
        _compile_once(lambda: _kernels(kind, packed, wc, lp_ld, colour, beacon, start[:0],
                                       orders[:0], behaviour_orders[:1], final,
                                       None if given is None else given[:0], table_bits))
    return _kernels(kind, packed, wc, lp_ld, colour, beacon, start, orders, behaviour_orders,
                    final, given, table_bits)


def _kernels(kind, packed, wc, lp_ld, colour, beacon, start, orders, behaviour_orders, final,
             given, table_bits) -> HostRun:
    """``run_host``'s call of the kernels (its arguments, checked)."""
    rows, n_rows, set_last = motion_rows(behaviour_orders)
    words, header, wc, start, beacon, orders = _host((*packed, wc, start, beacon, orders))
    (colour,) = _host((colour,), np.uint8)
    p, s = rows.shape[0], start.shape[0]
    groups = _groups(p, s)
    counts = np.zeros((p, s, 1 + kworld.N_COUNTERS), np.int32)
    out = np.zeros((p, s, start.shape[1]) if final else (0, 0, start.shape[1]), np.int32)
    memo = np.zeros((p * groups, 2), np.int64)
    if given is None:
        given = np.zeros((0, 0, 0), np.uint32)
    elif given.dtype != np.uint32:
        given = pack_bits(given)
    (given,) = _host((given,), np.uint32)
    driver.episodes(int(kind), words, header, given, wc,
                    geometry_table(int(wc[kworld.W_SONAR])), colour,
                    _mask_table(np.asarray(lp_ld)), beacon, start, orders, rows, n_rows,
                    set_last, groups, table_bits, counts, out, memo)
    return HostRun(counts, out, memo)


def compile_lock_path() -> Path:
    """The lock file beside numba's cache of the kernels (``_compile_once``)."""
    return Path(driver.episodes._cache._cache_path) / "antjax-kernels.lock"


def _compile_once(empty_call) -> None:
    """Compile the kernels, or load them from numba's cache, before this process's first call
    of them, holding an exclusive lock beside that cache meanwhile: processes started together
    (pytest-xdist's workers, a Dask cluster's workers in a fresh environment) then compile them
    once, and the others wait and load what the first wrote instead of each compiling (~20 s).
    ``empty_call``: ``run_host``'s call on none of its scenarios and one individual (the same
    argument types, so the same compiled kernel, and no episodes)."""
    path = compile_lock_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes (or the process dies)
        empty_call()


KINDS = control.KINDS | driver.GENE_LESS  # ``Policy.native_kind`` → the kernels' number


def _native(controller: Policy, phenotypes) -> tuple:
    """(kernel number, ``Packed`` slot) of ``controller``'s phenotypes [P]."""
    return KINDS[controller.native_kind], controller.native_pack(phenotypes)


def _given(params: WorldParams, controller: Policy, policy_keys) -> jax.Array:
    """What the kernels are given per step and robot, uint32[S, T, N]: for a ``keyed``
    controller its ``native_words`` of the robots' random words from the policy keys [S, T]
    (``sim.policy_words``, as the JAX engine draws them); nothing for the others."""
    if not controller.keyed:
        return jnp.zeros((0, 0, 0), jnp.uint32)
    n = params.n_robots
    words = jax.vmap(jax.vmap(lambda k: policy_words(k, n)))(policy_keys)
    return controller.native_words(words).astype(jnp.uint32)


def episode_counts(params: WorldParams, worlds: WorldParams, controller: Policy, phenotypes,
                   behaviour_orders, start: WorldState, order_keys, policy_keys=None) -> dict:
    """Integer episode totals (``COUNTS``, each int32[P, S]) of ``controller``'s phenotypes
    [P] on start states [S] with per-step robot-order keys [S, T] (and, for a ``keyed``
    controller, its policy keys [S, T]) — the native equal of the JAX engine's time loop.
    ``worlds`` is ``params`` or, for per-individual worlds, params with a P axis (only their
    colours and beacons differ). jit-compatible (``jax.pure_callback``)."""
    kind, packed = _native(controller, phenotypes)
    given = _given(params, controller, policy_keys)
    return _counts(kind, _kernel_inputs(params, worlds, packed, behaviour_orders, start,
                                        order_keys, given), start)


def host_run(params: WorldParams, worlds: WorldParams, controller: Policy, phenotypes,
             behaviour_orders, start: WorldState, order_keys,
             table_bits: int = TABLE_BITS) -> HostRun:
    """``episode_counts``' kernels on the host, not under jit, with their memo statistics and
    a memo table of 2**``table_bits`` inputs (0: none): for benchmarks and for the checks that
    the table never changes a result."""
    kind, packed = _native(controller, phenotypes)
    inputs = jax.tree_util.tree_map(np.asarray, _kernel_inputs(
        params, worlds, packed, behaviour_orders, start, order_keys,
        jnp.zeros((0, 0, 0), jnp.uint32)))
    return run_host(kind, *inputs[:-1], given=inputs[-1], table_bits=table_bits)


def memo_use(run: HostRun) -> dict:
    """How the memo tables served a ``host_run``: control steps, those computed (the rest
    were table hits) and the hit rate, summed over the work units."""
    steps, computed = (int(x) for x in run.memo.sum(0))
    return {"control_steps": steps, "computed": computed,
            "hit_rate": 1 - computed / max(steps, 1)}


def _kernel_inputs(params, worlds, packed: Packed, behaviour_orders, start, order_keys,
                   given) -> tuple:
    """``run_host``'s array arguments after ``kind`` (JAX arrays): the controller's slot,
    world tables, start buffers, robot orders from the keys, behaviour orders, ``given``."""
    n = params.n_robots
    orders = jax.vmap(jax.vmap(lambda k: robot_order_from(k, n)))(order_keys)
    buffers = jax.vmap(lambda st: world_buffer(params, st))(start)
    colour, beacon = worlds.colour, worlds.beacon
    if colour.ndim == 2:
        colour, beacon = colour[None], beacon[None]
    return (Packed(*packed), world_constants(params), light_table(params),
            colour.astype(jnp.uint8), beacon.astype(jnp.int32), buffers,
            orders.astype(jnp.int32), behaviour_orders.astype(jnp.int32), given)


def host_counts(kind, packed, wc, lp_ld, colour, beacon, start, orders, behaviour_orders,
                given) -> np.ndarray:
    """``run_host``'s counts int32[P, S, 7], computed here or, inside
    ``placement.spread(client)``, in contiguous chunks of the P individuals on the client's
    workers (the same bits: see ``antjax.engine.placement``)."""
    spread = placement.current()
    p = behaviour_orders.shape[0]
    if spread is None or p < 2:
        return chunk_counts(kind, packed, wc, lp_ld, colour, beacon, start, orders,
                            behaviour_orders, given)
    per_individual = colour.shape[0] == p  # co-evolved cues: a world per individual
    own_words = packed.words.shape[0] == p  # a kind with genes: a row of words per individual

    def chunk(lo: int, hi: int) -> tuple:
        words = packed.words[lo:hi] if own_words else packed.words
        worlds = (colour[lo:hi], beacon[lo:hi]) if per_individual else (colour, beacon)
        return (kind, Packed(words, packed.header), wc, lp_ld, *worlds, start, orders,
                behaviour_orders[lo:hi], given)

    futures = [spread.client.submit(chunk_counts, *chunk(lo, hi), pure=False)
               for lo, hi in spread.chunks(p)]
    for _ in placement.as_done(spread.client, futures, spread.timeout_s):
        pass
    try:
        return np.concatenate([f.result() for f in futures], axis=0)
    except Exception as err:  # a worker's own error (e.g. it cannot import antjax)
        raise placement.ClusterFailure(f"a worker failed to score a chunk of the population: "
                                       f"{type(err).__name__}: {err}") from None


def chunk_counts(kind, packed, wc, lp_ld, colour, beacon, start, orders, behaviour_orders,
                 given) -> np.ndarray:
    """``run_host``'s counts in this process: all of ``host_counts`` without a spread, one
    chunk of it on a worker with one."""
    return run_host(kind, packed, wc, lp_ld, colour, beacon, start, orders, behaviour_orders,
                    given=given).counts


def _counts(kind, inputs: tuple, start: WorldState) -> dict:
    """The kernels behind ``jax.pure_callback`` on ``_kernel_inputs`` (of start states
    ``start``); the counts int32[P, S, 7] as ``COUNTS``."""
    p, s = inputs[-2].shape[0], start.total_units.shape[0]  # behaviour orders [P], starts [S]
    shape = jax.ShapeDtypeStruct((p, s, 1 + kworld.N_COUNTERS), jnp.int32)
    counts = jax.pure_callback(lambda k, packed, *a: host_counts(int(k), Packed(*packed), *a),
                               shape, jnp.asarray(kind, jnp.int32), *inputs,
                               vmap_method="sequential")
    total = jnp.broadcast_to(start.total_units[None, :], (p, s))
    counters = {name: counts[..., 1 + c] for c, name in enumerate(COUNTERS)}
    return {"inside": counts[..., 0], "total_units": total, **counters}


_light_table = jax.jit(light_table)
_world_buffers = jax.jit(jax.vmap(world_buffer, in_axes=(None, 0)))


def _world_arrays(params: WorldParams) -> tuple:
    """(world constants, (LP, LD) table, colour [1, H, W], beacon [1, 2]) as NumPy arrays."""
    return (np.asarray(world_constants(params)), np.asarray(_light_table(params)),
            np.asarray(params.colour)[None], np.asarray(params.beacon)[None])


def given_run(params: WorldParams, start: WorldState, bits, orders,
              behaviour_order=None) -> dict:
    """``run_host``'s arguments, by name, for start states [S] run with explicit behaviour
    bits bool[S, T, N, K] (or ``pack_bits`` of them) and robot orders int[S, T, N]
    (``behaviour_order`` int[K], default 0..K−1), the final buffers kept: host arrays made
    once, so that a benchmark can time the kernels alone (``rollout_given`` runs them)."""
    order = (np.arange(params.n_behaviours) if behaviour_order is None
             else np.asarray(behaviour_order))
    wc, lp_ld, colour, beacon = _world_arrays(params)
    (start_buffers,) = _host((_world_buffers(params, start),))  # writable: no copy per call
    return {"kind": driver.GIVEN, "packed": EMPTY, "wc": wc, "lp_ld": lp_ld, "colour": colour,
            "beacon": beacon, "start": start_buffers, "orders": np.asarray(orders, np.int32),
            "behaviour_orders": order[None], "final": True, "given": bits}


def rollout_given(params: WorldParams, start: WorldState, bits, orders,
                  behaviour_order=None) -> WorldState:
    """Final states [S] of ``given_run``'s episodes: the native world alone, for parity
    checks and benchmarks."""
    final = run_host(**given_run(params, start, bits, orders, behaviour_order)).final
    return state_from_buffers(params, final[0], np.asarray(start.t) + np.shape(orders)[1],
                              np.asarray(start.total_units))


def observe_host(params: WorldParams, state: WorldState) -> np.ndarray:
    """uint8[N, 41]: the native engine's input bits of one state (for parity checks)."""
    wc, lp_ld, colour, beacon = _world_arrays(params)
    masks = np.zeros(state.n_robots, np.uint64)
    kworld.sense(np.asarray(world_buffer(params, state)), wc,
                 geometry_table(params.sonar_range), _host((colour[0],), np.uint8)[0],
                 _mask_table(lp_ld), int(beacon[0, 0]), int(beacon[0, 1]), masks)
    bit = np.arange(N_INPUTS, dtype=np.uint64)
    return ((masks[:, None] >> bit) & np.uint64(1)).astype(np.uint8)


def control_bits_host(controller: Policy, phenotypes, masks: np.ndarray) -> np.ndarray:
    """uint32[P, M] behaviour masks of ``controller``'s phenotypes [P] for input masks
    uint64[P, M]: the native control step alone, for parity checks."""
    kind, packed = _native(controller, phenotypes)
    words, header = _host(packed)
    scratch = np.zeros((control.SCRATCH_ROWS, control.scratch_length(kind, header)), np.int32)
    return np.array([[control.controller_bits(kind, words, header, p, m, scratch)
                      for m in row]
                     for p, row in enumerate(np.asarray(masks, np.uint64))], np.uint32)
