"""Parity of the JAX tissue (develop + forward) with the NumPy reference: identical behaviour bits
and identical active-motor-neuron sets on random pre-grown, mutated and crossed-over genomes
under random and realistically structured input vectors, for K = 12 and K = 20; and the exact
arithmetic of SPEC §6.8: net inputs exactly on thresholds, any summation order, any matmul
precision."""

import dataclasses

import jax
import numpy as np
import pytest
from xla_compile import OPTIMISED

from antjax.config import N_INPUTS, TissueConfig
from antjax.reference import tissue as ref
from antjax.tissue import develop, forward, genome, variation
from antjax.tissue.init import init_genome

CFG = TissueConfig()
N_GENOMES = 1000
DYADIC = np.array([-1.0, -0.5, 0.0, 0.5, 1.0], dtype=np.float32)  # exact in any sum order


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


@pytest.fixture(scope="module")
def grown() -> genome.Genome:
    """N_GENOMES pre-grown K = 20 genomes (random behaviour order), batched on a leading axis."""
    keys = jax.random.split(jax.random.key(20), N_GENOMES)
    init = jax.vmap(lambda k: init_genome(k, CFG, 20, random_order=True))
    return jax.jit(init, compiler_options=OPTIMISED)(keys)  # run-bound: 9 s at XLA level 0


@pytest.fixture(scope="module")
def varied(grown) -> genome.Genome:
    """Offspring: cut-plane crossover of neighbouring grown genomes, then mutation at 10× the
    point rate and with likely division and deletion."""
    wild = TissueConfig(p_mutation=0.25, p_grow=0.5, p_shrink=0.5)

    def child(key, a, b):
        k_x, k_m = jax.random.split(key)
        return variation.mutate(k_m, variation.crossover(k_x, a, b, CFG), wild)

    partners = jax.tree_util.tree_map(lambda x: jax.numpy.roll(x, 1, axis=0), grown)
    keys = jax.random.split(jax.random.key(21), N_GENOMES)
    return jax.jit(jax.vmap(child))(keys, grown, partners)


@pytest.fixture(scope="module")
def edge(grown) -> genome.Genome:
    """Grown genomes with half their weights and thresholds replaced by values in
    {−1, −½, 0, ½, 1}, a fifth of them with θ2 = θ1, and most concentrations in {¼, ½, 1}:
    net inputs land exactly on thresholds and field sums tie exactly."""
    rng = np.random.default_rng(22)
    g = {k: np.array(v) for k, v in grown.to_dict().items()}
    for name in ("theta", "w", "u"):
        hit = rng.random(g[name].shape) < 0.5
        g[name] = np.where(hit, rng.choice(DYADIC, g[name].shape), g[name])
    same = rng.random(g["theta"].shape[:-1]) < 0.2
    g["theta"][same, 1] = g["theta"][same, 0]
    hit = rng.random(g["conc"].shape) < 0.7
    g["conc"] = np.where(hit, rng.choice(np.float32([0.25, 0.5, 1.0]), g["conc"].shape), g["conc"])
    return genome.Genome(**g)


@pytest.fixture(scope="module")
def ties(grown) -> genome.Genome:
    """Grown genomes where most neurons sit exactly on a threshold for every input: at 70 % of
    the sites u and w are one grid value v (so x = v·n / n = v, or 0 for an all-zero motor
    window, for every count n of on-states) and θ1, θ2 or both are v."""
    rng = np.random.default_rng(23)
    g = {k: np.array(v) for k, v in grown.to_dict().items()}
    shape = g["alive"].shape
    v = (rng.integers(-128, 129, shape) / 128).astype(np.float32)
    hit = rng.random(shape) < 0.7
    g["u"] = np.where(hit[..., None], v[..., None], g["u"])
    g["w"] = np.where(hit[..., None], v[..., None], g["w"])
    which = rng.integers(0, 3, shape)  # v is θ1 (0), θ2 (1) or both (2)
    for i in (0, 1):
        g["theta"][..., i] = np.where(hit & (which != 1 - i), v, g["theta"][..., i])
    return genome.Genome(**g)


def with_k(genomes: genome.Genome, n_behaviours: int) -> genome.Genome:
    """The K = 20 genomes as K = ``n_behaviours`` ones: output tags taken modulo K, identity
    behaviour order (saves compiling the genome generators once per K)."""
    if n_behaviours == genomes.n_behaviours:
        return genomes
    tag = np.asarray(genomes.tag)
    n = len(tag)
    return genomes.replace(tag=np.where(tag >= 0, tag % n_behaviours, -1),
                           order=np.tile(np.arange(n_behaviours, dtype=np.int32), (n, 1)))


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
@pytest.mark.parametrize("source", ["grown", "varied", "edge", "ties"])
def test_jax_tissue_matches_reference(source, n_behaviours, request):
    genomes = with_k(request.getfixturevalue(source), n_behaviours)
    inputs = random_inputs(np.random.default_rng(n_behaviours), N_GENOMES)
    problems, stats = mismatches(genomes, inputs)
    assert not problems, f"{len(problems)} mismatches, first: {problems[:5]}"
    # The cases must exercise the interesting paths, not only silent tissues.
    assert stats["active"] > N_GENOMES // 4 and stats["triggered"] > N_GENOMES // 10, stats


def test_one_genome_under_many_inputs(grown):
    """The grown genome with the most decision neurons, under N_GENOMES input vectors."""
    pick = int(np.argmax(np.asarray(genome.n_decision(grown))))
    many = jax.tree_util.tree_map(
        lambda x: np.repeat(np.asarray(x)[pick:pick + 1], N_GENOMES, axis=0), grown)
    problems, stats = mismatches(many, random_inputs(np.random.default_rng(7), N_GENOMES))
    assert not problems, problems[:5]
    assert stats["active"] > N_GENOMES // 2, stats


_develop_all = jax.jit(jax.vmap(lambda g: develop.develop(g, CFG)))
_trace_all = jax.jit(jax.vmap(forward.trace))

# Phenotype fields with a decision-slot axis, and where that axis is (after the batch axis).
SLOT_AXIS = {"dec_valid": 0, "dec_site": 0, "dec_u": 0, "dec_fn": 0, "dec_theta": 0,
             "dec_conc": 0, "dec_act": 1, "dec_inv": 0, "field": 1}


def permute_slots(ph: develop.Phenotype, perm: np.ndarray) -> develop.Phenotype:
    """The batched phenotypes ``ph`` with their decision slots in the order ``perm``."""
    return dataclasses.replace(ph, **{name: np.take(np.asarray(getattr(ph, name)), perm,
                                                    axis=1 + axis)
                                      for name, axis in SLOT_AXIS.items()})


@pytest.mark.parametrize("source", ["varied", "ties"])
def test_summation_order_does_not_matter(source, request):
    """SPEC §6.8: the sums are exact, so their order cannot change a bit. Sensor bits permuted
    together with the decision weights give the same decisions and concentrations (the motor
    layers read the sensor layer, so they are compared only below); decision slots permuted
    together with the field columns give the same concentrations, active sets, states, bits."""
    genomes = request.getfixturevalue(source)
    inputs = random_inputs(np.random.default_rng(5), N_GENOMES)
    ph = _develop_all(genomes)
    base = {k: np.asarray(v) for k, v in _trace_all(ph, inputs).items()}
    rng = np.random.default_rng(6)
    for bits in (np.arange(N_INPUTS)[::-1], rng.permutation(N_INPUTS)):
        shuffled = dataclasses.replace(ph, dec_u=np.asarray(ph.dec_u)[..., bits])
        t = _trace_all(shuffled, inputs[:, bits])
        for name in ("d", "c", "active"):
            np.testing.assert_array_equal(t[name], base[name], err_msg=name)
    d = ph.dec_valid.shape[-1]
    for slots in (np.arange(d)[::-1], rng.permutation(d)):
        t = _trace_all(permute_slots(ph, slots), inputs)
        np.testing.assert_array_equal(t["d"], base["d"][:, slots])
        for name in ("c", "active", "state", "bits"):
            np.testing.assert_array_equal(t[name], base[name], err_msg=name)
    assert base["active"].any(-1).mean() > 0.25 and base["bits"].any(-1).mean() > 0.1


@pytest.mark.parametrize("precision", ["bfloat16", "tensorfloat32"])
def test_matmul_precision_does_not_matter(precision, ties, varied):
    """SPEC §6.8: the tissue compiled under a lower default matmul precision (bfloat16 or TF32
    matmul inputs; CPUs may ignore it, accelerators do not) gives the same bits and active sets."""
    def step(genomes, inputs):
        ph = jax.vmap(lambda g: develop.develop(g, CFG))(genomes)
        return jax.vmap(forward.act_with_active)(ph, inputs[:, None])

    inputs = random_inputs(np.random.default_rng(8), N_GENOMES)
    for genomes in (ties, varied):
        want = jax.jit(step)(genomes, inputs)
        with jax.default_matmul_precision(precision):
            got = jax.jit(lambda g, x: step(g, x))(genomes, inputs)  # traced in the context
        for a, b in zip(got, want, strict=True):
            np.testing.assert_array_equal(a, b)
