"""The NEAT baseline of SPEC §4 (paper §5.1): neat-python's bookkeeping, our JAX evaluator.

Why neat-python: it is the maintained reference implementation of NEAT in Python (2.x, on
PyPI as ``neat-python``), and it does the real NEAT bookkeeping — global innovation numbers
with same-generation deduplication, speciation by compatibility distance with explicit
fitness sharing and stagnation, add-node / add-connection (and delete) mutations, crossover
aligned by innovation number. Rewriting that as fixed-shape JAX would be a different
algorithm; NEAT's variation is cheap and sequential, the episodes are the expensive part. So
neat-python breeds, and every generation the whole population is *packed* into padded
fixed-shape arrays and scored by :func:`antjax.evolve.evaluate.evaluate` (one jitted call,
the same common training scenarios as the GA).

Network semantics [decision]:

- neat-python genome with 41 inputs (SPEC §1.4, bias bit included; input ``i`` is neat's key
  ``-i-1``) and K outputs (neat keys ``0..K-1``, one per behaviour), ``feed_forward = True``.
- Activation: every node uses the custom activation ``step(z) = 1 if z >= 0 else 0``
  (registered as ``"step"``, the only one allowed), aggregation ``sum`` only, response fixed
  at 1.0. A node outputs ``step(bias + Σ w·x)``: a threshold unit with threshold ``−bias``,
  like the FC / PC units (SPEC §4 "behaviour k triggered iff its unit outputs 1"). Behaviour
  k is triggered iff output node k outputs 1.
- Exact arithmetic (like FC / PC's, SPEC §6.8 leaves NEAT to us): the evaluator reads
  weights and biases at a resolution of 2**-10 (``QUANTUM``, rounded to nearest, ties to
  even) — neat-python keeps its float64 genes and breeds on them. :func:`pack` checks that
  every node's ``|bias| + Σ |w|`` over its enabled incoming connections is below
  ``2**(24 − QUANTUM_BITS)`` (16,384; with neat's ±30 clamp that takes over 500 inputs to one
  node), so every partial sum of a net input is exact in float32 in any order: the JAX
  evaluator on any device (its matmuls at HIGHEST precision: a gene can have 15 significant
  bits, more than TF32 or bfloat16 keep) and the native engine's integer step
  (``antjax.engine.kernels.neat_bits``) compute the same bits.
- Initial connectivity: ``full_direct`` with no hidden nodes — every input feeds every output
  (41·K connections, K neurons), NEAT's classic minimal start; hidden nodes arise only from
  add-node mutations. (``partial_direct 0.5`` etc. can be passed to :func:`make_config`.)
- Other hyperparameters: neat-python's documented example values (weights / biases N(0, 1)
  clamped to ±30, mutate power 0.5, conn add / delete 0.5, node add / delete 0.2,
  compatibility threshold 3.0, elitism 2, survival threshold 0.2, max stagnation 20);
  :func:`make_config` takes overrides.

Packing (:func:`pack`): a genome becomes, per individual, ``max_nodes`` node slots (outputs
at slots ``0..K-1``, hidden nodes after them in ascending neat key order) with a quantised
bias and a *layer* index, and ``max_conns`` connection slots (``src`` in ``0..40`` for
inputs, ``41 + slot`` for nodes; ``dst`` a node slot; quantised weight; enabled; mask).
Layer of a node = 0 if none of its enabled incoming connections comes from another node,
else 1 + the largest layer among those sources (longest path over enabled
connections); ``depth`` = number of layers. ``develop`` scatters the connections into dense
matrices ``w_in[41, M]`` and ``w_hid[M, M]``; ``act`` computes the input contribution once
and then, for ``d = 0..depth−1``, updates the nodes of layer ``d`` from a masked dense matmul
(a ``fori_loop`` with a traced trip count, so the depth never triggers a recompile). Nodes
that neat-python prunes as not required for the outputs are evaluated too; they cannot
influence the outputs, so the outputs equal neat-python's ``FeedForwardNetwork`` on the
quantised genes.

Capacity policy: :func:`pack` raises a ``ValueError`` when a genome exceeds the given
``max_nodes`` / ``max_conns``; with ``None`` it uses the population maximum rounded up to a
multiple of ``NODE_ROUND`` / ``CONN_ROUND``. A NEAT run keeps a capacity that only grows
(rounded the same way, :func:`capacity_for`), so it recompiles the evaluator only a few times.

This module is the controller only (neat-python config, packing, the jittable ``act``). NEAT
runs breed with neat-python through :class:`antjax.evolve.neat.NEAT` (ask: pack the
population; tell: neat-python's reproduction) in the same loop as the GA, not through
:class:`antjax.evolve.ga.GA`: ``NEATController`` is a ``Policy``, not ``Breedable``
(``antjax.controllers.protocol``). Its checkpoints are JSON documents
(``antjax/evolve/neat_data.py``).
"""

from __future__ import annotations

import os
import random
import tempfile
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import neat
import numpy as np

from antjax.config import N_INPUTS
from antjax.controllers import packing
from antjax.controllers.packing import Packed, scaled
from antjax.controllers.protocol import Policy

ACTIVATIONS = ("step",)  # the activations the evaluator implements
QUANTUM_BITS = 10
# The native engine's view (``NEATController.native_pack``): the header's positions of the
# fields w_in [41, M], w_hid [M, M] (source slot → node slot), bias [M], order [M] (node slots
# in evaluation order), n_nodes, and of the sizes M (node slots) and K (outputs: slots 0..K−1).
NEAT_W_IN, NEAT_W_HID, NEAT_BIAS, NEAT_ORDER, NEAT_N_NODES, NEAT_M, NEAT_K = range(7)
QUANTUM = 2.0 ** -QUANTUM_BITS  # resolution at which weights and biases are read
EXACT_LIMIT = 2.0 ** (24 - QUANTUM_BITS)  # bound on Σ |terms| of one exact float32 net input
AGGREGATIONS = ("sum",)
NODE_ROUND, CONN_ROUND = 16, 128  # capacity rounding of pack(…, None, None) / capacity_for
_HIGHEST = jax.lax.Precision.HIGHEST


def step_activation(z):
    """neat-python activation ``step``: 1.0 iff ``z >= 0``."""
    return 1.0 if z >= 0.0 else 0.0


# ---------------------------------------------------------------------------------- config

DEFAULTS: dict[str, Any] = {
    "NEAT": {"fitness_criterion": "max", "fitness_threshold": 1e9,
             "no_fitness_termination": True, "reset_on_extinction": True},
    "DefaultGenome": {
        "num_hidden": 0, "feed_forward": True, "initial_connection": "full_direct",
        "activation_default": "step", "activation_mutate_rate": 0.0,
        "activation_options": "step",
        "aggregation_default": "sum", "aggregation_mutate_rate": 0.0,
        "aggregation_options": "sum",
        "bias_init_mean": 0.0, "bias_init_stdev": 1.0, "bias_max_value": 30.0,
        "bias_min_value": -30.0, "bias_mutate_power": 0.5, "bias_mutate_rate": 0.7,
        "bias_replace_rate": 0.1,
        "response_init_mean": 1.0, "response_init_stdev": 0.0, "response_max_value": 30.0,
        "response_min_value": -30.0, "response_mutate_power": 0.0,
        "response_mutate_rate": 0.0, "response_replace_rate": 0.0,
        "weight_init_mean": 0.0, "weight_init_stdev": 1.0, "weight_max_value": 30.0,
        "weight_min_value": -30.0, "weight_mutate_power": 0.5, "weight_mutate_rate": 0.8,
        "weight_replace_rate": 0.1,
        "enabled_default": True, "enabled_mutate_rate": 0.01,
        "compatibility_disjoint_coefficient": 1.0, "compatibility_weight_coefficient": 0.5,
        "conn_add_prob": 0.5, "conn_delete_prob": 0.5,
        "node_add_prob": 0.2, "node_delete_prob": 0.2,
    },
    "DefaultSpeciesSet": {"compatibility_threshold": 3.0},
    "DefaultStagnation": {"species_fitness_func": "max", "max_stagnation": 20,
                          "species_elitism": 2},
    "DefaultReproduction": {"elitism": 2, "survival_threshold": 0.2, "min_species_size": 2},
}


def config_text(n_behaviours: int, pop_size: int, overrides: dict | None = None) -> str:
    """The neat-python config file text (INI) for K = ``n_behaviours`` outputs.

    ``overrides``: ``{"section.key": value}`` or ``{"key": value}`` (the key's section is
    looked up in :data:`DEFAULTS`)."""
    sections = {s: dict(v) for s, v in DEFAULTS.items()}
    sections["NEAT"]["pop_size"] = pop_size
    sections["DefaultGenome"] |= {"num_inputs": N_INPUTS, "num_outputs": n_behaviours}
    for name, value in (overrides or {}).items():
        if "." in name:
            section, key = name.split(".", 1)
        else:
            owners = [s for s, v in sections.items() if name in v]
            if len(owners) != 1:
                raise ValueError(f"unknown NEAT setting {name!r}: give it as 'Section.{name}' "
                                 f"(sections: {', '.join(sections)})")
            section, key = owners[0], name
        if section not in sections:
            raise ValueError(f"unknown NEAT config section {section!r}")
        sections[section][key] = value
    lines = []
    for section, values in sections.items():
        lines.append(f"[{section}]")
        lines += [f"{k} = {v}" for k, v in values.items()]
        lines.append("")
    return "\n".join(lines)


class _CrossoverConfig:
    """A genome config read through, except ``feed_forward`` (``DefaultGenome``'s crossover)."""

    feed_forward = False

    def __init__(self, config):
        self._config = config

    def __getattr__(self, name):
        return getattr(self._config, name)


class ConnectionGene(neat.genes.DefaultConnectionGene):
    """neat-python's connection gene with ``copy``, ``crossover`` and ``mutate`` written out
    for its two attributes, ``weight`` then ``enabled``. neat-python's own loop over attribute
    objects, looking each rate up by name, for each of a genome's ~500 connection genes, was
    most of a NEAT generation's ``tell``. These make the same draws of the global ``random``
    in the same order with the same arithmetic, so they give the same genes and leave the same
    random state (tests/test_neat.py); a weight's rare replacement is neat-python's own
    ``init_value``."""

    def _like(self) -> ConnectionGene:
        """A new gene with this one's key and innovation (its attributes still unset)."""
        new = object.__new__(ConnectionGene)
        new.key, new.innovation = self.key, self.innovation
        return new

    def copy(self) -> ConnectionGene:
        new = self._like()
        new.weight, new.enabled = self.weight, self.enabled
        return new

    def crossover(self, gene2) -> ConnectionGene:
        new = self._like()
        new.weight = self.weight if random.random() > 0.5 else gene2.weight
        new.enabled = self.enabled if random.random() > 0.5 else gene2.enabled
        if (not self.enabled or not gene2.enabled) and random.random() < 0.75:
            new.enabled = False  # the NEAT paper's 75 % rule, as neat-python draws it
        return new

    def mutate(self, config) -> None:
        rate, r = config.weight_mutate_rate, random.random()
        if r < rate:
            moved = self.weight + random.gauss(0.0, config.weight_mutate_power)
            self.weight = max(min(moved, config.weight_max_value), config.weight_min_value)
        elif r < config.weight_replace_rate + rate:
            self.weight = self._gene_attributes[0].init_value(config)
        rate = config.enabled_mutate_rate + (config.enabled_rate_to_false_add if self.enabled
                                             else config.enabled_rate_to_true_add)
        if rate > 0 and random.random() < rate:
            self.enabled = random.random() < 0.5


class DefaultGenome(neat.DefaultGenome):
    """neat-python's genome, with its crossover's per-gene cycle check skipped and its
    connections made of :class:`ConnectionGene` (the name is neat-python's: its config file's
    section is named after the genome class).

    neat-python 2's ``configure_crossover`` asks, for every connection gene a child inherits,
    whether it closes a cycle among the child's connections so far: a Python scan of them per
    gene, O(E²) per child (with ~500 connections most of a NEAT generation's ``tell``: 434 k
    calls, 15.9 s of 28.3 s over 9 generations of ``quick.toml``'s P = 100). It never fires: a
    child inherits only keys of its fitter parent, whose connections are acyclic (neat-python
    checks each added connection). The same crossover with the check off draws the same
    random numbers and builds the same child (tests/test_neat.py)."""

    @classmethod
    def parse_config(cls, param_dict):
        param_dict["node_gene_type"] = neat.genes.DefaultNodeGene
        param_dict["connection_gene_type"] = ConnectionGene
        return neat.genome.DefaultGenomeConfig(param_dict, cls.__name__)

    def configure_crossover(self, genome1, genome2, config):
        super().configure_crossover(genome1, genome2, _CrossoverConfig(config))


def make_config(n_behaviours: int, pop_size: int = 150,
                overrides: dict | None = None) -> neat.Config:
    """A ``neat.Config`` for our 41-input, K-output feed-forward step networks."""
    text = config_text(n_behaviours, pop_size, overrides)
    fd, path = tempfile.mkstemp(suffix=".ini", prefix="antjax-neat-")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        config = neat.Config(DefaultGenome, neat.DefaultReproduction,
                             neat.DefaultSpeciesSet, neat.DefaultStagnation, path)
    finally:
        os.unlink(path)
    config.genome_config.add_activation("step", step_activation)
    gc = config.genome_config
    for name in gc.activation_options:
        if name not in ACTIVATIONS:
            raise ValueError(f"NEAT activation {name!r} is not supported by the JAX evaluator "
                             f"(supported: {', '.join(ACTIVATIONS)})")
    for name in gc.aggregation_options:
        if name not in AGGREGATIONS:
            raise ValueError(f"NEAT aggregation {name!r} is not supported (only 'sum')")
    if not gc.feed_forward:
        raise ValueError("NEAT networks must be feed-forward (feed_forward = True)")
    return config


# ------------------------------------------------------------------------------- packing

@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class PackedPopulation:
    """Padded fixed-shape NEAT networks; every field has a leading axis P (or none, for one
    individual). M = ``max_nodes`` node slots (outputs first), C = ``max_conns``."""

    node_mask: jax.Array  # bool[P, M] slot holds a node (outputs, then hidden nodes)
    node_bias: jax.Array  # float32[P, M] multiples of QUANTUM
    node_layer: jax.Array  # int32[P, M] evaluation layer, −1 for empty slots
    conn_src: jax.Array  # int32[P, C] 0..40 input bit, 41 + s node slot s
    conn_dst: jax.Array  # int32[P, C] node slot
    conn_weight: jax.Array  # float32[P, C] multiples of QUANTUM
    conn_enabled: jax.Array  # bool[P, C] expressed (mask and gene enabled)
    conn_mask: jax.Array  # bool[P, C] slot holds a connection gene (enabled or not)
    depth: jax.Array  # int32[P] number of layers
    genome_key: jax.Array  # int32[P] neat-python genome id (−1 for padding individuals)


def round_up(n: int, multiple: int) -> int:
    """``n`` rounded up to a multiple of ``multiple`` (at least ``multiple``)."""
    return max(multiple, -(-n // multiple) * multiple)


def genome_size(genome) -> tuple[int, int]:
    """(nodes, connection genes) of a genome: what ``max_nodes`` / ``max_conns`` must hold."""
    return len(genome.nodes), len(genome.connections)


def capacity_for(genomes, max_nodes: int = 0, max_conns: int = 0) -> tuple[int, int]:
    """The smallest rounded capacity holding ``genomes`` and at least the given one."""
    nodes = max([genome_size(g)[0] for g in genomes] + [1])
    conns = max([genome_size(g)[1] for g in genomes] + [1])
    return (max(max_nodes, round_up(nodes, NODE_ROUND)),
            max(max_conns, round_up(conns, CONN_ROUND)))


def _layers(n_outputs: int, hidden: list[int], edges: list[tuple[int, int]]) -> dict:
    """Layer of every node key (longest path over node→node edges); ValueError on a cycle."""
    nodes = list(range(n_outputs)) + hidden
    preds: dict[int, list[int]] = {k: [] for k in nodes}
    succs: dict[int, list[int]] = {k: [] for k in nodes}
    for a, b in edges:
        preds[b].append(a)
        succs[a].append(b)
    indeg = {k: len(preds[k]) for k in nodes}
    ready = [k for k in nodes if indeg[k] == 0]
    layer = dict.fromkeys(ready, 0)
    done = 0
    while ready:
        k = ready.pop()
        done += 1
        for b in succs[k]:
            layer[b] = max(layer.get(b, 0), layer[k] + 1)
            indeg[b] -= 1
            if indeg[b] == 0:
                ready.append(b)
    if done != len(nodes):
        raise ValueError("NEAT genome has a cycle among its enabled connections; only "
                         "feed-forward networks can be packed")
    return layer


def quantise(x) -> np.ndarray:
    """float64 ``x`` (an array or a sequence of floats) rounded to the nearest multiples of
    ``QUANTUM`` (ties to even), in one NumPy call for all of a genome's genes."""
    return np.round(np.asarray(x, np.float64) / QUANTUM) * QUANTUM


def _check_exact(key: int, packed: dict) -> None:
    """ValueError unless every node's net input is exact in float32 in any order
    (``|bias| + Σ |w| < EXACT_LIMIT`` over its enabled incoming connections)."""
    on = packed["conn_enabled"]
    total = np.abs(packed["node_bias"]).astype(np.float64)
    np.add.at(total, packed["conn_dst"][on], np.abs(packed["conn_weight"][on]))
    worst = int(np.argmax(total))
    if total[worst] >= EXACT_LIMIT:
        raise ValueError(
            f"NEAT genome {key}: node slot {worst} has |bias| + Σ |weight| = "
            f"{total[worst]:.1f}, which must stay below {EXACT_LIMIT:.0f} for exact net inputs "
            "(lower weight_max_value / bias_max_value, or fewer connections per node)")


def _pack_one(genome, genome_config, max_nodes: int, max_conns: int) -> dict:
    n_out = genome_config.num_outputs
    n_in = genome_config.num_inputs
    if n_in != N_INPUTS:
        raise ValueError(f"NEAT config has num_inputs = {n_in}, expected {N_INPUTS}")
    n_nodes, n_conns = genome_size(genome)
    if n_nodes > max_nodes or n_conns > max_conns:
        raise ValueError(
            f"NEAT genome {genome.key} does not fit the packing capacity: {n_nodes} nodes "
            f"(max_nodes = {max_nodes}), {n_conns} connection genes (max_conns = {max_conns}); "
            "pack with larger max_nodes / max_conns, or None to size from the population")
    missing = [k for k in range(n_out) if k not in genome.nodes]
    if missing:
        raise ValueError(f"NEAT genome {genome.key} lacks output nodes {missing}")
    hidden = sorted(k for k in genome.nodes if k >= n_out)
    slot = {k: k for k in range(n_out)} | {k: n_out + i for i, k in enumerate(hidden)}

    def src_index(k):
        if k < 0:
            if -k > n_in:
                raise ValueError(f"NEAT genome {genome.key}: unknown input key {k}")
            return -k - 1
        if k not in slot:
            raise ValueError(f"NEAT genome {genome.key}: connection from missing node {k}")
        return n_in + slot[k]

    out = {
        "node_mask": np.zeros(max_nodes, bool),
        "node_bias": np.zeros(max_nodes, np.float32),
        "node_layer": np.full(max_nodes, -1, np.int32),
        "conn_src": np.zeros(max_conns, np.int32),
        "conn_dst": np.zeros(max_conns, np.int32),
        "conn_weight": np.zeros(max_conns, np.float32),
        "conn_enabled": np.zeros(max_conns, bool),
        "conn_mask": np.zeros(max_conns, bool),
    }
    for key, node in genome.nodes.items():
        if node.activation not in ACTIVATIONS:
            raise ValueError(f"NEAT genome {genome.key}, node {key}: activation "
                             f"{node.activation!r} is not supported ({', '.join(ACTIVATIONS)})")
        if node.aggregation not in AGGREGATIONS:
            raise ValueError(f"NEAT genome {genome.key}, node {key}: aggregation "
                             f"{node.aggregation!r} is not supported (only 'sum')")
        if node.response != 1.0:
            raise ValueError(f"NEAT genome {genome.key}, node {key}: response "
                             f"{node.response} is not supported (only 1.0: keep "
                             "response_init_stdev and response_mutate_rate at 0)")
    nodes = [slot[key] for key in genome.nodes]
    out["node_mask"][nodes] = True
    out["node_bias"][nodes] = quantise([node.bias for node in genome.nodes.values()])
    conns = sorted(genome.connections.items())
    src, dst = [], []
    for (a, b), _ in conns:
        if b not in slot:
            raise ValueError(f"NEAT genome {genome.key}: connection into missing node {b}")
        src.append(src_index(a))
        dst.append(slot[b])
    n = len(conns)  # whole columns at once: per-gene NumPy scalar writes were the cost
    out["conn_src"][:n], out["conn_dst"][:n] = src, dst
    out["conn_weight"][:n] = quantise([cg.weight for _, cg in conns])
    out["conn_enabled"][:n] = [bool(cg.enabled) for _, cg in conns]
    out["conn_mask"][:n] = True
    edges = [(a, b) for (a, b), cg in conns if cg.enabled and a >= 0]
    _check_exact(genome.key, out)
    layer = _layers(n_out, hidden, edges)
    for key, v in layer.items():
        out["node_layer"][slot[key]] = v
    out["depth"] = np.int32(max(layer.values()) + 1)
    out["genome_key"] = np.int32(genome.key)
    return out


def pack(genomes, neat_config, max_nodes: int | None = None,
         max_conns: int | None = None) -> PackedPopulation:
    """A :class:`PackedPopulation` [P] of a list of neat-python genomes.

    ``max_nodes`` (hidden + output nodes) / ``max_conns`` (connection genes, enabled or
    not): the padded capacity; a genome exceeding it raises ``ValueError``. ``None``: the
    population maximum rounded up to a multiple of ``NODE_ROUND`` / ``CONN_ROUND``."""
    genomes = list(genomes)
    if not genomes:
        raise ValueError("pack needs at least one genome")
    auto_nodes, auto_conns = capacity_for(genomes)
    max_nodes = auto_nodes if max_nodes is None else max_nodes
    max_conns = auto_conns if max_conns is None else max_conns
    gc = getattr(neat_config, "genome_config", neat_config)
    if max_nodes < gc.num_outputs:
        raise ValueError(f"max_nodes = {max_nodes} cannot hold the {gc.num_outputs} outputs")
    rows = [_pack_one(g, gc, max_nodes, max_conns) for g in genomes]
    return PackedPopulation(**{k: jnp.asarray(np.stack([r[k] for r in rows]))
                               for k in rows[0]})


def pad_population(packed: PackedPopulation, p: int) -> PackedPopulation:
    """``packed`` with individuals appended (copies of individual 0, ``genome_key`` −1)
    up to ``p`` individuals."""
    n = packed.depth.shape[0]
    if n >= p:
        return packed
    idx = jnp.concatenate([jnp.arange(n), jnp.zeros(p - n, jnp.int32)])
    out = jax.tree_util.tree_map(lambda a: a[idx], packed)
    return PackedPopulation(**{**out.__dict__,
                               "genome_key": out.genome_key.at[n:].set(-1)})


# ---------------------------------------------------------------------------- controller

@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class NEATPhenotype:
    """Dense weights of one packed network (M node slots)."""

    w_in: jax.Array  # float32[41, M] input bit → node
    w_hid: jax.Array  # float32[M, M] node slot → node slot
    bias: jax.Array  # float32[M]
    layer: jax.Array  # int32[M], −1 empty slot
    depth: jax.Array  # int32[]


@dataclass(frozen=True)
class NEATController(Policy):
    """The scoring protocol (``Policy``) for packed NEAT networks.

    Genomes are :class:`PackedPopulation` rows; reproduction is neat-python's
    (:class:`antjax.evolve.neat.NEAT`), so the kind has no genome operators (not
    ``Breedable``)."""

    n_behaviours: int

    def develop(self, genome: PackedPopulation) -> NEATPhenotype:
        m = genome.node_mask.shape[-1]
        w = jnp.where(genome.conn_enabled, genome.conn_weight, 0.0)
        dense = jnp.zeros((N_INPUTS + m, m), jnp.float32).at[
            genome.conn_src, genome.conn_dst].add(w)
        return NEATPhenotype(w_in=dense[:N_INPUTS], w_hid=dense[N_INPUTS:],
                             bias=genome.node_bias, layer=genome.node_layer, depth=genome.depth)

    def act(self, phenotype: NEATPhenotype, inputs: jax.Array) -> jax.Array:
        lead = inputs.shape[:-1]
        x = inputs.reshape((-1, inputs.shape[-1])).astype(jnp.float32)
        m = phenotype.bias.shape[0]
        a = jnp.matmul(x, phenotype.w_in, precision=_HIGHEST)  # [R, M]

        def layer(d, h):
            z = phenotype.bias + a + jnp.matmul(h, phenotype.w_hid, precision=_HIGHEST)
            return jnp.where(phenotype.layer == d, (z >= 0).astype(jnp.float32), h)

        h = jax.lax.fori_loop(0, phenotype.depth, layer, jnp.zeros((x.shape[0], m)))
        return (h[:, :self.n_behaviours] >= 0.5).reshape(lead + (self.n_behaviours,))

    def behaviour_order(self, genome) -> jax.Array:
        return jnp.arange(self.n_behaviours, dtype=jnp.int32)

    native_kind = "neat"

    def native_pack(self, phenotypes: NEATPhenotype) -> Packed:
        """NEAT phenotypes [P] in the native engine's slot: weights and biases in units of
        2**-10, and each network's node slots in evaluation order (by layer, then slot; empty
        slots last)."""
        scale, ph = float(2 ** QUANTUM_BITS), phenotypes
        m = ph.layer.shape[-1]
        rank = jnp.where(ph.layer >= 0, ph.layer, m) * m + jnp.arange(m)
        fields = {NEAT_W_IN: scaled(ph.w_in, scale), NEAT_W_HID: scaled(ph.w_hid, scale),
                  NEAT_BIAS: scaled(ph.bias, scale), NEAT_ORDER: jnp.argsort(rank, axis=-1),
                  NEAT_N_NODES: jnp.sum(ph.layer >= 0, -1)}
        return packing.pack([fields[k] for k in range(len(fields))], (m, self.n_behaviours))

    def describe(self, genome: PackedPopulation) -> dict[str, jax.Array]:
        return {"neurons": jnp.sum(genome.node_mask).astype(jnp.int32),
                "decision": jnp.zeros((), jnp.int32),
                "connections": jnp.sum(genome.conn_enabled & genome.conn_mask
                                       ).astype(jnp.int32)}
