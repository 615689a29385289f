"""Memory: how much an evaluation needs (``evaluation.batch_size = "auto"``), and a lower bound
that refuses a hopeless run or evaluation before any work.

**The JAX engine's estimate.**

The JAX engine advances all P × S worlds of an evaluation in lock-step (``lax.scan`` over
timesteps), so its memory grows with the number of individual-scenario pairs it holds at
once; ``evaluation.batch_size`` evaluates that many individuals at a time (``lax.map`` over
chunks), which gives the same bits. ``"auto"`` picks the largest chunk, a divisor of P, whose
estimated bytes fit in ``SAFETY`` of the free memory of the device (``memory_stats()`` of
``jax.devices()[0]`` where the backend has them, GPUs and TPUs) or, on a CPU, of the host's
available memory (``MemAvailable`` of /proc/meminfo). The native engine keeps one world per
thread and needs no chunking: ``"auto"`` is 0 (all at once) there.

The estimate (bytes of one chunk of ``b`` individuals on S scenarios with N robots):

    b · phenotype + b · S · (2 · world state + N · 8 · (41 + K))  + tissue · N · (b · S | S)

- ``phenotype``: bytes of one developed genome (exact, from its shapes);
- ``world state``: bytes of one ``WorldState`` (exact), twice for the scan's carry;
- ``8 · (41 + K)`` per robot: its input and behaviour bits and the world step's per-robot
  temporaries;
- ``tissue``: the controller's working set per robot, ``4 · 4 · U`` bytes (four float32 values
  per unit, U = the phenotype's largest axis: the ANT's sites, an FC / PC network's hidden
  slots); for every robot of the chunk in the ``"vmap"`` population form (accelerators), for
  one individual's S · N robots in the ``"map"`` form (CPU: ``lax.map`` over individuals).

The constants were fitted to XLA's buffer assignment (``compiled.memory_analysis()``) of the
paper's ANT evaluation on the CPU (per pair 2.3 kB, per robot 0.36 kB + 3.4 kB of tissue);
``tests/test_memory.py`` checks the estimate against it within a factor of 2.

**The lower bound** (:func:`check_run`, :func:`check_evaluation`). ``ga.population = 10**12``
or ``evaluation.scenarios = 10**12`` pass every range check, then die out of memory (or in an
overflow) deep inside JAX. The bound counts only what must exist at once whatever the engine:
the population and its offspring (``2 P`` genomes), the start state and per-step robot-order
keys of every scenario (``S (state + 8 T)`` bytes), and per individual of an evaluation chunk
its developed phenotype and seven int32 totals per episode (the native engine's
``[P, S, 7]`` table: units inside, six counters; the JAX engine holds a whole world state per
episode instead). Sizes come from
``jax.eval_shape``, so nothing is allocated. A config whose bound exceeds the machine's
physical memory is refused with the figure (``ga.population = 250000`` on 4 scenarios passed
the bound without the phenotypes, 35 kB each for the paper's ANT, and died in XLA's
allocator).
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass

import jax
import jax.numpy as jnp

from antjax.config import AUTO, N_INPUTS, RunConfig
from antjax.controllers import protocol
from antjax.controllers.protocol import Breedable, Policy
from antjax.world.metrics import COUNTS
from antjax.world.sim import reset
from antjax.world.state import WorldParams

SAFETY = 0.5  # share of the free memory one evaluation may take
IO_BYTES_PER_BIT = 8  # per robot and input / behaviour bit
TISSUE_BYTES_PER_UNIT = 16  # four float32 values per unit of the controller, per robot
EPISODE_COUNTERS_BYTES = (len(COUNTS) - 1) * 4  # native: int32 [P, S, inside + counters]
KEY_BYTES = 8  # one threefry key's data: uint32[2]


def _nbytes(tree) -> int:
    return sum(math.prod(a.shape) * jnp.dtype(a.dtype).itemsize
               for a in jax.tree_util.tree_leaves(tree))


def _state_bytes(params: WorldParams) -> int:
    """Bytes of one ``WorldState`` of ``params``'s world (from its shapes)."""
    return _nbytes(jax.eval_shape(lambda k: reset(params, k), jax.random.key(0)))


@dataclass(frozen=True)
class Estimate:
    """Bytes the JAX engine needs for P individuals × S scenarios × N robots (module
    docstring); ``form``: the population form of ``act_population``."""

    population: int
    scenarios: int
    robots: int
    form: str
    per_individual: int  # a developed genome
    per_pair: int  # one individual-scenario pair: world state and its robots' bits
    tissue_per_robot: int  # the controller's working set per robot

    def chunk_bytes(self, b: int) -> int:
        """Estimated bytes of evaluating ``b`` individuals at a time."""
        tissue_robots = (b if self.form == "vmap" else 1) * self.scenarios * self.robots
        return (b * self.per_individual + b * self.scenarios * self.per_pair
                + tissue_robots * self.tissue_per_robot)

    @property
    def pair_bytes(self) -> int:
        """Bytes per individual-scenario pair with every individual at once."""
        return self.chunk_bytes(self.population) // (self.population * self.scenarios)


def phenotype_shape(controller: Policy, genomes):
    """Shapes of one developed genome of the population ``genomes`` (leading axis P)."""
    return jax.eval_shape(lambda g: controller.develop(jax.tree_util.tree_map(
        lambda a: a[0], g)), genomes)


def estimate(controller: Policy, params: WorldParams, phenotype, population: int,
             scenarios: int, robot_counts: tuple[int, ...] = (),
             form: str | None = None) -> Estimate:
    """The estimate for P = ``population`` genomes of ``controller`` developed into
    ``phenotype`` (one, arrays or shapes: :func:`phenotype_shape`) on ``params``'s world (the
    largest of ``robot_counts`` when given: hybrid training scores the counts one after
    another)."""
    n = max(robot_counts or (params.n_robots,))
    state = _state_bytes(dataclasses.replace(params, n_robots=n))
    units = max((d for a in jax.tree_util.tree_leaves(phenotype) for d in a.shape), default=1)
    bits = N_INPUTS + controller.n_behaviours
    return Estimate(population, scenarios, n, form or protocol.population_form(),
                    per_individual=_nbytes(phenotype),
                    per_pair=2 * state + n * IO_BYTES_PER_BIT * bits,
                    tissue_per_robot=TISSUE_BYTES_PER_UNIT * units)


def free_bytes() -> tuple[int, str]:
    """(bytes free for an evaluation, where the figure comes from: "device" or "host")."""
    stats = jax.local_devices()[0].memory_stats()  # this process's (jax.devices() spans all)
    if stats and "bytes_limit" in stats:
        return stats["bytes_limit"] - stats.get("bytes_in_use", 0), "device"
    try:
        with open("/proc/meminfo") as fh:
            info = dict(line.split(":", 1) for line in fh)
        return int(info["MemAvailable"].split()[0]) * 1024, "host"
    except (OSError, KeyError, ValueError):
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"), "host"


def auto_batch_size(est: Estimate, budget: int) -> int:
    """0 (all at once) when the whole population fits in ``budget`` bytes, else the largest
    divisor of P whose chunk fits (1 if none does)."""
    p = est.population
    if est.chunk_bytes(p) <= budget:
        return 0
    return max((b for b in range(1, p) if p % b == 0 and est.chunk_bytes(b) <= budget),
               default=1)


def resolve_batch_size(batch_size: int | str, est: Estimate, engine: str) -> int:
    """``evaluation.batch_size`` as a number: unchanged unless ``"auto"``, which is 0 on the
    native engine (``engine`` resolved) and :func:`auto_batch_size` of the free memory times
    ``SAFETY`` on the JAX engine."""
    if batch_size != AUTO:
        return batch_size
    if engine == "native":
        return 0
    return auto_batch_size(est, int(SAFETY * free_bytes()[0]))


# -- the lower bound ---------------------------------------------------------------------

def physical_memory() -> int:
    """Bytes of physical memory of this machine."""
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def _human(n: float) -> str:
    units = ("B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB")
    i = 0
    while n >= 1024 and i < len(units) - 1:
        n, i = n / 1024, i + 1
    return f"{n:.1f} {units[i]}"


def genome_bytes(controller: Policy) -> int:
    """Bytes of one genome: exact for a ``Breedable`` kind (from ``init``'s shapes); for one
    bred elsewhere (NEAT: neat-python's genomes, packed per generation) its 41·K connection
    weights, a lower bound."""
    if isinstance(controller, Breedable):
        return _nbytes(jax.eval_shape(controller.init, jax.random.key(0)))
    return N_INPUTS * controller.n_behaviours * 4


def developed_bytes(controller: Policy) -> int:
    """Bytes of one developed genome (the arrays ``develop`` returns): exact for a
    ``Breedable`` kind; for one bred elsewhere its connection weights (:func:`genome_bytes`),
    a lower bound."""
    if isinstance(controller, Breedable):
        genome = jax.eval_shape(controller.init, jax.random.key(0))
        return _nbytes(jax.eval_shape(controller.develop, genome))
    return genome_bytes(controller)


def scenario_bytes(params: WorldParams, engine: str) -> tuple[int, int]:
    """(bytes per scenario, bytes per episode) that an evaluation holds at once on the
    resolved ``engine``: a whole world state per episode on JAX, its counters on native."""
    state = _state_bytes(params)
    episode = state if engine == "jax" else EPISODE_COUNTERS_BYTES
    return state + KEY_BYTES * params.timesteps, episode


def _refuse(need: int, what: str) -> None:
    have = physical_memory()
    if need > have:
        raise ValueError(f"{what} need at least {_human(need)} of memory, more than the "
                         f"{_human(have)} of this machine; lower them")


def run_bytes(run: RunConfig, controller: Policy, engine: str) -> int:
    """The lower bound of a run's memory on the resolved ``engine`` ("jax" or "native"):
    its population and offspring, its training scenarios, one evaluation chunk's phenotypes and
    episodes ("auto" is all at once on the native engine, :func:`resolve_batch_size`, and
    chunks to fit on JAX: one individual at least)."""
    p, s = run.ga.population, run.evaluation.scenarios
    batch = run.evaluation.batch_size
    if batch == AUTO:
        batch = 0 if engine == "native" else 1
    chunk = batch or p
    per_scenario, per_episode = scenario_bytes(WorldParams.from_config(run.world), engine)
    return (2 * p * genome_bytes(controller) + s * per_scenario
            + chunk * (developed_bytes(controller) + s * per_episode))


def check_run(run: RunConfig, controller: Policy, engine: str) -> None:
    """Refuse a run whose population and training scenarios cannot fit in memory on the
    resolved ``engine`` (the algorithm's scoring record, ``antjax.evolve.scoring``)."""
    _refuse(run_bytes(run, controller, engine),
            f"ga.population = {run.ga.population} and evaluation.scenarios = "
            f"{run.evaluation.scenarios}")


def check_evaluation(run: RunConfig, scenarios: int, engine: str,
                     name: str = "--scenarios") -> None:
    """Refuse an evaluation of one champion on ``scenarios`` episodes that cannot fit on the
    resolved ``engine``."""
    per_scenario, per_episode = scenario_bytes(WorldParams.from_config(run.world), engine)
    _refuse(scenarios * (per_scenario + per_episode), f"{name} = {scenarios} scenarios")


NEAT_SLOT_BYTES = (9, 14)  # a packed NEAT genome's bytes per node slot, per connection slot


def check_neat_capacity(population: int, capacity: tuple[int, int]) -> None:
    """Refuse a NEAT capacity (max_nodes, max_conns) whose packed population of
    ``population`` genomes cannot fit in memory (``antjax.controllers.neat.PackedPopulation``:
    bool, float32 and int32 per node slot; int32 ×2, float32 and two bools per connection)."""
    need = population * sum(c * b for c, b in zip(capacity, NEAT_SLOT_BYTES, strict=True))
    _refuse(need, f"a NEAT capacity of {list(capacity)} for {population} genomes")
