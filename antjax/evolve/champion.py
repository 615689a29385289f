"""The champion of a run: evaluated on held-out scenarios and replayed for rendering."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import jax
import numpy as np

from antjax.config import RunConfig
from antjax.engine import memory
from antjax.evolve.evaluate import episode_table
from antjax.evolve.folder import replaced
from antjax.evolve.run import open_run
from antjax.evolve.scoring import Scoring
from antjax.stats import mean_ci
from antjax.world import render
from antjax.world.scenarios import held_out_keys as held_out_of_seed
from antjax.world.sim import rollout
from antjax.world.state import WorldParams, to_numpy

SUMMARY_VERSION = 2  # bumped when ``summarise``'s fields change: cached evaluations are redone
SUMMARY_METRICS = ("handoffs", "brigade_ratio", "relayed", "relay_share", "delivered", "removed",
                   "blocked_ratio")
# One compiled program per (controller, world shape): evaluating many champions of a study
# with the same settings traces and compiles once.
_episode_table = jax.jit(episode_table, static_argnums=0,
                         static_argnames=("engine", "robot_unroll"))


def held_out_keys(run: RunConfig, n: int | None = None):
    """The run's held-out scenario keys (``evaluation.held_out`` of them by default)."""
    return held_out_of_seed(run.seed, run.evaluation.held_out if n is None else n)


def check_scenarios(run: RunConfig, scenarios: int | None, engine: str) -> None:
    """Refuse a number of held-out scenarios that is not a positive integer, or whose
    episodes cannot fit in memory on the resolved ``engine`` (None: the run's
    ``evaluation.held_out``, as read from its folder's config)."""
    if scenarios is None:
        memory.check_evaluation(run, run.evaluation.held_out, engine, "evaluation.held_out")
        return
    if isinstance(scenarios, bool) or not isinstance(scenarios, int) or scenarios < 1:
        raise ValueError(f"scenarios = {scenarios!r} is not allowed: must be an integer >= 1")
    memory.check_evaluation(run, scenarios, engine, "scenarios")


def check_scenario_index(run: RunConfig, scenario: int, engine: str) -> None:
    """Refuse a held-out scenario index outside the run's ``evaluation.held_out`` ones (whose
    keys, drawn up to the index, must fit in memory on the resolved ``engine``)."""
    check_scenarios(run, None, engine)
    n = run.evaluation.held_out
    if isinstance(scenario, bool) or not isinstance(scenario, int) or not 0 <= scenario < n:
        raise ValueError(f"scenario = {scenario!r} is not allowed: must be in [0, {n - 1}], "
                         f"the run's evaluation.held_out = {n} held-out scenarios")


def with_world(run: RunConfig, **changes) -> RunConfig:
    """The run config with some world values replaced (validated like any config)."""
    changes = {k: v for k, v in changes.items() if v is not None}
    return dataclasses.replace(run, world=dataclasses.replace(run.world, **changes))


@dataclasses.dataclass(frozen=True)
class Champion:
    """The best individual of a run folder, ready to evaluate or replay."""

    folder: Path
    run: RunConfig
    controller: object
    genome: object
    generation: int  # generations bred when it was read
    training_fitness: float
    scoring: Scoring  # its run's scoring record (the engine that replays it)


def _loaded(source: str | Path | Champion) -> Champion:
    """A champion given as itself or as its run folder (loaded from the newest checkpoint)."""
    return source if isinstance(source, Champion) else load_champion(source)


def load_champion(folder: str | Path) -> Champion:
    """The champion from a run folder's newest readable checkpoint (GA, ES or NEAT)."""
    r = open_run(folder)
    state = r.load_latest()
    return Champion(Path(folder), r.config, r.algorithm.controller, state.best,
                    int(state.generation), float(state.best_fitness), r.algorithm.scoring)


def _scenario_table(champ: Champion, run: RunConfig, scenarios: int | None) -> dict:
    params = WorldParams.from_config(run.world)
    table = _episode_table(champ.controller, params, champ.genome, held_out_keys(run, scenarios),
                           engine=champ.scoring.engine,
                           robot_unroll=champ.scoring.robot_unroll)
    return {k: np.asarray(v) for k, v in table.items()}


def scenario_table(source: str | Path | Champion, scenarios: int | None = None,
                   **world) -> dict:
    """Per-scenario episode metrics of a run's champion (``source``: it, or its run folder)
    on its first ``scenarios`` held-out scenarios (each an array [S]; scenario ``i`` is
    ``champion_episode(source, i)``), optionally in another world like
    :func:`evaluate_champion`."""
    champ = _loaded(source)
    run = with_world(champ.run, **world)
    check_scenarios(run, scenarios, champ.scoring.engine)
    return _scenario_table(champ, run, scenarios)


def evaluate_champion(source: str | Path | Champion, scenarios: int | None = None,
                      **world) -> dict:
    """Champion fitness with a CI, hand-offs and antagonism metrics on held-out scenarios,
    optionally in another world (other robot count, beacon, episode length). A champion with
    co-evolved cues is scored in its own cue layout (``episode_table`` applies it), which the
    JSON reports under ``cues``; the override's beacon position and partitions then have no
    effect, its ``beacon_on`` does. ``source``: the champion, or its run folder."""
    champ = _loaded(source)
    run = with_world(champ.run, **world)
    check_scenarios(run, scenarios, champ.scoring.engine)
    table = _scenario_table(champ, run, scenarios)
    layout = champ.controller.cue_layout(champ.genome)
    cues = {} if layout is None else {"cues": layout}
    return {"run": str(champ.folder), "controller": run.controller, "generation": champ.generation,
            "training_fitness": champ.training_fitness, **summarise(table, run), **cues}


def summarise(table: dict, run: RunConfig) -> dict:
    """The JSON summary of per-scenario metrics ``table`` (arrays [S]) scored in ``run``'s
    world: means with 95 % CIs, the fraction of solved scenarios, and two bucket-brigade
    verdicts (thresholds of ``run.evaluation``): ``bucket_brigade`` on relays (mean relayed
    deliveries and their share of deliveries, docs/decisions.md), and ``handoff_brigade``, the
    rule of SPEC §1.7 on hand-offs of any kind (which churn also passes). One form for
    champions and hand-designed baselines."""
    ev = run.evaluation
    relay = bool(table["relayed"].mean() >= ev.relay_units
                 and table["relay_share"].mean() >= ev.relay_share)
    handoff = bool(table["brigade_ratio"].mean() >= ev.brigade_ratio
                   and table["handoffs"].mean() >= ev.brigade_handoffs)
    return {"scenarios": len(table["fitness"]),
            "world": {"n_robots": run.world.n_robots, "beacon_on": run.world.beacon_on,
                      "timesteps": run.world.timesteps, "handoffs": run.world.handoffs},
            "fitness": mean_ci(table["fitness"]),
            "solved_fraction": float((table["fitness"] > ev.solution_threshold).mean()),
            **{k: mean_ci(table[k]) for k in SUMMARY_METRICS},
            "bucket_brigade": relay, "handoff_brigade": handoff}


def champion_episode(source: str | Path | Champion, scenario: int = 0):
    """(params, trajectory, metrics) of the champion (``source``: it, or its run folder) on
    held-out scenario ``scenario``; the params are the champion's own world (its cue layout
    when cues co-evolve)."""
    champ = _loaded(source)
    check_scenario_index(champ.run, scenario, champ.scoring.engine)
    controller = champ.controller
    params = controller.world(WorldParams.from_config(champ.run.world), champ.genome)
    key = held_out_keys(champ.run, scenario + 1)[scenario]

    def episode(genome, k):
        phenotype = controller.develop(genome)
        return rollout(params, lambda obs, _: controller.act(phenotype, obs), k,
                       controller.behaviour_order(genome), trajectory=True)

    _, metrics, traj = jax.jit(episode)(champ.genome, key)
    return params, to_numpy(traj), {k: np.asarray(v).item() for k, v in metrics.items()}


def render_champion(folder: str | Path, out: str | Path | None = None, scenario: int = 0,
                    every: int = 1) -> dict:
    """The champion's episode as a GIF and a final snapshot PNG with trajectories."""
    folder = Path(folder)
    gif = Path(out) if out else folder / "episode.gif"
    params, traj, metrics = champion_episode(folder, scenario)
    png = write_episode(params, traj, gif, gif.with_suffix(".png"), every)
    return {"gif": str(gif), "png": str(png), "scenario": scenario, **metrics}


def write_episode(params, traj, gif: Path, png: Path, every: int = 1) -> Path:
    """An episode's GIF (every ``every``-th state) and its final snapshot PNG with the
    trajectories, each written to a temporary sibling and renamed over its path (never
    through a link there); returns ``png``."""
    with replaced(gif) as tmp:
        render.render_gif(params, traj, tmp, every=every)
    final = jax.tree_util.tree_map(lambda a: a[-1], traj)
    with replaced(png) as tmp:
        render.render_png(params, final, tmp, trajectories=traj.pos)
    return png
