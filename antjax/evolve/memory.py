"""A lower bound on the memory a run or an evaluation needs, checked before any work.

``ga.population = 10**12`` or ``evaluation.scenarios = 10**12`` pass every range check, then
die out of memory (or in an overflow) deep inside JAX. The bound here counts only what must
exist at once whatever the engine: the population and its offspring (``2 P`` genomes), the
start state and per-step robot-order keys of every scenario (``S (state + 8 T)`` bytes), and
six int32 counters per episode of an evaluation chunk (the native engine's ``[P, S, 6]``
table; the JAX engine holds a whole world state per episode instead). Sizes come from
``jax.eval_shape``, so nothing is allocated. A config whose bound exceeds the machine's
physical memory is refused with the figure.
"""

from __future__ import annotations

import os

import jax
import numpy as np

from antjax.config import AUTO, N_INPUTS, RunConfig
from antjax.world.metrics import COUNTS
from antjax.world.sim import reset
from antjax.world.state import WorldParams

EPISODE_COUNTERS_BYTES = (len(COUNTS) - 1) * 4  # native: int32 [P, S, inside + counters]
KEY_BYTES = 8  # one threefry key's data: uint32[2]


def _nbytes(tree) -> int:
    return int(sum(np.prod(x.shape, dtype=np.int64) * np.dtype(x.dtype).itemsize
                   for x in jax.tree_util.tree_leaves(tree)))


def physical_memory() -> int:
    """Bytes of physical memory of this machine."""
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def _human(n: float) -> str:
    units = ("B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB")
    i = 0
    while n >= 1024 and i < len(units) - 1:
        n, i = n / 1024, i + 1
    return f"{n:.1f} {units[i]}"


def genome_bytes(controller) -> int:
    """Bytes of one genome (NEAT: its 41·K connection weights, a lower bound)."""
    try:
        return _nbytes(jax.eval_shape(controller.init, jax.random.key(0)))
    except NotImplementedError:  # NEAT: genomes are neat-python's, packed per generation
        return N_INPUTS * controller.n_behaviours * 4


def scenario_bytes(params: WorldParams, engine: str) -> tuple[int, int]:
    """(bytes per scenario, bytes per episode) that an evaluation holds at once."""
    state = _nbytes(jax.eval_shape(lambda k: reset(params, k), jax.random.key(0)))
    episode = state if engine == "jax" else EPISODE_COUNTERS_BYTES
    return state + KEY_BYTES * params.timesteps, episode


def _refuse(need: int, what: str) -> None:
    have = physical_memory()
    if need > have:
        raise ValueError(f"{what} need at least {_human(need)} of memory, more than the "
                         f"{_human(have)} of this machine; lower them")


def check_run(run: RunConfig, controller) -> None:
    """Refuse a run whose population and training scenarios cannot fit in memory."""
    p, s = run.ga.population, run.evaluation.scenarios
    batch = run.evaluation.batch_size
    chunk = 1 if batch == AUTO else batch or p  # "auto" chunks to fit: one individual at least
    per_scenario, per_episode = scenario_bytes(WorldParams.from_config(run.world),
                                               run.evaluation.engine)
    need = 2 * p * genome_bytes(controller) + s * per_scenario + chunk * s * per_episode
    _refuse(need, f"ga.population = {p} and evaluation.scenarios = {s}")


def check_evaluation(run: RunConfig, scenarios: int, name: str = "--scenarios") -> None:
    """Refuse an evaluation of one champion on ``scenarios`` episodes that cannot fit."""
    per_scenario, per_episode = scenario_bytes(WorldParams.from_config(run.world),
                                               run.evaluation.engine)
    _refuse(scenarios * (per_scenario + per_episode), f"{name} = {scenarios} scenarios")
