"""The evolved controllers' control steps in numba, and the memo table in front of them.

Every kind reads its phenotypes from the one generic slot of ``antjax.controllers.packing``:
``words`` int32[P, G] (individual p's fields, flattened) and ``header`` int32[F + E] (the
fields' offsets in a row, then the kind's sizes), at the positions its controller module names
(``ANT_*``, ``FIXED_*``, ``NEAT_*``). A control step maps an input mask (uint64, bit i = input
i of ``antjax.encoding.INPUT``) to a behaviour mask (uint32, bit k = behaviour k) in integer
arithmetic: the same bits as the JAX controllers (SPEC §6.8; FC / PC and NEAT read their
weights on exact grids).

Adding a kind: its fields and ``native_pack`` in its controller module, its ``*_bits`` here, its
number in ``KINDS`` and its branch in ``controller_bits`` and ``scratch_length``.

Controllers are deterministic functions of the input mask, so the driver memoises them per
work unit in a small open-addressing table (``memo_slot``); only a miss runs the control step.
"""

from __future__ import annotations

import numpy as np

from antjax.controllers.ant import (
    ANT_D,
    ANT_DEC_CMP,
    ANT_DEC_N,
    ANT_DEC_U,
    ANT_FIELD,
    ANT_K,
    ANT_MOT_CMP,
    ANT_MOT_N,
    ANT_MOT_SITE,
    ANT_S,
    ANT_TAG,
    ANT_W,
    ANT_X,
    ANT_Y,
)
from antjax.controllers.fixed import (
    FIXED_H,
    FIXED_K,
    FIXED_TH_HIDDEN,
    FIXED_TH_OUT,
    FIXED_W_IN,
    FIXED_W_OUT,
)
from antjax.controllers.neat import (
    NEAT_BIAS,
    NEAT_K,
    NEAT_M,
    NEAT_N_NODES,
    NEAT_ORDER,
    NEAT_W_HID,
    NEAT_W_IN,
)
from antjax.encoding import N_INPUTS
from antjax.engine.kernels.cache import kernel

ANT, FIXED, NEAT = 0, 1, 2
KINDS = {"ant": ANT, "fixed": FIXED, "neat": NEAT}  # ``Policy.native_kind`` → kernel
SCRATCH_ROWS = 5
TABLE_PROBES = 16


@kernel(inline="always")
def _on_bits(mask, on_bits):
    """Write the indices of the set input bits of ``mask`` to ``on_bits``; return their count."""
    n_in = 0
    for i in range(N_INPUTS):
        if (mask >> np.uint64(i)) & np.uint64(1):
            on_bits[n_in] = i
            n_in += 1
    return n_in


@kernel()
def _fires(words, p, at, num, n):
    """The encoded activation (sign, lo, hi, invert) at ``words[p, at:at + 4]`` of net input
    num / n, exactly: (lo ≤ sign·num/n < hi) XOR invert, as integer comparisons (n ≥ 1)."""
    y = words[p, at] * num
    return (words[p, at + 1] * n <= y and y < words[p, at + 2] * n) != (words[p, at + 3] != 0)


@kernel()
def ant_bits(words, header, p, mask, on_bits, conc, state, n_act, n_on):
    """Behaviour mask uint32 of individual ``p``'s tissue for input ``mask`` (SPEC §2.4), its
    genes in units of 1/128 (``antjax.controllers.ant.pack_tissue``). ``on_bits``, ``conc``,
    ``state``, ``n_act``, ``n_on``: scratch rows."""
    n_dec, n_sites = header[ANT_D], header[ANT_S]
    o_u, o_cmp, o_field = header[ANT_DEC_U], header[ANT_DEC_CMP], header[ANT_FIELD]
    o_site, o_mcmp, o_w, o_tag = (header[ANT_MOT_SITE], header[ANT_MOT_CMP], header[ANT_W],
                                  header[ANT_TAG])
    dec_n, mot_n = words[p, header[ANT_DEC_N]], words[p, header[ANT_MOT_N]]
    n_in = _on_bits(mask, on_bits)
    fired = 0
    for d in range(dec_n):
        num = 0
        for k in range(n_in):
            num += words[p, o_u + d * N_INPUTS + on_bits[k]]
        if _fires(words, p, o_cmp + 4 * d, num, max(1, n_in)):
            fired |= 1 << d
    if fired == 0:
        return np.uint32(0)
    c_max = 0
    for q in range(mot_n):
        c = 0
        for d in range(dec_n):
            if (fired >> d) & 1:
                c += words[p, o_field + q * n_dec + d]
        conc[q] = c
        c_max = max(c_max, c)
    if c_max == 0:
        return np.uint32(0)
    nx, ny, n_beh = header[ANT_X], header[ANT_Y], header[ANT_K]
    xy = nx * ny
    state[:n_sites] = 0
    n_act[:n_beh] = 0
    n_on[:n_beh] = 0
    for q in range(mot_n):
        if conc[q] != c_max:
            continue
        site = words[p, o_site + q]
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
                num += words[p, o_w + site * 9 + j]
                cnt += 1
        out = _fires(words, p, o_mcmp + 4 * site, num, max(1, cnt))
        state[site] = out
        k = words[p, o_tag + site]
        if k >= 0:
            n_act[k] += 1
            n_on[k] += out
    bits = np.uint32(0)
    for k in range(n_beh):
        if n_act[k] > 0 and 2 * n_on[k] >= n_act[k]:
            bits |= np.uint32(1) << np.uint32(k)
    return bits


@kernel()
def fixed_bits(words, header, p, mask, on_bits, hidden):
    """Behaviour mask uint32 of FC / PC network ``p`` for input ``mask`` (SPEC §4), its weights
    in units of 2**-14 (``FCController.native_pack``; dead hidden slots have threshold
    ``packing.BIG``)."""
    n_hidden, n_out = header[FIXED_H], header[FIXED_K]
    o_in, o_th, o_out, o_th_out = (header[FIXED_W_IN], header[FIXED_TH_HIDDEN],
                                   header[FIXED_W_OUT], header[FIXED_TH_OUT])
    n_in = _on_bits(mask, on_bits)
    for u in range(n_hidden):
        num = 0
        for k in range(n_in):
            num += words[p, o_in + on_bits[k] * n_hidden + u]
        hidden[u] = num >= words[p, o_th + u]
    bits = np.uint32(0)
    for k in range(n_out):
        num = 0
        for u in range(n_hidden):
            if hidden[u]:
                num += words[p, o_out + u * n_out + k]
        if num >= words[p, o_th_out + k]:
            bits |= np.uint32(1) << np.uint32(k)
    return bits


@kernel()
def neat_bits(words, header, p, mask, on_bits, fired, value):
    """Behaviour mask uint32 of NEAT network ``p`` for input ``mask``
    (``antjax.controllers.neat``): its step units in layer order, each firing iff
    bias + Σ w over the active inputs and the units that fired before it is ≥ 0 (units of
    2**-10); output node k is slot k."""
    m, n_out = header[NEAT_M], header[NEAT_K]
    o_in, o_hid, o_bias, o_order = (header[NEAT_W_IN], header[NEAT_W_HID], header[NEAT_BIAS],
                                    header[NEAT_ORDER])
    n_in = _on_bits(mask, on_bits)
    for u in range(m):
        value[u] = 0
    n_fired = 0
    for j in range(words[p, header[NEAT_N_NODES]]):
        u = words[p, o_order + j]
        num = words[p, o_bias + u]
        for k in range(n_in):
            num += words[p, o_in + on_bits[k] * m + u]
        for k in range(n_fired):
            num += words[p, o_hid + fired[k] * m + u]
        if num >= 0:
            value[u] = 1
            fired[n_fired] = u
            n_fired += 1
    bits = np.uint32(0)
    for k in range(n_out):
        if value[k]:
            bits |= np.uint32(1) << np.uint32(k)
    return bits


@kernel()
def scratch_length(kind, header):
    """The length of each of the ``SCRATCH_ROWS`` scratch rows ``controller_bits`` needs for
    ``kind``'s phenotypes: room for every input bit and for the kind's largest size."""
    if kind == ANT:
        size = max(header[ANT_S], header[ANT_K])
    elif kind == NEAT:
        size = header[NEAT_M]
    elif kind == FIXED:
        size = header[FIXED_H]
    else:
        size = 0
    return max(64, N_INPUTS, size)


@kernel()
def controller_bits(kind, words, header, p, mask, scratch):
    """Behaviour mask of individual ``p`` of controller ``kind`` (ANT, FIXED or NEAT) for input
    ``mask``. ``scratch`` int32[SCRATCH_ROWS, ``scratch_length``] work space."""
    if kind == ANT:
        return ant_bits(words, header, p, mask, scratch[0], scratch[1], scratch[2], scratch[3],
                        scratch[4])
    if kind == NEAT:
        return neat_bits(words, header, p, mask, scratch[0], scratch[1], scratch[2])
    return fixed_bits(words, header, p, mask, scratch[0], scratch[1])


@kernel(inline="always")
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
