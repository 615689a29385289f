"""The NEAT baseline: packed networks equal neat-python's on the quantised genes, the native
engine equals the JAX evaluator, runs log, resume, determinism."""

from __future__ import annotations

import gc
import json
import random

import jax
import neat
import numpy as np
import pytest

from antjax.config import WorldConfig
from antjax.controllers import neat as nj
from antjax.controllers.protocol import Breedable, Policy
from antjax.evolve import folder as run_folder
from antjax.evolve import neat as neat_runs
from antjax.evolve.checkpoint import CheckpointStore, Document
from antjax.evolve.evaluate import _episodes
from antjax.world.state import WorldParams

GROW = {"initial_connection": "partial_direct 0.3", "node_add_prob": 0.7,
        "conn_add_prob": 0.9, "conn_delete_prob": 0.2, "node_delete_prob": 0.1,
        "enabled_mutate_rate": 0.05}


def grown_genomes(k: int, n: int, rounds: int, seed: int, overrides=None):
    """``n`` random genomes of a fresh population, each mutated ``rounds`` times (add-node,
    add-connection, deletions, weight / bias / enabled mutations)."""
    config = nj.make_config(k, n, GROW | (overrides or {}))
    state = random.getstate()
    random.seed(seed)
    try:
        genomes = list(neat.Population(config).population.values())
        for _ in range(rounds):
            for g in genomes:
                g.mutate(config.genome_config)
    finally:
        random.setstate(state)
    return config, genomes


def quantize(genomes, q=0.125):
    """Weights and biases on a grid of ``q`` in [−4, 4]: every net input is then exact in
    float32 and float64, so the step outputs must agree bit for bit (ties z = 0 included)."""
    for g in genomes:
        for cg in g.connections.values():
            cg.weight = float(np.clip(np.round(cg.weight / q) * q, -4, 4))
        for ng in g.nodes.values():
            ng.bias = float(np.clip(np.round(ng.bias / q) * q, -4, 4))


def neat_outputs(genome, config, x):
    net = neat.nn.FeedForwardNetwork.create(genome, config)
    return np.array([[v >= 0.5 for v in net.activate(row.tolist())] for row in x])


def jax_outputs(k, packed, x):
    ctl = nj.NEATController(k)
    phen = jax.jit(jax.vmap(ctl.develop))(packed)
    return np.asarray(jax.jit(jax.vmap(ctl.act, in_axes=(0, None)))(phen, x))


def random_inputs(n, seed):
    return np.random.default_rng(seed).integers(0, 2, (n, 41)).astype(np.uint8)


@pytest.mark.parametrize("k", [12, 20])
def test_packed_act_equals_neat_python(k):
    config, genomes = grown_genomes(k, 24, rounds=25, seed=k)
    quantize(genomes)
    hidden = [len(g.nodes) - k for g in genomes]
    disabled = sum(not c.enabled for g in genomes for c in g.connections.values())
    packed = nj.pack(genomes, config)
    assert max(hidden) >= 5 and disabled > 0 and int(packed.depth.max()) >= 3
    x = random_inputs(150, k)
    ours = jax_outputs(k, packed, x)
    assert ours.shape == (len(genomes), len(x), k) and ours.dtype == bool
    for j, g in enumerate(genomes):
        np.testing.assert_array_equal(ours[j], neat_outputs(g, config, x),
                                      err_msg=f"genome {g.key}")
    assert 0.05 < ours.mean() < 0.95  # non-degenerate outputs


def test_unquantized_weights_agree():
    """Continuous weights: ours read them on the 2**-10 grid, neat-python in float64; outputs
    may only flip where a net input is within the rounding of the threshold (rarely)."""
    config, genomes = grown_genomes(12, 16, rounds=20, seed=5)
    x = random_inputs(120, 6)
    ours = jax_outputs(12, nj.pack(genomes, config), x)
    ref = np.stack([neat_outputs(g, config, x) for g in genomes])
    assert np.mean(ours != ref) <= 1e-3


def test_genes_are_read_on_the_grid_and_net_inputs_must_stay_exact():
    """Packing rounds weights and biases to multiples of 2**-10 (ties to even), refuses a
    response other than 1 and a node whose |bias| + Σ |w| could make a float32 net input
    inexact (the message names the node, the sum and the limit)."""
    config, genomes = grown_genomes(12, 4, rounds=10, seed=13)
    g = genomes[0]
    (a, cg), *_ = sorted(g.connections.items())
    cg.weight, cg.enabled = 0.3 + 2 ** -12, True  # 307.25 quanta: rounds down to 307
    g.nodes[0].bias = 2.5 * 2 ** -10  # a tie: rounds to even (2 quanta)
    packed = nj.pack(genomes, config)
    c = next(i for i in range(packed.conn_mask.shape[1]) if bool(packed.conn_mask[0, i])
             and int(packed.conn_src[0, i]) == -a[0] - 1 and int(packed.conn_dst[0, i]) == a[1])
    assert float(packed.conn_weight[0, c]) == 307 * nj.QUANTUM
    assert float(packed.node_bias[0, 0]) == 2 * nj.QUANTUM
    for field in (packed.conn_weight, packed.node_bias):
        q = np.asarray(field) / nj.QUANTUM
        np.testing.assert_array_equal(q, np.round(q))
    g.nodes[0].response = 2.0
    with pytest.raises(ValueError, match="response 2.0 is not supported"):
        nj.pack(genomes, config)
    g.nodes[0].response = 1.0
    for key in [k for k in g.connections if k[1] == 0 and g.connections[k].enabled]:
        g.connections[key].weight = 29.0
    g.nodes[0].bias = nj.EXACT_LIMIT  # beyond neat's clamp, as a user's config could allow
    with pytest.raises(ValueError, match=r"node slot 0 has \|bias\| \+ Σ \|weight\| = .* "
                                         r"below 16384"):
        nj.pack(genomes, config)


def test_native_control_step_equals_the_jax_evaluator():
    """The native engine's NEAT step (integer sums in layer order) against the JAX evaluator
    on grown networks whose genes sit on a coarse grid, so that many net inputs are exactly 0
    (the step's tie: fires)."""
    from antjax.engine import native

    config, genomes = grown_genomes(12, 16, rounds=25, seed=21)
    quantize(genomes, q=0.5)
    packed = nj.pack(genomes, config)
    assert int(packed.depth.max()) >= 3
    rng = np.random.default_rng(22)
    x = rng.integers(0, 2, (len(genomes), 96, 41)).astype(bool)
    x[..., 40] = True  # the bias bit is always on (SPEC §1.4)
    masks = np.bitwise_or.reduce(x.astype(np.uint64) << np.arange(41, dtype=np.uint64), -1)
    ctl = nj.NEATController(12)
    phen = jax.jit(jax.vmap(ctl.develop))(packed)
    want = np.asarray(jax.jit(jax.vmap(ctl.act))(phen, x))
    got = native.control_bits_host(ctl, phen, masks)
    bits = (got[..., None] >> np.arange(12, dtype=np.uint32)) & 1 == 1
    np.testing.assert_array_equal(bits, want)
    z = np.asarray(jax.vmap(lambda p, xs: xs.astype(np.float32) @ p.w_in + p.bias)(phen, x))
    assert (z == 0).mean() > 0.02 and 0.05 < want.mean() < 0.95  # ties happen; not degenerate


def test_neat_episodes_are_the_same_on_both_engines():
    """Whole episodes of grown networks (hidden layers, disabled connections): the native
    engine's per-episode metrics equal the JAX engine's."""
    config, genomes = grown_genomes(12, 8, rounds=20, seed=31)
    packed, ctl = nj.pack(genomes, config), nj.NEATController(12)
    params = WorldParams.from_config(WorldConfig(timesteps=40, n_resources=40))
    keys = jax.random.split(jax.random.key(4), 6)
    out = {e: jax.jit(lambda g, k, e=e: _episodes(ctl, params, g, k, e))(packed, keys)
           for e in ("jax", "native")}
    for name in out["jax"]:
        np.testing.assert_array_equal(np.asarray(out["native"][name]),
                                      np.asarray(out["jax"][name]), err_msg=name)
    assert np.asarray(out["jax"]["attempted"]).mean() > 5  # the networks act


def test_act_leading_axes_and_describe():
    config, genomes = grown_genomes(12, 4, rounds=10, seed=9)
    packed = nj.pack(genomes, config)
    ctl = nj.NEATController(12)
    one = jax.tree_util.tree_map(lambda a: a[0], packed)
    x = random_inputs(24, 10)
    flat = np.asarray(ctl.act(ctl.develop(one), x))
    shaped = np.asarray(ctl.act(ctl.develop(one), x.reshape(2, 3, 4, 41)))
    np.testing.assert_array_equal(shaped.reshape(24, 12), flat)
    d = jax.vmap(ctl.describe)(packed)
    for j, g in enumerate(genomes):
        nodes, enabled = g.size()
        assert int(d["neurons"][j]) == nodes and int(d["connections"][j]) == enabled
        assert int(d["decision"][j]) == 0
    np.testing.assert_array_equal(ctl.behaviour_order(one), np.arange(12))
    assert int(packed.genome_key[0]) == genomes[0].key


def test_pack_capacity_errors_and_policy():
    config, genomes = grown_genomes(12, 6, rounds=10, seed=11)
    nodes = max(len(g.nodes) for g in genomes)
    conns = max(len(g.connections) for g in genomes)
    with pytest.raises(ValueError, match="max_nodes"):
        nj.pack(genomes, config, max_nodes=nodes - 1, max_conns=conns)
    with pytest.raises(ValueError, match="max_conns"):
        nj.pack(genomes, config, max_nodes=nodes, max_conns=conns - 1)
    exact = nj.pack(genomes, config, max_nodes=nodes, max_conns=conns)
    assert exact.node_mask.shape == (6, nodes) and exact.conn_mask.shape == (6, conns)
    auto = nj.pack(genomes, config)
    m, c = auto.node_mask.shape[1], auto.conn_mask.shape[1]
    assert m % nj.NODE_ROUND == 0 and c % nj.CONN_ROUND == 0 and m >= nodes and c >= conns
    x = random_inputs(40, 12)
    np.testing.assert_array_equal(jax_outputs(12, exact, x), jax_outputs(12, auto, x))


def test_unsupported_settings_and_gp_operators():
    with pytest.raises(ValueError, match="not supported"):
        nj.make_config(12, 10, {"activation_options": "step tanh"})
    with pytest.raises(ValueError, match="'sigmoid' is not supported"):
        nj.make_config(12, 10, {"activation_default": "sigmoid", "activation_options": "sigmoid"})
    with pytest.raises(ValueError, match="unknown NEAT setting"):
        nj.make_config(12, 10, {"no_such_setting": 1})
    ctl = nj.NEATController(12)
    assert isinstance(ctl, Policy) and not isinstance(ctl, Breedable)
    assert not any(hasattr(ctl, op) for op in ("init", "mutate", "crossover"))


TINY = WorldParams.from_config(WorldConfig(timesteps=60))


def metrics(folder):
    lines = (folder / run_folder.METRICS_FILE).read_text().splitlines()
    return [{k: v for k, v in json.loads(line).items() if k != "seconds"} for line in lines]


def test_neat_evolve_logs_resumes_and_is_deterministic(tmp_path):
    outer = random.getstate()
    kw = dict(seed=3, pop_size=20, n_scenarios=3, checkpoint_every=2)
    run = neat_runs.neat_evolve(TINY, tmp_path / "a", generations=4, **kw)
    assert random.getstate() == outer  # the caller's random state is untouched
    a = metrics(tmp_path / "a")
    assert [m["generation"] for m in a] == [0, 1, 2, 3, 4]
    for key in ("best_fitness", "mean_fitness", "median_fitness", "best_neurons",
                "mean_neurons", "best_ever_fitness", "best_decision", "species"):
        assert all(key in m for m in a)
    assert all(m["best_neurons"] >= 12 for m in a)
    assert run.generation == 5 and run.best_fitness == max(m["best_fitness"] for m in a)
    assert CheckpointStore(tmp_path / "a" / run_folder.CHECKPOINTS).steps() == [0, 2, 4]
    # same seed: same metrics; interrupted after generation 1 and resumed: same metrics
    neat_runs.neat_evolve(TINY, tmp_path / "b", generations=1, **kw)
    assert len(metrics(tmp_path / "b")) == 2
    with open(tmp_path / "b" / run_folder.METRICS_FILE, "a") as fh:  # a line past the checkpoint
        fh.write(json.dumps({"generation": 2, "best_fitness": -1.0}) + "\n")
    neat_runs.neat_evolve(TINY, tmp_path / "b", generations=4, **kw)
    assert metrics(tmp_path / "b") == a
    with pytest.raises(ValueError, match="resuming with other settings"):
        neat_runs.neat_evolve(TINY, tmp_path / "b", generations=5, **(kw | {"seed": 4}))
    document = CheckpointStore(tmp_path / "b" / run_folder.CHECKPOINTS).restore_latest(
        Document)[1]
    assert document["best_fitness"] == run.best_fitness


@pytest.mark.parametrize("on_before", [True, False])
def test_neat_python_breeds_with_the_collector_off_and_the_callers_setting_comes_back(
        tmp_path, monkeypatch, on_before):
    """neat-python's reproduction runs with Python's collector off in every generation's
    ``tell``, and the collector is as the caller had it afterwards, on or off."""
    seen, reproduce = [], neat.DefaultReproduction.reproduce
    monkeypatch.setattr(neat.DefaultReproduction, "reproduce",
                        lambda *a: seen.append(gc.isenabled()) or reproduce(*a))
    (gc.enable if on_before else gc.disable)()
    try:
        neat_runs.neat_evolve(TINY, tmp_path, generations=2, seed=0, pop_size=8, n_scenarios=1)
        assert gc.isenabled() is on_before
    finally:
        gc.enable()
    assert seen == [False, False, False]  # generations 0, 1, 2 bred


def test_neat_improves_fitness(tmp_path):
    """NEAT on a tiny world with a fixed seed: golden (best, mean) fitness of the first and
    last generation, P 32, 6 scenarios, 150 steps, seed 0, 12 generations (measured 2026-12,
    CPU, again after issue 14's fixed-order evaluation means and after genes were read on the
    2**-10 grid — the same on both engines; they change with neat-python's RNG use, the
    scenario streams or the means: rerun and paste)."""
    params = WorldParams.from_config(WorldConfig(timesteps=150))
    neat_runs.neat_evolve(params, tmp_path, 12, seed=0, pop_size=32, n_scenarios=6)
    rows = [json.loads(line) for line in (tmp_path / "metrics.jsonl").read_text().splitlines()]
    got = [(r["best_fitness"], r["mean_fitness"]) for r in (rows[0], rows[-1])]
    want = [(0.005555556155741215, 0.00017361112986691296),
            (0.3222222626209259, 0.04270833730697632)]
    assert got == [pytest.approx(w, abs=1e-7) for w in want], got


def _genes(genome) -> tuple:
    """A genome's connection and node genes, in order, with every attribute."""
    conns = [(k, c.weight, c.enabled, c.innovation) for k, c in genome.connections.items()]
    nodes = [(k, n.bias, n.response, n.activation, n.aggregation)
             for k, n in genome.nodes.items()]
    return conns, nodes


def test_crossover_without_the_cycle_check_is_neat_pythons_crossover():
    """``nj.DefaultGenome`` skips neat-python's per-gene cycle check in crossover: on grown
    parents (hidden nodes, deleted and disabled genes) every child, and the random state after
    it, equals neat-python's own crossover of the same parents with the same seed."""
    config, parents = grown_genomes(12, 24, 6, seed=3)
    gc = config.genome_config
    hidden = 0
    for i, (a, b) in enumerate(zip(parents, parents[1:] + parents[:1], strict=True)):
        a.fitness, b.fitness = float(i % 3), float(i % 2)
        children = []
        for kind in (neat.DefaultGenome, nj.DefaultGenome):
            random.seed(i)
            child = kind(i)
            child.configure_crossover(a, b, gc)
            children.append((_genes(child), random.random()))
        assert children[0] == children[1]
        assert len(children[0][0][0]) > 20  # the parents' full initial connections, and more
        hidden += any(k >= 12 for k, *_ in children[0][0][1])  # nodes 0..11 are the outputs
    assert hidden > len(parents) // 2
    assert type(neat.Population(config).population[1]) is nj.DefaultGenome


@pytest.mark.parametrize("overrides", [
    {},  # the defaults: weights move at 0.8, are replaced at 0.1; enabled flips at 0.01
    {"weight_mutate_rate": 0.3, "weight_replace_rate": 0.6, "weight_max_value": 0.4,
     "weight_min_value": -0.2, "enabled_mutate_rate": 0.4,
     "DefaultGenome.enabled_rate_to_true_add": 0.3,
     "DefaultGenome.enabled_rate_to_false_add": 0.1},  # replacements, clamps, rate adds
    {"weight_mutate_rate": 0.0, "weight_replace_rate": 0.0, "enabled_mutate_rate": 0.0}])
def test_connection_genes_copy_cross_and_mutate_as_neat_pythons_do(overrides):
    """``nj.ConnectionGene`` against neat-python's ``DefaultConnectionGene`` on the same
    grown genes (enabled and disabled) from the same random state: every copy, child and
    mutated gene is the same, and so is the random state after them."""
    config, genomes = grown_genomes(12, 6, 4, seed=5, overrides=overrides)
    genes = [g for genome in genomes for g in genome.connections.values()]
    assert {g.enabled for g in genes} == {True, False}

    def as_neat(gene):
        twin = neat.genes.DefaultConnectionGene(gene.key, innovation=gene.innovation)
        twin.weight, twin.enabled = gene.weight, gene.enabled
        return twin

    for i, (a, other) in enumerate(zip(genes, genes[::-1], strict=True)):
        b = a.copy()  # a homologous partner (a's key and innovation) with other's values
        b.weight, b.enabled = other.weight, other.enabled
        results = []
        for x, y in ((as_neat(a), as_neat(b)), (a.copy(), b.copy())):
            random.seed(i)
            child, copied = x.crossover(y), x.copy()
            x.mutate(config.genome_config)
            results.append(([(g.key, g.innovation, g.weight, g.enabled)
                             for g in (child, copied, x)], random.random()))
        assert results[0] == results[1]
    assert type(genes[0].copy()) is type(genes[0].crossover(genes[0])) is nj.ConnectionGene
