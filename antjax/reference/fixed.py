"""Plain-NumPy reference of the FC / PC forward pass (SPEC §4; ``antjax/controllers/fixed.py``).

Written loop by loop for clarity, as an independent check of the JAX controller. A genome is a
dict of NumPy arrays with the field names of ``FixedGenome``:

- ``size`` hidden units alive (slots ``0..size−1``), ``w_in``/``m_in`` [H, 41] their incoming
  weights and connection mask, ``th_hidden`` [H] their thresholds;
- ``w_out``/``m_out`` [K, H] the output units' weights and connections from the hidden slots,
  ``th_out`` [K] their thresholds.

A threshold unit outputs 1 iff ``Σ w·x ≥ θ`` over its connections (x the 0/1 outputs of its
sources); dead hidden slots output 0; behaviour k is triggered iff output unit k outputs 1.

Arithmetic is exact: weights and thresholds are read as integers in units of 2**-14 (rounded to
nearest, ties to even) and net inputs are Python integer sums, so no rounding can disagree.
"""

from __future__ import annotations

import numpy as np

QUANTUM_BITS = 14


def to_units(values) -> list:
    """Weights or thresholds (any shape) as nested lists of integer 2**-14 steps."""
    scaled = np.asarray(values, dtype=np.float32).astype(np.float64) * 2**QUANTUM_BITS
    return np.rint(scaled).astype(np.int64).tolist()


def fires(weights: list, mask: list, sources: list, threshold: int) -> int:
    """1 iff the sum of the weights of connected sources that are on is ≥ the threshold."""
    net = 0
    for j in range(len(sources)):
        if mask[j] and sources[j]:
            net += weights[j]
    return 1 if net >= threshold else 0


def forward_many(genome: dict, inputs) -> np.ndarray:
    """bool[M, K]: the triggered behaviours for each row of input bits ``inputs`` [M, 41]."""
    size = int(genome["size"])
    w_in, th_hidden = to_units(genome["w_in"]), to_units(genome["th_hidden"])
    w_out, th_out = to_units(genome["w_out"]), to_units(genome["th_out"])
    m_in = np.asarray(genome["m_in"], dtype=bool).tolist()
    m_out = np.asarray(genome["m_out"], dtype=bool).tolist()
    n_slots, n_out = len(th_hidden), len(th_out)
    rows = np.asarray(inputs).reshape(-1, np.shape(inputs)[-1])
    result = np.zeros((len(rows), n_out), dtype=bool)
    for r, row in enumerate(rows):
        bits = [1 if b else 0 for b in row.tolist()]
        hidden = [0] * n_slots
        for i in range(size):
            hidden[i] = fires(w_in[i], m_in[i], bits, th_hidden[i])
        for k in range(n_out):
            result[r, k] = fires(w_out[k], m_out[k], hidden, th_out[k]) == 1
    return result


def forward(genome: dict, inputs) -> np.ndarray:
    """bool[K]: the behaviours triggered by one robot's input bits (length 41)."""
    return forward_many(genome, np.asarray(inputs)[None])[0]
