"""Parity of the JAX tissue (develop + forward) with the NumPy reference: identical behaviour bits
and identical active-motor-neuron sets on random pre-grown, mutated and crossed-over genomes
under random and realistically structured input vectors, for K = 12 and K = 20."""

import jax
import numpy as np
import pytest

from antjax.config import N_INPUTS, TissueConfig
from antjax.reference import tissue as ref
from antjax.tissue import develop, forward, genome, variation

CFG = TissueConfig()
N_GENOMES = 1000


def realistic_inputs(rng: np.random.Generator, n: int) -> np.ndarray:
    """uint8[n, 41] shaped like real sensor vectors: V bits, four one-hot colours, sonar bits,
    one-hot LP and LD, memory bits, bias (SPEC §6.4)."""
    rows = np.zeros((n, N_INPUTS), dtype=np.uint8)
    rows[:, 0:4] = rng.integers(0, 2, (n, 4))
    for c in range(4):
        rows[np.arange(n), 4 + 4 * c + rng.integers(0, 4, n)] = 1
    rows[:, 20:22] = rng.integers(0, 2, (n, 2))
    rows[np.arange(n), 22 + rng.integers(0, 3, n)] = 1
    rows[np.arange(n), 25 + rng.integers(0, 11, n)] = 1
    rows[:, 36:40] = rng.integers(0, 2, (n, 4))
    rows[:, 40] = 1
    return rows


def random_inputs(rng: np.random.Generator, n: int) -> np.ndarray:
    """uint8[n, 41]: independent fair random bits with the bias bit on; every fourth row is
    realistic instead."""
    rows = rng.integers(0, 2, (n, N_INPUTS), dtype=np.uint8)
    rows[:, N_INPUTS - 1] = 1
    rows[::4] = realistic_inputs(rng, len(rows[::4]))
    return rows


def grown(seed: int, n_behaviours: int, n: int) -> genome.Genome:
    """``n`` pre-grown genomes (random behaviour order), batched on a leading axis."""
    keys = jax.random.split(jax.random.key(seed), n)
    init = jax.vmap(lambda k: genome.init_genome(k, CFG, n_behaviours, random_order=True))
    return init(keys)


def varied(seed: int, n_behaviours: int, n: int) -> genome.Genome:
    """``n`` offspring: crossover of two pre-grown parents, then mutation at 10× the rates."""
    k_a, k_b, k_x, k_m = (jax.random.split(k, n) for k in
                          jax.random.split(jax.random.key(seed), 4))
    init = jax.vmap(lambda k: genome.init_genome(k, CFG, n_behaviours, random_order=True))
    a, b = init(k_a), init(k_b)
    wild = TissueConfig(p_mutation=0.25, p_grow=0.5, p_shrink=0.5)
    child = jax.vmap(lambda k, x, y: variation.crossover(k, x, y, CFG))(k_x, a, b)
    return jax.vmap(lambda k, g: variation.mutate(k, g, wild))(k_m, child)


@jax.jit
def jax_control(genomes: genome.Genome, inputs: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Batched develop + control step."""
    return jax.vmap(lambda g, s: forward.control_step(develop.develop(g, CFG), s))(genomes, inputs)


def mismatches(genomes: genome.Genome, inputs: np.ndarray) -> tuple[list[str], dict]:
    """Run both implementations on every (genome i, inputs i); describe each disagreement and
    count how many cases exercised active neurons and triggered behaviours."""
    bits_jax, active_jax = (np.asarray(a) for a in jax_control(genomes, inputs))
    host = {k: np.asarray(v) for k, v in genomes.to_dict().items()}
    problems, stats = [], {"active": 0, "triggered": 0}
    for i in range(len(inputs)):
        g = {k: v[i] for k, v in host.items()}
        bits_ref, active_ref = ref.control_step(g, CFG, inputs[i])
        stats["active"] += bool(active_ref.any())
        stats["triggered"] += bool(bits_ref.any())
        if not np.array_equal(active_ref, active_jax[i]):
            diff = np.flatnonzero(active_ref != active_jax[i]).tolist()
            problems.append(f"case {i}: active sets differ at sites {diff}")
        if not np.array_equal(bits_ref, bits_jax[i]):
            diff = np.flatnonzero(bits_ref != bits_jax[i]).tolist()
            problems.append(f"case {i}: behaviour bits differ at {diff}")
    return problems, stats


@pytest.mark.parametrize("n_behaviours", [12, 20])
@pytest.mark.parametrize("source", [grown, varied])
def test_jax_tissue_matches_reference(source, n_behaviours):
    genomes = source(n_behaviours, n_behaviours, N_GENOMES)
    inputs = random_inputs(np.random.default_rng(n_behaviours), N_GENOMES)
    problems, stats = mismatches(genomes, inputs)
    assert not problems, f"{len(problems)} mismatches, first: {problems[:5]}"
    # The cases must exercise the interesting paths, not only silent tissues.
    assert stats["active"] > N_GENOMES // 4 and stats["triggered"] > N_GENOMES // 10, stats


def test_one_genome_under_many_inputs():
    one = grown(7, 12, 1)
    many = jax.tree_util.tree_map(lambda x: np.repeat(np.asarray(x), 500, axis=0), one)
    problems, _ = mismatches(many, random_inputs(np.random.default_rng(7), 500))
    assert not problems, problems[:5]
