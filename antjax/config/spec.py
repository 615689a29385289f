"""SPEC constants the sections and the code share (never a number typed twice): the input
vector, the tissue's gene grid, the behaviour sets, fan-in and seed limits.
"""

from __future__ import annotations

from antjax.encoding import N_INPUTS  # noqa: F401  (SPEC §1.4: the input vector, bias included)

# SPEC §6.8: every float gene of the tissue is k / GENE_GRID for an integer k in its range.
GENE_GRID = 128
WEIGHT_UNITS = (-128, 128)  # u, w, θ1, θ2: k = −128..128
CONC_UNITS = (2, 128)  # conc: k = 2..128
BASIS, PRIMITIVES = "basis", "primitives"
GENE, NEURON = "gene", "neuron"  # tissue.mutation_unit: what the point-mutation rate is per
AUTO = "auto"  # evaluation.batch_size / robot_unroll chosen for the device
N_BEHAVIOURS = {BASIS: 12, PRIMITIVES: 20}
# Fan-in limit of the FC / PC units: weights read at 2**-14 keep float32 net inputs exact
# (see antjax/controllers/fixed.py).
FIXED_MAX_FAN_IN = 1023
# jax.random.key(seed) keeps 32 bits of the seed (x64 off): larger seeds would alias smaller ones
MAX_SEED = 2**32 - 1
