"""The native CPU engine's numba kernels: whole episodes of the world of SPEC §1 / §6 with the
ANT (SPEC §2.4, §6.7–6.8), FC / PC or NEAT (SPEC §4) control step, in integer arithmetic.

Every numba function of the engine lives in this one file on purpose: numba's on-disk cache
(``cache=True``) is invalidated only by changes to the file of the cached function itself, so a
kernel split over several files could load stale machine code after an edit of a helper file.

World state: one flat int32 buffer per world (see ``layout``) — packed cells (units << 9 |
offered << 8 | last dropper + 1, as ``antjax.world.state.pack_cells``), an occupancy grid
(robot + 1 under each block, 0 free), per-robot x, y, heading, carried, memory (4-bit mask),
load_from and relay_load (the relay tracking of docs/decisions.md), and the counters.
A controller input is a uint64 mask of the 41 input bits (bit i = input i, SPEC §6.4); its
output a uint32 mask of the K behaviour bits.

Controllers are deterministic functions of the input mask, so each work unit (one individual,
a group of its scenarios) memoises them in a small open-addressing table; a miss runs the full
integer control step (``ant_bits`` / ``fixed_bits`` / ``neat_bits``). The kernels take no
random numbers: scenarios (start states, per-step robot orders) come from JAX, so results are
deterministic.

Performance notes (measured, docs/performance.md): ``sense`` and ``act`` are inlined into
``episodes`` and each is one function body (small helpers taking arrays are not inlined by
numba and reference-count every array argument per call); with random behaviour bits the cost
is branch misprediction, so memory writes and moves are branch-free; per-step rows of the
tables are read by index, never as views (a view is reference-counted too). Indices known
non-negative are cast to ``U`` (uintp): numba adds a wrap-around select to every signed index;
dropping it from ``act``, with the counters summed in locals, the dump distances read from a
table and each robot's memory bits written in its own pass, ran the world alone
(``scripts/benchmark_world.py``, 10,000 worlds) 22–24 % faster on a 2-core AMD EPYC (1 and 2
threads, same bits); making the triggered-bit test or the pickup branch-free made it slower.
"""

from __future__ import annotations

import numba as nb
import numpy as np

# -- layout of the world buffer and the tables ------------------------------------------------

HANDOFFS, DELIVERED, REMOVED, ATTEMPTED, BLOCKED, RELAYED = range(6)
N_COUNTERS = 6
N_ROBOT_FIELDS = 7  # x, y, heading, carried, memory, load_from, relay_load
UNIT_SHIFT, OFFERED, MAX_ROBOTS = 9, 256, 255  # the cell packing of antjax.world.state
NO_LOAD, RELAY_MIN = -1, 2  # as antjax.world.state / step
# columns of the geometry table geo[h, :]: forward, right, row ahead (4 cells), front row
# (2 cells), sonar cells (2 · range) — each an (dx, dy) pair from the block's north-west cell.
G_FORWARD, G_RIGHT, G_AHEAD, G_FRONT, G_SONAR = 0, 2, 4, 12, 16
# columns of the world constants wc[:] (W_HANDOFFS: 1 when hand-offs are allowed)
W_WIDTH, W_HEIGHT, W_ROBOTS, W_CAPACITY, W_SONAR, W_X0, W_Y0, W_X1, W_Y1, W_HANDOFFS = range(10)
# the input layout (SPEC §6.4, ``antjax.world.sensors.INPUT``; native.py checks they agree)
N_INPUTS, BIAS_BIT, MEMORY_BIT, SONAR_BIT, COLOUR_BIT = 41, 40, 36, 20, 4
LP_BIT, LD_BIT, LD_LEVELS, N_COLOURS, LP_LEFT, LP_CENTER, LP_RIGHT = 22, 25, 11, 4, 0, 1, 2
BLUE, RED, ORANGE = 1, 2, 3  # colours (antjax.world.layout)
NEAR_BEACON = 2  # the greedy controller's dump rings (antjax.world.scripted)
# behaviour bits the greedy controller triggers (``antjax.world.behaviours.NAMES``)
B_DUMP, B_FORWARD, B_TURN_RIGHT, B_TURN_LEFT = 0, 1, 2, 3
B_SET_LOADED, B_CLEAR_LOADED, B_SET_ON_RED, B_CLEAR_ON_RED = 4, 5, 6, 7
TABLE_PROBES = 16
BIG = 1 << 30  # stands for ±∞ thresholds of the activation encoding (|net| < 2**20)
U = np.uintp  # an index known non-negative: numba adds no wrap-around code for unsigned ones


@nb.njit(cache=True)
def layout(hw, n):
    """Offsets (occ, x, y, heading, carried, memory, load_from, relay_load, counters, length)
    of the world buffer."""
    occ = hw
    rx = 2 * hw
    cnt = rx + N_ROBOT_FIELDS * n
    return (occ, rx, rx + n, rx + 2 * n, rx + 3 * n, rx + 4 * n, rx + 5 * n, rx + 6 * n, cnt,
            cnt + N_COUNTERS)


@nb.njit(cache=True, inline="always")
def dump_distance(cx, cy, x0, y0, x1, y1):
    """Chebyshev distance of cell (cx, cy) to the dumping area [x0, x1) × [y0, y1)."""
    return max(x0 - cx, cx - (x1 - 1), y0 - cy, cy - (y1 - 1), 0)


@nb.njit(cache=True)
def dump_distances(wc, dist):
    """Fill ``dist`` int32[H·W] with each cell's ``dump_distance`` (flat index y·W + x): a
    table lookup in ``act`` keeps the dumping area's four bounds out of its registers."""
    w, h = wc[W_WIDTH], wc[W_HEIGHT]
    for cy in range(h):
        for cx in range(w):
            dist[cy * w + cx] = dump_distance(cx, cy, wc[W_X0], wc[W_Y0], wc[W_X1], wc[W_Y1])


@nb.njit(cache=True, inline="always")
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
        for k in range(4):
            cx, cy = x + geo[U(hd), G_AHEAD + 2 * k], y + geo[U(hd), G_AHEAD + 2 * k + 1]
            c = ORANGE
            if cx >= 0 and cx < w and cy >= 0 and cy < h:
                c = colour[U(cy), U(cx)]
                if ws[U(cy * w + cx)] >> UNIT_SHIFT > 0:
                    m |= np.uint64(1) << np.uint64(k)
            m |= np.uint64(1) << np.uint64(COLOUR_BIT + 4 * k + c)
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


@nb.njit(cache=True, inline="always")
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
    handoffs_on = wc[W_HANDOFFS] != 0
    occ, rx, ry, rh, rc, rm, rf, rr, cnt, _ = layout(w * h, n)
    handoffs, delivered, removed, attempted, blocked, relayed = 0, 0, 0, 0, 0, 0
    set_mask = 0  # set_last as a 4-bit mask
    for bit in range(4):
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
            if beh == 0 and load > 0:  # Dump: alternate front-left, front-right
                outside = 0
                for c in range(2):
                    amount = (load + 1 - c) // 2
                    if amount > 0:
                        cx = x + geo[U(hd), G_FRONT + 2 * c]
                        cy = y + geo[U(hd), G_FRONT + 2 * c + 1]
                        k = U(cy * w + cx)
                        d = dist[k]
                        offer = (d >= RELAY_MIN) & (load_from - d >= RELAY_MIN)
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
            turns = moved | (not translates) | (beh == 0)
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
                    if handed & (not handoffs_on):
                        continue
                    take = min(units, room)
                    ws[k] -= take << UNIT_SHIFT
                    load_from = min(load_from + BIG * (load == 0), d)  # d when it was empty
                    load += take
                    removed += take * (d == 0)
                    handoffs += take * handed
                    relay_load += take * (handed & ((ws[k] & OFFERED) != 0))
        ws[U(rx + i)], ws[U(ry + i)], ws[U(rh + i)], ws[U(rc + i)] = x, y, hd, load
        ws[U(rf + i)], ws[U(rr + i)] = load_from, relay_load
        on, off = 0, 0  # its memory bits, branch-free: the bits are unpredictable
        for bit in range(4):
            on |= ((b >> (4 + 2 * bit)) & 1) << bit
            off |= ((b >> (5 + 2 * bit)) & 1) << bit
        wins = on & (~off | set_mask)
        ws[U(rm + i)] = (ws[U(rm + i)] | wins) & ~(off & ~wins)
    for c, total in ((HANDOFFS, handoffs), (DELIVERED, delivered), (REMOVED, removed),
                     (ATTEMPTED, attempted), (BLOCKED, blocked), (RELAYED, relayed)):
        ws[U(cnt + c)] += total


@nb.njit(cache=True)
def _fires(cmp, num, n):
    """The encoded activation (sign, lo, hi, invert) of net input num / n, exactly:
    (lo ≤ sign·num/n < hi) XOR invert, as integer comparisons (n ≥ 1)."""
    y = cmp[0] * num
    return (cmp[1] * n <= y and y < cmp[2] * n) != (cmp[3] != 0)


@nb.njit(cache=True)
def ant_bits(ant, p, mask, on_bits, conc, state, n_act, n_on):
    """Behaviour mask uint32 of individual ``p``'s tissue for input ``mask`` (SPEC §2.4).

    ``ant`` = (dec_n int32[P], dec_u int32[P, D, 41], dec_cmp int32[P, D, 4], mot_n int32[P],
    mot_site int32[P, S], field int32[P, S, D], mot_cmp int32[P, S, 4], w int32[P, S, 9],
    tag int32[P, S], dims int32[4] = X, Y, Z, K): gene values in units of 1/128, motor arrays of
    ``field`` indexed by position in the site-ordered list of alive motor neurons, the others
    by site. ``on_bits``, ``conc``, ``state``, ``n_act``, ``n_on``: scratch arrays."""
    dec_n, dec_u, dec_cmp, mot_n, mot_site, field, mot_cmp, wts, tag, dims = ant
    n_in = 0
    for i in range(N_INPUTS):
        if (mask >> np.uint64(i)) & np.uint64(1):
            on_bits[n_in] = i
            n_in += 1
    fired = 0
    for d in range(dec_n[p]):
        num = 0
        for k in range(n_in):
            num += dec_u[p, d, on_bits[k]]
        if _fires(dec_cmp[p, d], num, max(1, n_in)):
            fired |= 1 << d
    if fired == 0:
        return np.uint32(0)
    c_max = 0
    for q in range(mot_n[p]):
        c = 0
        for d in range(dec_n[p]):
            if (fired >> d) & 1:
                c += field[p, q, d]
        conc[q] = c
        c_max = max(c_max, c)
    if c_max == 0:
        return np.uint32(0)
    nx, ny, n_beh = dims[0], dims[1], dims[3]
    xy = nx * ny
    state[:] = 0
    n_act[:n_beh] = 0
    n_on[:n_beh] = 0
    for q in range(mot_n[p]):
        if conc[q] != c_max:
            continue
        site = mot_site[p, q]
        z, rest = site // xy, site % xy
        y, x = rest // nx, rest % nx
        num, cnt = 0, 0
        for j in range(9):
            xx, yy = x + j % 3 - 1, y + j // 3 - 1
            if xx < 0 or xx >= nx or yy < 0 or yy >= ny:
                continue
            pos = yy * nx + xx
            if z == 0:
                v = pos < N_INPUTS and (mask >> np.uint64(pos)) & np.uint64(1) != 0
            else:
                v = state[(z - 1) * xy + pos] != 0
            if v:
                num += wts[p, site, j]
                cnt += 1
        out = _fires(mot_cmp[p, site], num, max(1, cnt))
        state[site] = out
        k = tag[p, site]
        if k >= 0:
            n_act[k] += 1
            n_on[k] += out
    bits = np.uint32(0)
    for k in range(n_beh):
        if n_act[k] > 0 and 2 * n_on[k] >= n_act[k]:
            bits |= np.uint32(1) << np.uint32(k)
    return bits


@nb.njit(cache=True)
def fixed_bits(fixed, p, mask, on_bits, hidden):
    """Behaviour mask uint32 of FC / PC network ``p`` for input ``mask`` (SPEC §4).

    ``fixed`` = (w_in int32[P, 41, H], th_hidden int32[P, H], w_out int32[P, H, K],
    th_out int32[P, K]) in units of 2**-14; dead hidden slots have threshold ``BIG``."""
    w_in, th_hidden, w_out, th_out = fixed
    n_in = 0
    for i in range(N_INPUTS):
        if (mask >> np.uint64(i)) & np.uint64(1):
            on_bits[n_in] = i
            n_in += 1
    n_hidden = th_hidden.shape[1]
    for u in range(n_hidden):
        num = 0
        for k in range(n_in):
            num += w_in[p, on_bits[k], u]
        hidden[u] = num >= th_hidden[p, u]
    bits = np.uint32(0)
    for k in range(th_out.shape[1]):
        num = 0
        for u in range(n_hidden):
            if hidden[u]:
                num += w_out[p, u, k]
        if num >= th_out[p, k]:
            bits |= np.uint32(1) << np.uint32(k)
    return bits


@nb.njit(cache=True)
def neat_bits(neat, p, mask, on_bits, fired, value):
    """Behaviour mask uint32 of NEAT network ``p`` for input ``mask``
    (``antjax.controllers.neat``): its step units in layer order, each firing iff
    bias + Σ w over the active inputs and the units that fired before it is ≥ 0.

    ``neat`` = (w_in int32[P, 41, M], w_hid int32[P, M, M] source slot → node slot,
    bias int32[P, M], order int32[P, M] node slots by layer, n_nodes int32[P], n_out
    int32[1]) in units of 2**-10; output node k is slot k."""
    w_in, w_hid, bias, order, n_nodes, n_out = neat
    n_in = 0
    for i in range(N_INPUTS):
        if (mask >> np.uint64(i)) & np.uint64(1):
            on_bits[n_in] = i
            n_in += 1
    for u in range(bias.shape[1]):
        value[u] = 0
    n_fired = 0
    for j in range(n_nodes[p]):
        u = order[p, j]
        num = bias[p, u]
        for k in range(n_in):
            num += w_in[p, on_bits[k], u]
        for k in range(n_fired):
            num += w_hid[p, fired[k], u]
        if num >= 0:
            value[u] = 1
            fired[n_fired] = u
            n_fired += 1
    bits = np.uint32(0)
    for k in range(n_out[0]):
        if value[k]:
            bits |= np.uint32(1) << np.uint32(k)
    return bits


@nb.njit(cache=True, inline="always")
def _bit(mask, i):
    """Input bit ``i`` of ``mask`` as 0 / 1."""
    return int((mask >> np.uint64(i)) & np.uint64(1))


@nb.njit(cache=True, inline="always")
def _one_hot_index(mask, start, size):
    """The index of the first set bit of the one-hot field [start, start + size), else 0
    (``argmax`` of the field)."""
    for k in range(size):
        if _bit(mask, start + k):
            return k
    return 0


@nb.njit(cache=True)
def greedy_bits(mask, word):
    """Behaviour mask uint32 of the greedy controller (``antjax.world.scripted``) for input
    ``mask`` and the robot's random word of the step (bits 0–2 a coin of eight, bit 3 the
    side of an obstacle turn), the same decisions as ``scripted.greedy_policy``."""
    coin = int(word & np.uint32(7))
    turn_right = int((word >> np.uint32(3)) & np.uint32(1))
    loaded, on_red = _bit(mask, MEMORY_BIT), _bit(mask, MEMORY_BIT + 1)
    blocked = _bit(mask, SONAR_BIT) | _bit(mask, SONAR_BIT + 1)
    lp = _one_hot_index(mask, LP_BIT, 3)
    level = _one_hot_index(mask, LD_BIT, LD_LEVELS)
    cell1, cell2 = COLOUR_BIT + N_COLOURS, COLOUR_BIT + 2 * N_COLOURS  # V2, V3's cells
    red_ahead = _bit(mask, cell1 + RED) | _bit(mask, cell2 + RED)
    blue_ahead = _bit(mask, cell1 + BLUE) | _bit(mask, cell2 + BLUE)
    in_rings = red_ahead | (blue_ahead & int(level >= 1) & int(level <= NEAR_BEACON))
    unit_ahead = _bit(mask, 1) | _bit(mask, 2)
    dump = loaded & on_red
    arm = loaded & (1 - on_red) & red_ahead & (1 - blocked)
    homing = loaded & (1 - on_red) & (1 - arm) & int(level > 0)
    toward = homing & int(lp != LP_CENTER) & (blocked | int(coin < 4))
    take = (1 - loaded) & unit_ahead & (1 - in_rings) & (1 - blocked)
    walk = (1 - dump) & (1 - arm) & (1 - take) & (1 - homing)
    keep_out = (1 - loaded) & unit_ahead & in_rings
    forward = arm | take | (homing & (1 - toward) & (1 - blocked)) | (
        walk & (1 - blocked) & (1 - keep_out) & int(coin >= 2))
    aside = (homing & (1 - toward) & blocked) | walk
    forced = blocked | keep_out
    walk_left = aside & ((forced & (1 - turn_right)) | ((1 - forced) & int(coin == 0)))
    walk_right = aside & ((forced & turn_right) | ((1 - forced) & int(coin == 1)))
    left = (toward & int(lp == LP_LEFT)) | walk_left
    right = (toward & int(lp == LP_RIGHT)) | walk_right
    bits = (dump << B_DUMP) | (forward << B_FORWARD) | (left << B_TURN_LEFT)
    bits |= (right << B_TURN_RIGHT) | (take << B_SET_LOADED) | (dump << B_CLEAR_LOADED)
    bits |= (arm << B_SET_ON_RED) | (dump << B_CLEAR_ON_RED)
    return np.uint32(bits)


@nb.njit(cache=True, inline="always")
def _ring(mask, j, level):
    """1 when cell j of the row ahead is one of the dump's rings as the designer sees it: RED,
    or BLUE at light level 1..NEAR_BEACON."""
    colour = _one_hot_index(mask, COLOUR_BIT + N_COLOURS * j, N_COLOURS)
    return int(colour == RED) | (int(colour == BLUE) & int(1 <= level <= NEAR_BEACON))


# the designer's tuned probabilities in eighths (``antjax.world.scripted``: the same numbers)
DESIGNER_TOWARD, DESIGNER_WALK_TURN = 0, 1


@nb.njit(cache=True)
def designer_bits(mask, word):
    """Behaviour mask uint32 of the designer (``antjax.world.scripted.designer_policy``, its
    rules in docs/decisions.md) for input ``mask`` and the robot's random word of the step
    (bits 0–2 a coin of eight, bit 3 the side of a turn not aimed at anything): the same
    decisions, one robot at a time; memory bits are written only where they change."""
    coin = int(word & np.uint32(7))
    side_right = int((word >> np.uint32(3)) & np.uint32(1))
    m1, m2 = _bit(mask, MEMORY_BIT), _bit(mask, MEMORY_BIT + 1)
    m3, m4 = _bit(mask, MEMORY_BIT + 2), _bit(mask, MEMORY_BIT + 3)
    blocked = _bit(mask, SONAR_BIT) | _bit(mask, SONAR_BIT + 1)
    lp = _one_hot_index(mask, LP_BIT, 3)
    level = _one_hot_index(mask, LD_BIT, LD_LEVELS)
    visible, inside = int(level > 0), int(level == 1)
    ring = (_ring(mask, 0, level), _ring(mask, 1, level), _ring(mask, 2, level),
            _ring(mask, 3, level))
    unit = (_bit(mask, 0) & (1 - ring[0]), _bit(mask, 1) & (1 - ring[1]),
            _bit(mask, 2) & (1 - ring[2]), _bit(mask, 3) & (1 - ring[3]))
    red_left = int(_one_hot_index(mask, COLOUR_BIT + N_COLOURS, N_COLOURS) == RED)
    got = (1 - m1) & m3 & (1 - m4) & (1 - (blocked & (unit[1] | unit[2])))
    loaded = m1 | got
    dump = loaded & m2 & ((1 - blocked) | (1 - red_left))
    give_way = loaded & m2 & blocked & red_left
    arm = loaded & (1 - m2) & red_left & (1 - inside) & (1 - blocked)
    cross = loaded & (1 - m2) & inside
    home = loaded & (1 - m2) & (1 - arm) & (1 - cross) & visible
    toward = home & int(lp != LP_CENTER) & (blocked | int(coin < DESIGNER_TOWARD))
    home_aside = home & (1 - toward) & blocked
    search = loaded & (1 - m2) & (1 - arm) & (1 - visible) & (1 - m4)
    lost = loaded & (1 - m2) & (1 - arm) & (1 - visible) & m4
    seen_right = (m3 & int(lp == LP_CENTER)) | int(lp == LP_RIGHT)
    take = (1 - loaded) & (unit[1] | unit[2]) & (1 - blocked)
    ring_ahead = ring[1] | ring[2]
    ring_unit = (_bit(mask, 1) & ring[1]) | (_bit(mask, 2) & ring[2])
    keep_out = (1 - loaded) & (1 - take) & (ring_unit | int(ring_ahead != inside))
    free = (1 - loaded) & (1 - take) & (1 - keep_out)
    turn_to = free & m4
    sidestep = free & (1 - m4) & (unit[0] | unit[3]) & (1 - blocked)
    walk = lost | cross | (free & (1 - m4) & (1 - sidestep))
    walk_turn = walk & (blocked | int(coin < DESIGNER_WALK_TURN))
    aside = give_way | home_aside | keep_out | walk_turn
    left = (toward & int(lp == LP_LEFT)) | ((search | turn_to) & (1 - m3)) | (
        aside & (1 - side_right))
    right = (toward & int(lp == LP_RIGHT)) | ((search | turn_to) & m3) | (aside & side_right)
    forward = arm | (home & (1 - toward) & (1 - blocked)) | take | sidestep | (
        walk & (1 - walk_turn))
    kept = loaded & (1 - dump)
    want = (kept, arm,
            take | (sidestep & (1 - unit[0])) | (kept & (1 - visible) & m3) | (
                kept & visible & seen_right),
            sidestep | search | lost)
    bits = (dump << B_DUMP) | (forward << B_FORWARD) | (left << B_TURN_LEFT)
    bits |= right << B_TURN_RIGHT
    for b, now in enumerate((m1, m2, m3, m4)):
        bits |= (want[b] & (1 - now)) << (B_SET_LOADED + 2 * b)
        bits |= (now & (1 - want[b])) << (B_SET_LOADED + 2 * b + 1)
    return np.uint32(bits)


# controller kinds; GIVEN: behaviour bits given per step; GREEDY / DESIGNER: the greedy
# controller / the designer with one random word per robot and step given
ANT, FIXED, NEAT, GIVEN, GREEDY, DESIGNER = 0, 1, 2, 3, 4, 5


@nb.njit(cache=True)
def controller_bits(kind, ant, fixed, neat, p, mask, scratch):
    """Behaviour mask of individual ``p`` of the controller ``kind`` (ANT, FIXED or NEAT; the
    other kinds' tuples hold empty arrays). ``scratch`` int32[5, L] work space."""
    if kind == ANT:
        return ant_bits(ant, p, mask, scratch[0], scratch[1], scratch[2], scratch[3],
                        scratch[4])
    if kind == NEAT:
        return neat_bits(neat, p, mask, scratch[0], scratch[1], scratch[2])
    return fixed_bits(fixed, p, mask, scratch[0], scratch[1])


@nb.njit(cache=True, inline="always")
def memo_slot(keys, shift, mask):
    """The memo table slot of ``mask`` (its own or the first empty one on its probe path),
    or −1 when the path is full. keys uint64[2**(64 − shift)], 0 = empty (no input mask is
    0: the bias bit is always set); the probe path starts at a multiplicative hash of the
    mask and is linear."""
    size = keys.shape[0]
    slot = int((mask * np.uint64(0x9E3779B97F4A7C15)) >> np.uint64(shift))
    for k in range(TABLE_PROBES):
        s = (slot + k) & (size - 1)
        if keys[s] == mask or keys[s] == 0:
            return s
    return -1


@nb.njit(cache=True, parallel=True)
def episodes(kind, ant, fixed, neat, given, wc, geo, colour, light, beacon, start, orders, rows,
             n_rows, set_last, groups, table_bits, scratch_len, counts, final, memo_stats):
    """Every episode of P individuals × S scenarios, written to ``counts`` int32[P, S, 7]
    (units on the dumping area at the end, then the counters HANDOFFS..RELAYED) and, when
    ``final`` has P rows, the final world buffers to ``final`` int32[P, S, L].

    ``kind``: ANT, FIXED or NEAT (the controller tuple ``ant`` / ``fixed`` / ``neat``; the
    others hold empty arrays), GIVEN (behaviour bits ``given`` uint32[S, T, N], the same for
    every individual) or GREEDY / DESIGNER (``given`` their random words).
    ``colour`` uint8[Pw, H, W] and ``beacon`` int32[Pw, 2] with Pw = 1 (shared world) or P
    (one world per individual); ``start`` int32[S, L] start buffers; ``orders`` int32[S, T, N]
    robot orders per step; ``rows`` int32[P, M, 5] and ``n_rows`` motion rows in execution
    order; ``set_last`` bool[P, 4]. Work is split into P × ``groups`` units (an individual and
    a contiguous group of its scenarios), each with its own memo table of 2**``table_bits``
    inputs (``table_bits`` = 0: no table, every control step computed). When
    ``memo_stats`` int64[P · groups, 2] has a row per unit, each unit writes its (control
    steps, computed control steps) there."""
    n_p, n_s = rows.shape[0], start.shape[0]
    n_t, n = orders.shape[1], orders.shape[2]
    w = wc[W_WIDTH]
    length = start.shape[1]
    shift = 64 - max(table_bits, 1)
    for unit in nb.prange(n_p * groups):
        p, g = unit // groups, unit % groups
        pw = p if colour.shape[0] > 1 else 0
        keys = np.zeros(1 << table_bits, np.uint64)
        vals = np.zeros(1 << table_bits, np.uint32)
        lookups, computed = 0, 0
        scratch = np.zeros((5, scratch_len), np.int32)
        ws = np.empty(length, np.int32)
        masks = np.empty(n, np.uint64)
        bits = np.empty(n, np.uint32)
        order = np.empty(n, np.int32)
        dist = np.empty(w * wc[W_HEIGHT], np.int32)
        dump_distances(wc, dist)
        floor, bx, by = colour[pw], beacon[pw, 0], beacon[pw, 1]
        rows_p, set_last_p = rows[p], set_last[p]
        for s in range(g * n_s // groups, (g + 1) * n_s // groups):
            ws[:] = start[s]
            for t in range(n_t):
                for i in range(n):
                    order[i] = orders[s, t, i]
                if kind == GIVEN:
                    for i in range(n):
                        bits[i] = given[s, t, i]
                else:  # sense and act are inlined once each: one call site apiece
                    sense(ws, wc, geo, floor, light, bx, by, masks)
                    for i in range(n):
                        if kind == GREEDY:
                            bits[i] = greedy_bits(masks[i], given[s, t, i])
                            continue
                        if kind == DESIGNER:
                            bits[i] = designer_bits(masks[i], given[s, t, i])
                            continue
                        lookups += 1
                        slot = memo_slot(keys, shift, masks[i]) if table_bits > 0 else -1
                        if slot >= 0 and keys[slot] == masks[i]:
                            bits[i] = vals[slot]
                            continue
                        computed += 1
                        bits[i] = controller_bits(kind, ant, fixed, neat, p, masks[i], scratch)
                        if slot >= 0:
                            keys[slot], vals[slot] = masks[i], bits[i]
                act(ws, wc, geo, dist, bits, order, rows_p, n_rows, set_last_p)
            inside = 0
            for y in range(wc[W_Y0], wc[W_Y1]):
                for x in range(wc[W_X0], wc[W_X1]):
                    inside += ws[y * w + x] >> UNIT_SHIFT
            counts[p, s, 0] = inside
            for c in range(N_COUNTERS):
                counts[p, s, 1 + c] = ws[length - N_COUNTERS + c]
            if final.shape[0] == n_p:
                final[p, s] = ws
        if memo_stats.shape[0] == n_p * groups:
            memo_stats[unit, 0], memo_stats[unit, 1] = lookups, computed
