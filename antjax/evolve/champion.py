"""The champion of a run: evaluated on held-out scenarios and replayed for rendering."""

from __future__ import annotations

import dataclasses
import zipfile
from pathlib import Path

import jax
import numpy as np

from antjax.config import RunConfig
from antjax.engine import memory
from antjax.evolve.evaluate import episode_table
from antjax.evolve.folder import CHAMPION_FILE, config_hash, read_config, replaced
from antjax.evolve.run import open_run
from antjax.evolve.scoring import Scoring
from antjax.stats import mean_ci
from antjax.world import render
from antjax.world.scenarios import held_out_keys as held_out_of_seed
from antjax.world.sim import rollout
from antjax.world.state import WorldParams, to_numpy

# What reading a missing, truncated or otherwise damaged ``champion.npz`` raises.
UNREADABLE = (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile)
SUMMARY_VERSION = 2  # bumped when ``summarise``'s fields change: cached evaluations are redone
SUMMARY_METRICS = ("handoffs", "brigade_ratio", "relayed", "relay_share", "delivered", "removed",
                   "blocked_ratio")
# One compiled program per (controller, world shape): evaluating many champions of a study
# with the same settings traces and compiles once.
jitted_episode_table = jax.jit(episode_table, static_argnums=0,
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
    """The champion from a run folder's newest readable checkpoint (GA, ES or NEAT), or from
    its exported ``champion.npz`` when it has no checkpoint (:func:`export_champion`)."""
    folder = Path(folder)
    r = open_run(folder)
    if not r.store.steps() and (folder / CHAMPION_FILE).exists():
        return _exported(folder, r)
    state = r.load_latest()
    return Champion(folder, r.config, r.algorithm.controller, state.best,
                    int(state.generation), float(state.best_fitness), r.algorithm.scoring)


def _genome_names(genome) -> list[str]:
    return [f"genome{jax.tree_util.keystr(path)}"
            for path, _ in jax.tree_util.tree_flatten_with_path(genome)[0]]


def export_champion(folder: str | Path) -> Path:
    """Write the champion of ``folder``'s newest checkpoint to the folder's ``champion.npz``
    (its genome's arrays by tree path, its generation and training fitness, the run's config
    hash) and return the file. A study keeps it for every finished run, so that a results
    folder without its checkpoints (a few kB a run instead of about 1 MB: one that can be
    committed) still evaluates and replays its champions."""
    champ = load_champion(folder)
    leaves = jax.tree_util.tree_leaves(champ.genome)
    arrays = dict(zip(_genome_names(champ.genome), map(np.asarray, leaves), strict=True))
    path = Path(folder) / CHAMPION_FILE
    with replaced(path) as tmp:
        np.savez_compressed(tmp, **arrays, generation=np.int64(champ.generation),
                            training_fitness=np.float64(champ.training_fitness),
                            config_hash=np.str_(config_hash(champ.run)))
    return path


def exported_generation(folder: str | Path) -> int | None:
    """The generation of the champion in ``folder``'s ``champion.npz`` (None: no such file)."""
    path = Path(folder) / CHAMPION_FILE
    try:
        with np.load(path, allow_pickle=False) as f:
            return int(f["generation"])
    except UNREADABLE:
        return None  # missing or damaged: written again from the checkpoints


def _exported(folder: Path, r) -> Champion:
    """The champion of ``folder``'s ``champion.npz``, read against the run's genome structure
    (and, for fixed-shape genomes, its shapes and dtypes): a file of another run or config is
    refused by name."""
    path = folder / CHAMPION_FILE
    like = r.algorithm.best_like()
    names = _genome_names(like)
    try:
        with np.load(path, allow_pickle=False) as f:
            data = {k: f[k] for k in f.files}
    except UNREADABLE as err:
        raise ValueError(f"{path} cannot be read ({err!r}); evolve the run again") from None
    missing = [n for n in [*names, "generation", "training_fitness", "config_hash"]
               if n not in data]
    if missing:
        raise ValueError(f"{path} is not this run's champion: it lacks {', '.join(missing)}")
    if str(data["config_hash"]) != config_hash(read_config(folder)):
        raise ValueError(f"{path} was written for another config than {folder}/config.toml")
    for name, want in zip(names, jax.tree_util.tree_leaves(like), strict=True):
        shape = getattr(want, "shape", None)
        if shape is not None and (data[name].shape, data[name].dtype) != (shape, want.dtype):
            raise ValueError(f"{path}: {name} is {data[name].dtype}{list(data[name].shape)}, "
                             f"this run's genome has {want.dtype}{list(shape)}")
    genome = jax.tree_util.tree_unflatten(jax.tree_util.tree_structure(like),
                                          [jax.numpy.asarray(data[n]) for n in names])
    return Champion(folder, r.config, r.algorithm.controller, genome, int(data["generation"]),
                    float(data["training_fitness"]), r.algorithm.scoring)


def _scenario_table(champ: Champion, run: RunConfig, scenarios: int | None) -> dict:
    params = WorldParams.from_config(run.world)
    table = jitted_episode_table(champ.controller, params, champ.genome,
                                 held_out_keys(run, scenarios), engine=champ.scoring.engine,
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
                      "timesteps": run.world.timesteps, "handoffs": run.world.handoffs,
                      "relays": run.world.relays, "relay_ring": run.world.relay_ring},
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
