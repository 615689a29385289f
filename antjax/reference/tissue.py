"""Plain-NumPy reference of one ANT control step (SPEC §2.3–2.4, §6.4, §6.7).

Written loop by loop for clarity, as an independent check of the JAX tissue. A genome is a dict
of NumPy arrays with the field names of the JAX ``Genome``; ``S = X·Y·Z`` sites, site ``s`` sits
at ``x = s mod X``, ``y = (s div X) mod Y`` and tissue index ``z = s div (X·Y)``, which is lattice
layer ``z + 1`` (the sensor layer 0 is not stored).

Arithmetic (SPEC §6.8), in Python integers so that it is obviously exact: every float gene is
read in grid units ``k = 128·gene`` (``units``: clipped to its range and rounded to the nearest
unit, ties to even; the identity on the grid genomes the operators make). A net input
``x = Σ w·s / n`` with ``n = max(1, Σ s)`` is kept as the pair ``(Σ k_w·s, n)`` and compared
with a threshold ``θ = k_θ / 128`` as ``x ≥ θ ⟺ Σ k_w·s ≥ k_θ·n``. Concentrations are summed
in units and ties are exact integer equalities.
"""

from __future__ import annotations

import numpy as np

from antjax.config import CONC_UNITS, GENE_GRID, WEIGHT_UNITS, TissueConfig

MOTOR, DECISION = 0, 1
DOWN, UP, DITCH, MOUND = 0, 1, 2, 3

# Motor weight j belongs to window offset (dx, dy) with j = 3·(dy+1) + (dx+1) (SPEC §6.4).
WINDOW_OFFSETS = tuple((j % 3 - 1, j // 3 - 1) for j in range(9))


def units(genes: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """int64: float genes in grid units ``k = 128·gene``, clipped to [lo, hi] and rounded to the
    nearest integer, ties to even (SPEC §6.8)."""
    scaled = np.asarray(genes, dtype=np.float64) * GENE_GRID
    return np.clip(np.rint(scaled), lo, hi).astype(np.int64)


def weight_units(genes: np.ndarray) -> np.ndarray:
    """int64: weights or thresholds in grid units, −128..128."""
    return units(genes, *WEIGHT_UNITS)


def activation(fn: int, num: int, n: int, theta1: int, theta2: int) -> int:
    """The modular activation function ``fn`` (SPEC §2.3, §6.7), 0 or 1, at the net input
    ``x = num / n`` (``n ≥ 1``): ``num`` and the thresholds are integers in grid units, and
    ``x ≥ θ`` is decided exactly as ``num ≥ θ·n``."""
    num, n = int(num), int(n)
    t1, t2 = int(theta1) * n, int(theta2) * n
    lo, hi = min(t1, t2), max(t1, t2)
    if fn == DOWN:
        return 0 if num >= t1 else 1
    if fn == UP:
        return 0 if num <= t2 else 1
    if fn == DITCH:
        return 0 if lo <= num < hi else 1
    if fn == MOUND:
        return 0 if num <= lo or num > hi else 1
    raise ValueError(f"unknown activation function code {fn}")


def net_input(weights: np.ndarray, states: np.ndarray) -> tuple[int, int]:
    """``Σ w·x / max(1, Σ x)`` for integer weights (grid units) and 0/1 states ``x``, as the
    exact pair ``(Σ w·x, max(1, Σ x))`` of integers (int64 sums of at most 41 terms ≤ 128)."""
    x = np.asarray(states, dtype=np.int64)
    return int(np.dot(np.asarray(weights, dtype=np.int64), x)), max(1, int(x.sum()))


def fires(genome: dict, site: int, weights: np.ndarray, states: np.ndarray) -> bool:
    """Whether the neuron at ``site`` outputs 1 on ``states`` read through ``weights``."""
    num, n = net_input(weight_units(weights), states)
    theta1, theta2 = weight_units(genome["theta"][site])
    return activation(genome["fn"][site], num, n, theta1, theta2) == 1


def site_coords(site: int, lattice: tuple[int, int, int]) -> tuple[int, int, int]:
    """``(x, y, z)`` of a site index; ``z`` is the tissue index 0..Z−1 (layer z + 1)."""
    nx, ny, _ = lattice
    return site % nx, (site // nx) % ny, site // (nx * ny)


def decision_states(genome: dict, cfg: TissueConfig, inputs: np.ndarray) -> np.ndarray:
    """bool[S]: the decision neurons that fire, ``fn(Σ u·s / max(1, Σ s))`` (SPEC §2.4 step 2)."""
    out = np.zeros(cfg.n_sites, dtype=bool)
    for site in range(cfg.n_sites):
        if genome["alive"][site] and genome["kind"][site] == DECISION:
            out[site] = fires(genome, site, genome["u"][site], inputs)
    return out


def concentration(genome: dict, cfg: TissueConfig, inputs: np.ndarray) -> np.ndarray:
    """int64[S]: the neurotransmitter concentration at every site in grid units (128·c; SPEC
    §2.4 step 3, §6.7, §6.8).

    Each firing decision neuron adds its ``conc`` over the L∞ cube of half-width ``radius``
    around its own site, clipped by the tissue lattice.
    """
    nx, ny, nz = cfg.lattice
    conc = units(genome["conc"], *CONC_UNITS)
    field = np.zeros((nz, ny, nx), dtype=np.int64)
    for site in np.flatnonzero(decision_states(genome, cfg, inputs)):
        x, y, z = site_coords(site, cfg.lattice)
        r = int(genome["radius"][site])
        cube = (slice(max(0, z - r), z + r + 1), slice(max(0, y - r), y + r + 1),
                slice(max(0, x - r), x + r + 1))
        field[cube] += conc[site]
    return field.reshape(-1)


def active_motor_neurons(genome: dict, cfg: TissueConfig, inputs: np.ndarray) -> np.ndarray:
    """bool[S]: alive motor neurons at the maximum concentration over alive motor sites,
    provided that maximum is > 0, ties exact (SPEC §2.4 step 4, §6.8)."""
    is_motor = genome["alive"] & (genome["kind"] == MOTOR)
    conc = concentration(genome, cfg, inputs)
    c_max = conc[is_motor].max(initial=0)
    if c_max <= 0:
        return np.zeros(cfg.n_sites, dtype=bool)
    return is_motor & (conc == c_max)


def sensor_layer(cfg: TissueConfig, inputs: np.ndarray) -> np.ndarray:
    """bool[Y, X]: lattice layer 0, input bit i at (x = i mod X, y = i div X), the rest 0."""
    nx, ny, _ = cfg.lattice
    layer = np.zeros(nx * ny, dtype=bool)
    layer[: len(inputs)] = np.asarray(inputs, dtype=bool)
    return layer.reshape(ny, nx)


def window(layer: np.ndarray, x: int, y: int) -> np.ndarray:
    """bool[9]: the 3×3 window of ``layer`` [Y, X] centred on (x, y), in weight order; sites
    outside the lattice read 0."""
    ny, nx = layer.shape
    states = np.zeros(9, dtype=bool)
    for j, (dx, dy) in enumerate(WINDOW_OFFSETS):
        if 0 <= x + dx < nx and 0 <= y + dy < ny:
            states[j] = layer[y + dy, x + dx]
    return states


def motor_states(genome: dict, cfg: TissueConfig, inputs: np.ndarray,
                 active: np.ndarray) -> np.ndarray:
    """bool[S]: motor outputs, evaluated layer by layer (SPEC §2.4 step 5, §6.7).

    An active motor neuron outputs ``fn(Σ w·x / max(1, Σ x))`` over the window below it (sensor
    bits for layer 1, motor outputs of the layer below otherwise); every other site outputs 0.
    """
    nx, ny, nz = cfg.lattice
    states = np.zeros((nz, ny, nx), dtype=bool)
    below = sensor_layer(cfg, inputs)
    for z in range(nz):
        for y in range(ny):
            for x in range(nx):
                site = z * nx * ny + y * nx + x
                if active[site]:
                    states[z, y, x] = fires(genome, site, genome["w"][site], window(below, x, y))
        below = states[z]
    return states.reshape(-1)


def vote(genome: dict, active: np.ndarray, outputs: np.ndarray) -> np.ndarray:
    """bool[K]: behaviour k triggers iff, among the active neurons tagged k, n_act > 0 and
    2·n_on ≥ n_act (SPEC §2.4 step 6, §6.7)."""
    n_behaviours = len(genome["order"])
    bits = np.zeros(n_behaviours, dtype=bool)
    for k in range(n_behaviours):
        voters = active & (genome["tag"] == k)
        n_act = int(voters.sum())
        n_on = int((voters & outputs).sum())
        bits[k] = n_act > 0 and 2 * n_on >= n_act
    return bits


def control_step(genome: dict, cfg: TissueConfig,
                 inputs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One control step: (behaviour bits bool[K], active motor neurons bool[S]) (SPEC §2.4)."""
    inputs = np.asarray(inputs, dtype=bool)
    active = active_motor_neurons(genome, cfg, inputs)
    outputs = motor_states(genome, cfg, inputs, active)
    return vote(genome, active, outputs), active
