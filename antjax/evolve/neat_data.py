"""NEAT's host state as JSON data, and back: what a NEAT checkpoint holds (never a pickle).

A run folder is data that people share, so nothing in it may be code: neat-python's objects
(genomes, species, the innovation tracker, the indexers, the ``random`` state) are written as
plain JSON by :func:`encode` and rebuilt by :func:`decode` from the run's own ``neat.Config``.
The checkpoint store (:class:`antjax.evolve.checkpoint.CheckpointStore`, a
:class:`~antjax.evolve.checkpoint.Document` state) adds the integrity check and the fallback
to the previous good step.

Layout (lists keep every dict's insertion order, which neat-python's iteration, and so its
random draws, depend on; floats round-trip exactly through JSON)::

    format                1
    node_fields           gene attribute names of a node row, e.g. bias, response, ...
    connection_fields     gene attribute names of a connection row: weight, enabled
    generation            neat-python's count: the next generation to evaluate
    population            [genome]; genome = {key, fitness, nodes: [[key, *node_fields]],
                          connections: [[in, out, innovation, *connection_fields]]}
    species               [{key, created, last_improved, representative, members: [ref],
                          fitness, adjusted_fitness, fitness_history}]
    genome_to_species     [[genome id, species id]]
    species_next, genome_next, node_next     the indexers' next values (node_next may be null)
    innovations           {global_counter, generation: [[in, out, mutation type, number]]}
    random_state          Python ``random.getstate()`` as lists
    best_genome           ref or null;  best_fitness, capacity [max_nodes, max_conns]

A *ref* is a genome id (the population's genome of that id: the same object, as neat-python
shares them between the population, species and elites) or a whole genome (one that is not
in the population, e.g. an earlier generation's best). :func:`decode` checks every type and
raises ``ValueError`` naming what is malformed, so a hostile file gives one clear line.
"""

from __future__ import annotations

from itertools import count
from numbers import Real

import neat
from neat.attributes import BoolAttribute, FloatAttribute, StringAttribute

FORMAT = 1


class Malformed(ValueError):
    """A NEAT checkpoint document that is not what :func:`encode` writes."""


def _fields(gene_type) -> list[str]:
    return [a.name for a in gene_type._gene_attributes]


def _next(counter) -> tuple[int, count]:
    """(next value, an equivalent fresh counter): reading an ``itertools.count`` consumes."""
    value = next(counter)
    return value, count(value)


# --------------------------------------------------------------------------------- encode

def _genome(g) -> dict:
    return {"key": g.key, "fitness": g.fitness,
            "nodes": [[k, *(getattr(n, f) for f in _fields(type(n)))]
                      for k, n in g.nodes.items()],
            "connections": [[a, b, c.innovation, *(getattr(c, f) for f in _fields(type(c)))]
                            for (a, b), c in g.connections.items()]}


def _ref(g, population: dict):
    """A genome as its id when it is the population's object of that id, else in full."""
    if g is None:
        return None
    return g.key if population.get(g.key) is g else _genome(g)


def encode(population, rng_state: tuple, best_genome, best_fitness: float,
           capacity: tuple[int, int]) -> dict:
    """JSON data of a ``neat.Population`` between generations and the run's extras.

    Reading the indexers replaces them with equivalent fresh counters (``itertools.count``
    cannot be peeked at), so the population goes on exactly as before."""
    gc = population.config.genome_config
    pop = population.population
    node_next = None
    if gc.node_indexer is not None:
        node_next, gc.node_indexer = _next(gc.node_indexer)
    genome_next, population.reproduction.genome_indexer = _next(
        population.reproduction.genome_indexer)
    species_set = population.species
    species_next, species_set.indexer = _next(species_set.indexer)
    tracker = population.reproduction.innovation_tracker
    version, internal, gauss = rng_state
    return {
        "format": FORMAT,
        "node_fields": _fields(gc.node_gene_type),
        "connection_fields": _fields(gc.connection_gene_type),
        "generation": population.generation,
        "population": [_genome(g) for g in pop.values()],
        "species": [{"key": s.key, "created": s.created, "last_improved": s.last_improved,
                     "representative": _ref(s.representative, pop),
                     "members": [_ref(m, pop) for m in s.members.values()],
                     "fitness": s.fitness, "adjusted_fitness": s.adjusted_fitness,
                     "fitness_history": list(s.fitness_history)}
                    for s in species_set.species.values()],
        "genome_to_species": [[g, s] for g, s in species_set.genome_to_species.items()],
        "species_next": species_next, "genome_next": genome_next, "node_next": node_next,
        "innovations": {"global_counter": tracker.global_counter,
                        "generation": [[*key, n]
                                       for key, n in tracker.generation_innovations.items()]},
        "random_state": [version, list(internal), gauss],
        "best_genome": _ref(best_genome, pop),
        "best_fitness": best_fitness,
        "capacity": list(capacity),
    }


# --------------------------------------------------------------------------------- decode

def _int(value, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise Malformed(f"{what} must be an integer, not {value!r:.40}")
    return value


def _float(value, what: str, none: bool = False) -> float | None:
    if value is None and none:
        return None
    if isinstance(value, bool) or not isinstance(value, Real):
        raise Malformed(f"{what} must be a number, not {value!r:.40}")
    return float(value)


def _list(value, what: str, length: int | None = None) -> list:
    if not isinstance(value, list) or length is not None and len(value) != length:
        n = "a list" if length is None else f"a list of {length} values"
        raise Malformed(f"{what} must be {n}, not {value!r:.40}")
    return value


def _attribute(attr, value, what: str):
    """A gene attribute's value, checked against its neat-python attribute type."""
    if isinstance(attr, FloatAttribute):
        return _float(value, what)
    if isinstance(attr, BoolAttribute):
        if not isinstance(value, bool):
            raise Malformed(f"{what} must be true or false, not {value!r:.40}")
        return value
    if isinstance(attr, StringAttribute):
        if not isinstance(value, str):
            raise Malformed(f"{what} must be a string, not {value!r:.40}")
        return value
    raise Malformed(f"{what}: unsupported gene attribute type {type(attr).__name__}")


def _gene(gene_type, key, row: list, what: str, **extra):
    gene = gene_type(key, **extra)
    for attr, value in zip(gene_type._gene_attributes, row, strict=True):
        setattr(gene, attr.name, _attribute(attr, value, f"{what} {attr.name}"))
    return gene


def _decode_genome(data, gc) -> neat.DefaultGenome:
    if not isinstance(data, dict):
        raise Malformed(f"a genome must be an object, not {data!r:.40}")
    key = _int(data.get("key"), "genome key")
    what = f"genome {key}"
    g = neat.DefaultGenome(key)
    g.fitness = _float(data.get("fitness"), f"{what} fitness", none=True)
    n_node = 1 + len(gc.node_gene_type._gene_attributes)
    for row in _list(data.get("nodes"), f"{what} nodes"):
        _list(row, f"{what} node", n_node)
        k = _int(row[0], f"{what} node key")
        g.nodes[k] = _gene(gc.node_gene_type, k, row[1:], f"{what} node {k}")
    n_conn = 3 + len(gc.connection_gene_type._gene_attributes)
    for row in _list(data.get("connections"), f"{what} connections"):
        _list(row, f"{what} connection", n_conn)
        a, b = _int(row[0], f"{what} connection input"), _int(row[1], f"{what} connection output")
        g.connections[a, b] = _gene(gc.connection_gene_type, (a, b), row[3:],
                                    f"{what} connection {a}->{b}",
                                    innovation=_int(row[2], f"{what} innovation"))
    return g


def _resolve(ref, pop: dict, gc):
    if ref is None:
        return None
    if isinstance(ref, dict):
        return _decode_genome(ref, gc)
    key = _int(ref, "genome reference")
    if key not in pop:
        raise Malformed(f"genome reference {key} is not in the population")
    return pop[key]


def decode(data: dict, config: neat.Config):
    """``(population, rng_state, best_genome, best_fitness, capacity)`` from :func:`encode`'s
    data, built on ``config`` (a fresh ``neat.Config`` of the run's settings); ``Malformed``
    (a ``ValueError``) for anything else."""
    try:
        return _decode(data, config)
    except Malformed:
        raise
    except (KeyError, TypeError, ValueError) as err:
        raise Malformed(f"{type(err).__name__}: {err}") from None


def _decode(data: dict, config: neat.Config):
    gc = config.genome_config
    if data.get("format") != FORMAT:
        raise Malformed(f"format {data.get('format')!r}, expected {FORMAT}")
    for name, gene_type in (("node_fields", gc.node_gene_type),
                            ("connection_fields", gc.connection_gene_type)):
        if data[name] != _fields(gene_type):
            raise Malformed(f"{name} {data[name]} differ from this neat-python's "
                            f"{_fields(gene_type)}")
    pop = {}
    for row in _list(data["population"], "population"):
        g = _decode_genome(row, gc)
        pop[g.key] = g
    species_set = config.species_set_type(config.species_set_config,
                                          neat.reporting.ReporterSet())
    for row in _list(data["species"], "species"):
        s = neat.species.Species(_int(row["key"], "species key"),
                                 _int(row["created"], "species created"))
        s.last_improved = _int(row["last_improved"], "species last_improved")
        s.representative = _resolve(row["representative"], pop, gc)
        members = [_resolve(m, pop, gc) for m in _list(row["members"], "species members")]
        s.members = {m.key: m for m in members}
        s.fitness = _float(row["fitness"], "species fitness", none=True)
        s.adjusted_fitness = _float(row["adjusted_fitness"], "species adjusted_fitness",
                                    none=True)
        s.fitness_history = [_float(f, "species fitness_history")
                             for f in _list(row["fitness_history"], "fitness_history")]
        species_set.species[s.key] = s
    species_set.genome_to_species = {
        _int(g, "genome id"): _int(s, "species id")
        for g, s in (_list(p, "genome_to_species pair", 2)
                     for p in _list(data["genome_to_species"], "genome_to_species"))}
    species_set.indexer = count(_int(data["species_next"], "species_next"))
    population = neat.Population(config, (pop, species_set,
                                          _int(data["generation"], "generation")))
    tracker = population.reproduction.innovation_tracker
    innovations = data["innovations"]
    tracker.global_counter = _int(innovations["global_counter"], "innovation counter")
    tracker.generation_innovations = {
        (_int(a, "innovation input"), _int(b, "innovation output"), str(kind)):
            _int(n, "innovation number")
        for a, b, kind, n in (_list(row, "innovation", 4)
                              for row in _list(innovations["generation"], "innovations"))}
    gc.innovation_tracker = tracker
    population.reproduction.genome_indexer = count(_int(data["genome_next"], "genome_next"))
    node_next = data["node_next"]
    gc.node_indexer = None if node_next is None else count(_int(node_next, "node_next"))
    version, internal, gauss = _list(data["random_state"], "random_state", 3)
    rng_state = (_int(version, "random_state version"),
                 tuple(_int(x, "random_state") for x in _list(internal, "random_state")),
                 _float(gauss, "random_state gauss", none=True))
    capacity = tuple(_int(c, "capacity") for c in _list(data["capacity"], "capacity", 2))
    return (population, rng_state, _resolve(data["best_genome"], pop, gc),
            _float(data["best_fitness"], "best_fitness"), capacity)
