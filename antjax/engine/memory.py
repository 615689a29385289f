"""How much memory the JAX engine's evaluation needs, and ``evaluation.batch_size = "auto"``.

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
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass

import jax
import jax.numpy as jnp

from antjax.config import AUTO, N_INPUTS
from antjax.controllers import protocol
from antjax.controllers.protocol import Controller
from antjax.world.sim import reset
from antjax.world.state import WorldParams

SAFETY = 0.5  # share of the free memory one evaluation may take
IO_BYTES_PER_BIT = 8  # per robot and input / behaviour bit
TISSUE_BYTES_PER_UNIT = 16  # four float32 values per unit of the controller, per robot


def _nbytes(tree) -> int:
    return sum(math.prod(a.shape) * jnp.dtype(a.dtype).itemsize
               for a in jax.tree_util.tree_leaves(tree))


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


def phenotype_shape(controller: Controller, genomes):
    """Shapes of one developed genome of the population ``genomes`` (leading axis P)."""
    return jax.eval_shape(lambda g: controller.develop(jax.tree_util.tree_map(
        lambda a: a[0], g)), genomes)


def estimate(controller: Controller, params: WorldParams, phenotype, population: int,
             scenarios: int, robot_counts: tuple[int, ...] = (),
             form: str | None = None) -> Estimate:
    """The estimate for P = ``population`` genomes of ``controller`` developed into
    ``phenotype`` (one, arrays or shapes: :func:`phenotype_shape`) on ``params``'s world (the
    largest of ``robot_counts`` when given: hybrid training scores the counts one after
    another)."""
    n = max(robot_counts or (params.n_robots,))
    state = jax.eval_shape(lambda k: reset(dataclasses.replace(params, n_robots=n), k),
                           jax.random.key(0))
    units = max((d for a in jax.tree_util.tree_leaves(phenotype) for d in a.shape), default=1)
    bits = N_INPUTS + controller.n_behaviours
    return Estimate(population, scenarios, n, form or protocol.population_form(),
                    per_individual=_nbytes(phenotype),
                    per_pair=2 * _nbytes(state) + n * IO_BYTES_PER_BIT * bits,
                    tissue_per_robot=TISSUE_BYTES_PER_UNIT * units)


def free_bytes() -> tuple[int, str]:
    """(bytes free for an evaluation, where the figure comes from: "device" or "host")."""
    stats = jax.devices()[0].memory_stats()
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
