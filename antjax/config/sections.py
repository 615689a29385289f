"""The config sections (world, tissue, GA, evaluation, ES, fixed networks, cues) and the whole
run, each a frozen, validated dataclass whose defaults are SPEC.md's numbers.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from antjax.capabilities import (
    ALGORITHMS,
    CONTROLLERS,
    HYBRID_TRAINERS,
    NO_CUE_COEVOLUTION,
    TRAINERS,
)
from antjax.config.spec import (
    AUTO,
    BASIS,
    FIXED_MAX_FAN_IN,
    GENE,
    MAX_SEED,
    N_BEHAVIOURS,
    N_INPUTS,
    NEURON,
    PRIMITIVES,
)
from antjax.config.validation import _check_auto_or_int, _check_fields, _fail, _spec


def _check_size_range(section: str, init_size: tuple[int, int], most: int, what: str) -> None:
    """Refuse ``section.init_size`` = [min, max] unless min <= max <= ``most`` (named
    ``what`` in the message)."""
    lo, hi = init_size
    if lo > hi:
        raise _fail(section, "init_size", init_size, "must be [min, max] with min <= max")
    if hi > most:
        raise _fail(section, "init_size", init_size, f"max must be <= {what}")


@dataclass(frozen=True)
class WorldConfig:
    """The open-pit mining world of SPEC §1 (grid cells, robots, episode length)."""

    width: int = _spec(20, lo=8, hi=512, doc="grid columns (cells)")
    height: int = _spec(20, lo=8, hi=512, doc="grid rows (cells)")
    dump_size: int = _spec(6, lo=4, hi=512, doc="side of the square dumping area, even")
    dump_origin: tuple[int, int] = _spec((7, 7), lo=0, doc="(x, y) of its north-west cell")
    partitions: int = _spec(1, choices=(1, 4, 16), doc="template regions")
    beacon: tuple[int, int] | None = _spec(
        None, lo=0, doc="grid vertex (x, y) of the light; default the dumping area's centre")
    beacon_on: bool = _spec(True)
    fov: float = _spec(120.0, lo=0.0, hi=360.0, doc="light sensor field of view, degrees")
    center_halfwidth: float = _spec(15.0, lo=0.0, hi=180.0,
                                    doc="|bearing| (degrees) read as LP = Center")
    beacon_range: float = _spec(0.0, lo=0.0, doc="cells: the light sensor sees the beacon only "
                                "within this distance of the robot's centre, beyond it reads "
                                "as beacon off; 0 = everywhere (SPEC)")
    sonar_range: int = _spec(2, lo=1, hi=64, doc="cells ahead of the front row")
    n_resources: int = _spec(30, lo=0, doc="units placed at reset, one per cell")
    n_robots: int = _spec(4, lo=1, hi=255)
    capacity: int = _spec(1, lo=1, hi=1000, doc="units a scoop holds")
    timesteps: int = _spec(300, lo=1, hi=1_000_000)
    behaviours: str = _spec(BASIS, choices=(BASIS, PRIMITIVES))
    handoffs: bool = _spec(True, doc="false: a robot cannot pick up units another robot dropped "
                                     "outside the dumping area (the bucket-brigade ablation of "
                                     "issue 13)")
    relays: bool = _spec(True, doc="false: a robot cannot pick up units from a relay offer "
                                   "another robot left (docs/decisions.md); other hand-offs "
                                   "stay (the relay ablation of issue 26)")
    relay_ring: int = _spec(2, lo=1, hi=64, doc="cells: the nearest ring around the dumping "
                                                "area a relay offer may lie in (1 counts the "
                                                "hand-overs next to it too)")

    def __post_init__(self) -> None:
        _check_fields("world", self)
        self.check()

    @property
    def n_behaviours(self) -> int:
        """K: 12 basis behaviours or 20 behaviour primitives."""
        return N_BEHAVIOURS[self.behaviours]

    @property
    def beacon_vertex(self) -> tuple[int, int]:
        """The beacon's grid vertex; the dumping area's centre unless given."""
        if self.beacon is not None:
            return self.beacon
        ox, oy = self.dump_origin
        return ox + self.dump_size // 2, oy + self.dump_size // 2

    @property
    def beacon_reach2(self) -> int:
        """The largest squared distance (cells², an integer: beacon − centre is integral) at
        which the beacon is seen, −1 for everywhere: every engine compares integers."""
        return -1 if self.beacon_range == 0 else math.floor(self.beacon_range ** 2)

    def placeable_robot_cells(self) -> int:
        """Number of north-west cells where a lone robot may be placed at reset (SPEC §6.1)."""
        w, h, s = self.width, self.height, self.dump_size
        ox, oy = self.dump_origin
        count = 0
        for y in range(1, h - 2):
            for x in range(1, w - 2):
                overlaps_dump = x + 1 >= ox and x < ox + s and y + 1 >= oy and y < oy + s
                count += not overlaps_dump
        return count

    def check(self) -> None:
        """Cross-field rules: dumping area inside the perimeter, robots and resources fit."""
        w, h, s = self.width, self.height, self.dump_size
        ox, oy = self.dump_origin
        if s % 2:
            raise _fail("world", "dump_size", s, "must be even (the beacon sits on its centre)")
        if ox < 1 or ox + s > w - 1:
            raise _fail("world", "dump_origin", self.dump_origin,
                        f"x must be in [1, {w - 1 - s}] so the {s}-cell dumping area lies inside "
                        f"the perimeter of a {w}-wide grid")
        if oy < 1 or oy + s > h - 1:
            raise _fail("world", "dump_origin", self.dump_origin,
                        f"y must be in [1, {h - 1 - s}] so the {s}-cell dumping area lies inside "
                        f"the perimeter of a {h}-high grid")
        if self.beacon is not None and (self.beacon[0] > w or self.beacon[1] > h):
            raise _fail("world", "beacon", self.beacon, f"must be a vertex in [0, {w}] x [0, {h}]")
        # Each placed robot rules out at most 9 north-west cells for the next one, so sequential
        # uniform placement always succeeds when there are at least 9 (n - 1) + 1 of them.
        need = 9 * (self.n_robots - 1) + 1
        have = self.placeable_robot_cells()
        if have < need:
            n_max = (have - 1) // 9 + 1 if have else 0
            raise _fail("world", "n_robots", self.n_robots,
                        f"at most {n_max} robots can always be placed on this layout "
                        f"({have} free robot positions, {need} needed)")
        free = (w - 2) * (h - 2) - s * s - 4 * self.n_robots
        if self.n_resources > free:
            raise _fail("world", "n_resources", self.n_resources,
                        f"must be in [0, {free}]: the free cells outside the dumping area, "
                        "the perimeter and the robots")


@dataclass(frozen=True)
class TissueConfig:
    """The Artificial Neural Tissue of SPEC §2: lattice, capacities, variation rates."""

    lattice: tuple[int, int, int] = _spec((8, 8, 3), lo=1, hi=64, doc="X, Y, Z sites")
    max_decision: int = _spec(16, lo=1, doc="decision-neuron cap")
    max_radius: int = _spec(3, lo=0, hi=64, doc="largest half-width of a decision field")
    init_size: tuple[int, int] = _spec((10, 110), lo=1, doc="pre-growth target size range")
    p_decision: float = _spec(0.2, lo=0.0, hi=1.0, doc="P(child of a division is decision)")
    p_mutation: float = _spec(0.025, lo=0.0, hi=1.0, doc="point-mutation rate, per "
                              "mutation_unit")
    mutation_unit: str = _spec(GENE, choices=(GENE, NEURON), doc="what p_mutation is a rate "
                               "of: each gene element (SPEC §2.6), or each neuron, whose "
                               "every gene element then mutates (the other reading of the "
                               "paper's p_m, docs/decisions.md)")
    mutation_sigma: float = _spec(0.2, lo=0.0, hi=10.0, doc="Gaussian noise on float genes")
    p_grow: float = _spec(0.05, lo=0.0, hi=1.0, doc="P(cell division) per offspring")
    p_shrink: float = _spec(0.05, lo=0.0, hi=1.0, doc="P(deletion) per offspring")

    def __post_init__(self) -> None:
        _check_fields("tissue", self)
        self.check()

    @property
    def n_sites(self) -> int:
        x, y, z = self.lattice
        return x * y * z

    def check(self) -> None:
        x, y, _ = self.lattice
        if x < 3 or y < 6:
            raise _fail("tissue", "lattice", self.lattice,
                        "X >= 3 and Y >= 6 are needed for the 3 x 6 seed culture")
        if x * y < N_INPUTS:
            raise _fail("tissue", "lattice", self.lattice,
                        f"X * Y must be >= {N_INPUTS} so the sensor layer holds every input bit")
        _check_size_range("tissue", self.init_size, self.n_sites,
                          f"{self.n_sites}, the sites of the {self.lattice} lattice")
        if self.max_decision > self.n_sites:
            raise _fail("tissue", "max_decision", self.max_decision,
                        f"must be in [1, {self.n_sites}]")


@dataclass(frozen=True)
class GAConfig:
    """The generational GA of SPEC §3."""

    population: int = _spec(100, lo=2, doc="individuals P")
    generations: int = _spec(100, lo=0, doc="generations of a run (its total)")
    tournament: float = _spec(0.06, lo=0.0, hi=1.0,
                              doc="tournament size as a fraction of P (at least 2)")
    p_crossover: float = _spec(0.7, lo=0.0, hi=1.0)
    elite: int = _spec(1, lo=0, doc="best individuals copied unchanged")
    checkpoint_every: int = _spec(10, lo=1, doc="generations between checkpoints")
    keep_checkpoints: int = _spec(3, lo=1)

    def __post_init__(self) -> None:
        _check_fields("ga", self)
        if self.elite >= self.population:
            raise _fail("ga", "elite", self.elite, f"must be in [0, {self.population - 1}]")

    @property
    def tournament_size(self) -> int:
        return max(2, round(self.tournament * self.population))


@dataclass(frozen=True)
class EvaluationConfig:
    """How individuals are scored (SPEC §1.8, §3)."""

    scenarios: int = _spec(100, lo=1, doc="training scenarios per individual")
    resample: bool = _spec(False, doc="draw new training scenarios every generation")
    batch_size: int | str = _spec(
        AUTO, lo=0, doc='individuals per evaluation chunk; 0 = all at once, "auto" = as many '
        "as fit the device's memory (antjax.engine.memory)")
    held_out: int = _spec(1000, lo=1, doc="held-out scenarios for reported results")
    brigade_ratio: float = _spec(0.1, lo=0.0, doc="bucket-brigade threshold on the ratio")
    brigade_handoffs: float = _spec(1.0, lo=0.0, doc="bucket-brigade threshold on hand-offs")
    relay_units: float = _spec(1.0, lo=0.0, doc="bucket-brigade solution: mean relayed "
                               "deliveries per episode at least this (issue 13)")
    relay_share: float = _spec(0.1, lo=0.0, hi=1.0, doc="bucket-brigade solution: mean share "
                               "of deliveries that came through a relay at least this")
    relay_net_share: float = _spec(0.1, lo=0.0, doc="Fig. 9's rule (issue 26): relayed "
                                   "units per unit that ends in the dump at least this")
    relay_null_ratio: float = _spec(5.0, lo=0.0, doc="Fig. 9's rule (issue 26): relayed units "
                                    "at least this many times a random team's in the same "
                                    "world and scenarios")
    robot_unroll: int | str = _spec(
        AUTO, lo=1, hi=255, doc="JAX engine: robots per unrolled iteration of the world "
        'step\'s robot loop (compile time and speed, never results); "auto" = 1 on a CPU, '
        "4 on an accelerator")
    engine: str = _spec("auto", choices=("auto", "jax", "native"),
                        doc="who runs the episodes: native = numba on the CPU, jax = XLA (any "
                        "device), auto = native on a CPU, jax on an accelerator")
    solution_threshold: float = _spec(0.9, lo=0.0, hi=1.0,
                                      doc="a solution is fitness > this (SPEC §1.7, Fig. 7)")
    robot_counts: tuple[int, ...] = _spec(
        (), lo=1, hi=255, doc="hybrid training: score every individual with each of these robot "
        "counts and average; empty = world.n_robots only")
    robot_weights: tuple[float, ...] = _spec(
        (), lo=1e-6, hi=1e6, doc="hybrid training: each count's fitness is multiplied by its "
        "weight before combining (e.g. 1 / a baseline's fitness at that count); empty = all 1")
    robot_combine: str = _spec("mean", choices=("mean", "min"),
                               doc="hybrid training: the fitness is the mean or the minimum "
                               "over robot counts of the weighted fitness")

    def __post_init__(self) -> None:
        for name in ("batch_size", "robot_unroll"):
            _check_auto_or_int("evaluation", self, name)
        _check_fields("evaluation", self)


@dataclass(frozen=True)
class ESConfig:
    """OpenAI-ES (``algorithm = "es"``): the population size is ``ga.population`` (even)."""

    sigma: float = _spec(0.3, lo=1e-6, hi=10.0, doc="std of the search distribution")
    learning_rate: float = _spec(0.1, lo=1e-6, hi=10.0, doc="Adam step size")
    clip: tuple[float, float] = _spec((-1.0, 1.0), doc="range of the real-valued genes")

    def __post_init__(self) -> None:
        _check_fields("es", self)
        if self.clip[0] >= self.clip[1]:
            raise _fail("es", "clip", self.clip, "must be [lo, hi] with lo < hi")


@dataclass(frozen=True)
class FixedConfig:
    """The FC / PC baselines of SPEC §4 (TOML section ``[fixed]``)."""

    init_size: tuple[int, int] = _spec((10, 110), lo=1, doc="hidden units drawn per individual")
    max_neurons: int = _spec(110, lo=1, hi=FIXED_MAX_FAN_IN, doc="hidden-unit capacity H_max")
    max_inputs: int = _spec(9, lo=1, doc="PC: most incoming connections per unit")
    p_mutation: float = _spec(0.025, lo=0.0, hi=1.0, doc="per-weight / threshold mutation rate")
    mutation_sigma: float = _spec(0.2, lo=0.0, hi=10.0, doc="Gaussian noise on mutated values")

    def __post_init__(self) -> None:
        _check_fields("fixed", self)
        self.check()

    def check(self) -> None:
        _check_size_range("fixed", self.init_size, self.max_neurons,
                          f"max_neurons ({self.max_neurons})")


@dataclass(frozen=True)
class CueConfig:
    """Co-evolved task cues (TOML section ``[cues]``, the paper's title): the light beacon's
    vertex and the BLUE template lines become genes evolved with the controller
    (``antjax/controllers/cued.py``). With ``evolve`` they replace ``world.beacon`` and
    ``world.partitions``, and the initial population starts from random cues."""

    evolve: bool = _spec(False, doc="evolve the cue layout with the controller (GA: ant, fc, "
                         "pc); false = the fixed cues of [world]")
    beacon_margin: int = _spec(3, lo=0, doc="the beacon vertex ranges over the dumping area's "
                               "vertices [x0 - m, x1 + m] x [y0 - m, y1 + m], clipped to the grid")
    max_lines: int = _spec(3, lo=0, hi=15, doc="BLUE line slots per axis (each evolves a "
                           "column / row in 1..W-2 / 1..H-2 and an on-bit)")
    p_mutation: float = _spec(0.1, lo=0.0, hi=1.0, doc="per cue gene: a position moves by "
                              "-2, -1, +1 or +2 (clipped), an on-bit flips")
    init: str = _spec("random", choices=("random", "designed"),
                      doc="initial cue layout: random, or the designed one of [world] (its "
                      "beacon and partition lines)")
    layout_seed: int = _spec(-1, lo=-1, hi=2**31 - 1,
                             doc="random init: -1 = each individual draws its own layout; "
                             ">= 0 = one layout from this seed for the whole population (with "
                             "p_mutation = 0 a fixed random layout: the control)")

    def __post_init__(self) -> None:
        _check_fields("cues", self)


SECTIONS: dict[str, type] = {"world": WorldConfig, "tissue": TissueConfig, "ga": GAConfig,
                             "evaluation": EvaluationConfig, "es": ESConfig,
                             "fixed": FixedConfig, "cues": CueConfig}


@dataclass(frozen=True)
class RunConfig:
    """A whole run: every section plus the controller kind and the seed."""

    world: WorldConfig = field(default_factory=WorldConfig)
    tissue: TissueConfig = field(default_factory=TissueConfig)
    ga: GAConfig = field(default_factory=GAConfig)
    evaluation: EvaluationConfig = field(default_factory=EvaluationConfig)
    es: ESConfig = field(default_factory=ESConfig)
    fixed: FixedConfig = field(default_factory=FixedConfig)
    cues: CueConfig = field(default_factory=CueConfig)
    controller: str = "ant"
    algorithm: str = "ga"
    seed: int = 0

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLERS:
            raise _fail("run", "controller", self.controller, f"must be one of {CONTROLLERS}")
        if self.algorithm not in ALGORITHMS:
            raise _fail("run", "algorithm", self.algorithm, f"must be one of {ALGORITHMS}")
        trains = TRAINERS[self.controller]
        if self.algorithm not in trains:
            raise _fail("run", "algorithm", self.algorithm,
                        f"controller = {self.controller!r} trains with algorithm = "
                        f"{' or '.join(repr(a) for a in trains)} only")
        if self.trainer == "es" and self.ga.population % 2:
            raise _fail("ga", "population", self.ga.population,
                        "must be even for ES (antithetic pairs)")
        if (isinstance(self.seed, bool) or not isinstance(self.seed, int)
                or not 0 <= self.seed <= MAX_SEED):
            raise _fail("run", "seed", self.seed, f"must be an integer in [0, {MAX_SEED}]")
        self._check_robot_counts()
        self._check_cues()

    @property
    def trainer(self) -> str:
        """The search algorithm that trains this run's controller (``TRAINERS``)."""
        return TRAINERS[self.controller][self.algorithm]

    def _check_cues(self) -> None:
        """Co-evolved cues need the GA over a controller of this package (ant, fc, pc); a
        designed start needs a slot for each of the world's partition lines."""
        if self.cues.evolve and self.trainer in NO_CUE_COEVOLUTION:
            raise _fail("cues", "evolve", True, NO_CUE_COEVOLUTION[self.trainer])
        lines = round(self.world.partitions ** 0.5) - 1
        if self.cues.evolve and self.cues.init == "designed" and lines > self.cues.max_lines:
            raise _fail("cues", "max_lines", self.cues.max_lines,
                        f"must be >= {lines} to start from world.partitions = "
                        f"{self.world.partitions}")

    def _check_robot_counts(self) -> None:
        """Every hybrid-training robot count must be placeable in this world."""
        counts = self.evaluation.robot_counts
        if counts and self.trainer not in HYBRID_TRAINERS:
            raise _fail("evaluation", "robot_counts", list(counts),
                        "hybrid training is available for the GA / ES controllers, not "
                        f"{self.trainer.upper()}")
        weights = self.evaluation.robot_weights
        if weights and len(weights) != len(counts):
            raise _fail("evaluation", "robot_weights", list(weights),
                        f"one weight per robot count ({len(counts)} for robot_counts = "
                        f"{list(counts)})")
        for n in counts:
            try:
                dataclasses.replace(self.world, n_robots=n)
            except ValueError as err:
                raise _fail("evaluation", "robot_counts", list(counts),
                            f"{n} robots do not fit this world ({err})") from None

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (tuples as lists), the form written to a run folder's config.toml."""
        out: dict[str, Any] = {"controller": self.controller, "algorithm": self.algorithm,
                               "seed": self.seed}
        for name in SECTIONS:
            section = dataclasses.asdict(getattr(self, name))
            out[name] = {k: list(v) if isinstance(v, tuple) else v
                         for k, v in section.items() if v is not None}
        return out
