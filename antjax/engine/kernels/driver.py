"""The native engine's driver: every episode of a generation in one parallel numba loop.

A work unit is one individual and a contiguous group of its scenarios (``prange`` over units);
each unit runs its episodes step by step — ``sense`` the robots (``kernels.world``), decide
their behaviour bits, ``act`` — and writes the episode totals. Who decides is the ``kind``:
an evolved controller (``kernels.control``: ANT, FIXED, NEAT, through the memo table), a
policy without genes given per step (``GIVEN``: the behaviour bits themselves, as the random
baseline draws them) or a hand-designed controller with one random word per robot and step
(``GREEDY``, ``DESIGNER``: ``kernels.designer``). The kernels take no random numbers:
scenarios (start states, per-step robot orders) and the words come from JAX, so results are
deterministic and the same as the JAX engine's.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from antjax.encoding import COUNTERS
from antjax.engine.kernels.cache import kernel
from antjax.engine.kernels.control import SCRATCH_ROWS, controller_bits, memo_slot, scratch_length
from antjax.engine.kernels.designer import designer_bits, greedy_bits
from antjax.engine.kernels.world import (
    W_HEIGHT,
    W_WIDTH,
    W_X0,
    W_X1,
    W_Y0,
    W_Y1,
    act,
    dump_distances,
    sense,
)
from antjax.world.state import UNIT_SHIFT

# the kinds without genes (the evolved ones are ``kernels.control.KINDS``), by ``native_kind``
GIVEN, GREEDY, DESIGNER = 3, 4, 5
GENE_LESS = {"given": GIVEN, "greedy": GREEDY, "designer": DESIGNER}
N_COUNTERS = len(COUNTERS)


@kernel(parallel=True)
def episodes(kind, words, header, given, wc, geo, colour, light, beacon, start, orders, rows,
             n_rows, set_last, groups, table_bits, counts, final, memo_stats):
    """Every episode of P individuals × S scenarios, written to ``counts`` int32[P, S, 7]
    (units on the dumping area at the end, then the counters HANDOFFS..RELAYED) and, when
    ``final`` has P rows, the final world buffers to ``final`` int32[P, S, L].

    ``kind``: ANT, FIXED or NEAT (``kernels.control``: phenotypes in the generic slot
    ``words`` int32[P, G] / ``header``), GIVEN (behaviour bits ``given`` uint32[S, T, N], the
    same for every individual) or GREEDY / DESIGNER (``given`` their random words); the kinds
    without genes take an empty slot.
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
        scratch = np.zeros((SCRATCH_ROWS, scratch_length(kind, header)), np.int32)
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
                        bits[i] = controller_bits(kind, words, header, p, masks[i], scratch)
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
