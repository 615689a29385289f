"""The world of SPEC §1 / §6 in numba: one flat int32 buffer per world, read by ``sense`` and
changed by ``act`` (inlined into the driver's episode loop).

World buffer (``layout``): packed cells (units << 9 | offered << 8 | last dropper + 1, as
``antjax.world.state.pack_cells``), an occupancy grid (robot + 1 under each block, 0 free),
per-robot x, y, heading, carried, memory (4-bit mask), load_from and relay_load (the relay
tracking of docs/decisions.md), and the counters (``antjax.encoding.COUNTERS``' order). A
robot's input is a uint64 mask of the 41 input bits (bit i = input i, ``antjax.encoding.INPUT``).

Performance notes (measured, docs/performance.md): ``sense`` and ``act`` are each one function
body (small helpers taking arrays are not inlined by numba and reference-count every array
argument per call); with random behaviour bits the cost is branch misprediction, so memory
writes and moves are branch-free; per-step rows of the tables are read by index, never as views
(a view is reference-counted too). Indices known non-negative are cast to ``U`` (uintp): numba
adds a wrap-around select to every signed index; dropping it from ``act``, with the counters
summed in locals, the dump distances read from a table and each robot's memory bits written in
its own pass, ran the world alone (``scripts/benchmark_world.py``, 10,000 worlds) 22–24 %
faster on a 2-core AMD EPYC (1 and 2 threads, same bits); making the triggered-bit test or the
pickup branch-free made it slower.
"""

from __future__ import annotations

import numpy as np

from antjax.encoding import (
    ATTEMPTED,
    BLOCKED,
    COUNTERS,
    DELIVERED,
    HANDOFFS,
    INPUT,
    N_COLOURS,
    N_MEMORY_BITS,
    N_VIEW,
    RELAYED,
    REMOVED,
)
from antjax.engine.kernels.cache import kernel
from antjax.world.behaviours import DUMP
from antjax.world.layout import ORANGE
from antjax.world.state import MAX_ROBOTS, NO_LOAD, OFFERED, UNIT_SHIFT
from antjax.world.step import RELAY_MIN

N_COUNTERS = len(COUNTERS)
N_ROBOT_FIELDS = 7  # x, y, heading, carried, memory, load_from, relay_load
BIAS_BIT, MEMORY_BIT = INPUT.BIAS, INPUT.M.start
SONAR_BIT, COLOUR_BIT = INPUT.S.start, INPUT.C.start
# columns of the geometry table geo[h, :]: forward, right, row ahead (4 cells), front row
# (2 cells), sonar cells (2 · range) — each an (dx, dy) pair from the block's north-west cell.
G_FORWARD, G_RIGHT, G_AHEAD, G_FRONT, G_SONAR = 0, 2, 4, 12, 16
# columns of the world constants wc[:] (W_HANDOFFS: 1 when hand-offs are allowed, W_RELAYS:
# 1 when pickups from relay offers are, W_RING: the nearest ring a relay offer may lie in)
(W_WIDTH, W_HEIGHT, W_ROBOTS, W_CAPACITY, W_SONAR, W_X0, W_Y0, W_X1, W_Y1, W_HANDOFFS,
 W_RELAYS, W_RING) = range(12)
FAR = 1 << 30  # farther from the dump than any cell (an empty robot's load_from)
U = np.uintp  # an index known non-negative: numba adds no wrap-around code for unsigned ones

@kernel()
def layout(hw, n):
    """Offsets (occ, x, y, heading, carried, memory, load_from, relay_load, counters, length)
    of the world buffer."""
    occ = hw
    rx = 2 * hw
    cnt = rx + N_ROBOT_FIELDS * n
    return (occ, rx, rx + n, rx + 2 * n, rx + 3 * n, rx + 4 * n, rx + 5 * n, rx + 6 * n, cnt,
            cnt + N_COUNTERS)


@kernel(inline="always")
def dump_distance(cx, cy, x0, y0, x1, y1):
    """Chebyshev distance of cell (cx, cy) to the dumping area [x0, x1) × [y0, y1)."""
    return max(x0 - cx, cx - (x1 - 1), y0 - cy, cy - (y1 - 1), 0)


@kernel()
def dump_distances(wc, dist):
    """Fill ``dist`` int32[H·W] with each cell's ``dump_distance`` (flat index y·W + x): a
    table lookup in ``act`` keeps the dumping area's four bounds out of its registers."""
    w, h = wc[W_WIDTH], wc[W_HEIGHT]
    for cy in range(h):
        for cx in range(w):
            dist[cy * w + cx] = dump_distance(cx, cy, wc[W_X0], wc[W_Y0], wc[W_X1], wc[W_Y1])


@kernel(inline="always")
def sense(ws, wc, geo, colour, light, bx, by, masks):
    """Input masks uint64[N] of every robot, read from the state ``ws`` (SPEC §1.4, §6.2–6.4).

    ``colour`` uint8[H, W]; ``light`` uint64[4, 2H + 1, 2W + 1]: the LP / LD bits for heading h
    and beacon − centre = (vx, vy) at ``[h, vy + H, vx + W]``; (bx, by) the beacon vertex.
    Every index is non-negative where it is read, so given as ``U`` (no wrap-around code)."""
    w, h, n, sonar = wc[W_WIDTH], wc[W_HEIGHT], wc[W_ROBOTS], wc[W_SONAR]
    occ, rx, ry, rh, _, rm, _, _, _, _ = layout(w * h, n)
    for i in range(n):
        x, y, hd = ws[U(rx + i)], ws[U(ry + i)], ws[U(rh + i)]
        m = np.uint64(1) << np.uint64(BIAS_BIT)
        m |= np.uint64(ws[U(rm + i)]) << np.uint64(MEMORY_BIT)
        for k in range(N_VIEW):
            cx, cy = x + geo[U(hd), G_AHEAD + 2 * k], y + geo[U(hd), G_AHEAD + 2 * k + 1]
            c = ORANGE
            if cx >= 0 and cx < w and cy >= 0 and cy < h:
                c = colour[U(cy), U(cx)]
                if ws[U(cy * w + cx)] >> UNIT_SHIFT > 0:
                    m |= np.uint64(1) << np.uint64(k)
            m |= np.uint64(1) << np.uint64(COLOUR_BIT + N_COLOURS * k + c)
        for k in range(2 * sonar):
            cx, cy = x + geo[U(hd), G_SONAR + 2 * k], y + geo[U(hd), G_SONAR + 2 * k + 1]
            hit = True
            if cx >= 0 and cx < w and cy >= 0 and cy < h:
                o = ws[U(occ + cy * w + cx)]
                hit = o != 0 and o != i + 1
            if hit:
                m |= np.uint64(1) << np.uint64(SONAR_BIT + k // sonar)
        m |= light[U(hd), U(by - y - 1 + h), U(bx - x - 1 + w)]
        masks[i] = m


@kernel(inline="always")
def act(ws, wc, geo, dist, bits, order, rows, n_rows, set_last):
    """One timestep's actuation (SPEC §1.6, §6.5): robots ``order`` int[N] act one after
    another, each running its triggered behaviours (``bits`` uint32[N]) in the execution order
    of ``rows`` int32[M, 5] (behaviour, lateral, forward, turn, pickup; the first ``n_rows``
    are used); then its memory bits are written (in the same pass: no move reads them, so as
    if after all robots), the later in execution order winning where a bit is both set and
    cleared (``set_last`` bool[4]: set runs after clear). Drops and pickups
    keep the relay tracking (``antjax.world.step``'s ``_dump`` / ``_pickup``); ``dist``
    int32[H·W] is ``dump_distances``.

    One function body on purpose (small helpers taking arrays cost a reference count per call
    and are not inlined): collisions read the occupancy grid, moves rewrite it. Every index is
    non-negative and given as ``U`` (no wrap-around code); the counters are summed locally
    and added to the buffer once."""
    w, h, n, cap = wc[W_WIDTH], wc[W_HEIGHT], wc[W_ROBOTS], wc[W_CAPACITY]
    handoffs_on, relays_on, ring = wc[W_HANDOFFS] != 0, wc[W_RELAYS] != 0, wc[W_RING]
    occ, rx, ry, rh, rc, rm, rf, rr, cnt, _ = layout(w * h, n)
    handoffs, delivered, removed, attempted, blocked, relayed = 0, 0, 0, 0, 0, 0
    set_mask = 0  # set_last as a 4-bit mask
    for bit in range(N_MEMORY_BITS):
        set_mask |= int(set_last[bit]) << bit
    for j in range(n):
        i = order[j]
        b = int(bits[U(i)])
        x, y, hd, load = ws[U(rx + i)], ws[U(ry + i)], ws[U(rh + i)], ws[U(rc + i)]
        load_from, relay_load = ws[U(rf + i)], ws[U(rr + i)]
        for q in range(n_rows):
            beh = rows[q, 0]
            if (b >> np.uint32(beh)) & np.uint32(1) == 0:
                continue
            lateral, forward, turn, pickup = rows[q, 1], rows[q, 2], rows[q, 3], rows[q, 4]
            if beh == DUMP and load > 0:  # Dump: alternate front-left, front-right
                outside = 0
                for c in range(2):
                    amount = (load + 1 - c) // 2
                    if amount > 0:
                        cx = x + geo[U(hd), G_FRONT + 2 * c]
                        cy = y + geo[U(hd), G_FRONT + 2 * c + 1]
                        k = U(cy * w + cx)
                        d = dist[k]
                        offer = (d >= ring) & (load_from - d >= RELAY_MIN)
                        ws[k] = (((ws[k] >> UNIT_SHIFT) + amount) << UNIT_SHIFT) | (
                            OFFERED * offer) | (i + 1)
                        out = amount * (d > 0)
                        delivered += amount - out
                        outside += out
                relayed += max(relay_load - outside, 0)
                load, load_from, relay_load = 0, NO_LOAD, 0
            moved = False
            translates = lateral != 0 or forward != 0
            if translates:  # branch-free below: whether a move is free is unpredictable
                nx = x + lateral * geo[U(hd), G_RIGHT] + forward * geo[U(hd), G_FORWARD]
                ny = y + lateral * geo[U(hd), G_RIGHT + 1] + forward * geo[U(hd), G_FORWARD + 1]
                inside = (nx >= 0) & (ny >= 0) & (nx <= w - 2) & (ny <= h - 2)
                top = occ + inside * (ny * w + nx)  # the grid's first cells when outside
                moved = inside
                for o in (ws[U(top)], ws[U(top + 1)], ws[U(top + w)], ws[U(top + w + 1)]):
                    moved &= (o == 0) | (o == i + 1)
                old = occ + y * w + x
                keep = 1 - moved  # clear the old block, then fill the new one (they overlap)
                ws[U(old)] *= keep
                ws[U(old + 1)] *= keep
                ws[U(old + w)] *= keep
                ws[U(old + w + 1)] *= keep
                new = moved * (i + 1)
                for c in (top, top + 1, top + w, top + w + 1):
                    ws[U(c)] = ws[U(c)] * keep + new
                x, y = x + moved * (nx - x), y + moved * (ny - y)
                attempted += 1
                blocked += keep
            turns = moved | (not translates) | (beh == DUMP)
            hd = (hd + turn * turns) & 3
            if moved and pickup != 0:
                for c in range(2):
                    room = cap - load
                    if room <= 0:
                        break
                    cx = x + geo[U(hd), G_FRONT + 2 * c]
                    cy = y + geo[U(hd), G_FRONT + 2 * c + 1]
                    k = U(cy * w + cx)
                    units = ws[k] >> UNIT_SHIFT
                    if units == 0:
                        continue
                    d = dist[k]
                    last = (ws[k] & MAX_ROBOTS) - 1
                    handed = (d > 0) & (last >= 0) & (last != i)
                    offered = (ws[k] & OFFERED) != 0
                    if handed & (not (handoffs_on & (relays_on | (not offered)))):
                        continue
                    take = min(units, room)
                    ws[k] -= take << UNIT_SHIFT
                    load_from = min(load_from + FAR * (load == 0), d)  # d when it was empty
                    load += take
                    removed += take * (d == 0)
                    handoffs += take * handed
                    relay_load += take * (handed & offered)
        ws[U(rx + i)], ws[U(ry + i)], ws[U(rh + i)], ws[U(rc + i)] = x, y, hd, load
        ws[U(rf + i)], ws[U(rr + i)] = load_from, relay_load
        on, off = 0, 0  # its memory bits, branch-free: the bits are unpredictable
        for bit in range(N_MEMORY_BITS):
            on |= ((b >> (4 + 2 * bit)) & 1) << bit
            off |= ((b >> (5 + 2 * bit)) & 1) << bit
        wins = on & (~off | set_mask)
        ws[U(rm + i)] = (ws[U(rm + i)] | wins) & ~(off & ~wins)
    for c, total in ((HANDOFFS, handoffs), (DELIVERED, delivered), (REMOVED, removed),
                     (ATTEMPTED, attempted), (BLOCKED, blocked), (RELAYED, relayed)):
        ws[U(cnt + c)] += total

