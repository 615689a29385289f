"""A study: many conditions × seeds of ordinary run folders, shared between experiments.

Every run of an experiment is a plain ``antjax evolve`` run folder under
``OUT/runs/<condition>/seed-<k>``, where ``<condition>`` names the config values that differ
from the base config at the study's scale (``base`` when none do; study-wide ``--set`` values
are part of the name, so such a study never reuses the default one's runs). Two experiments
that need the same condition — Fig. 5's 4-robot runs are Table 3's one-partition runs and
Fig. 10's beacon-on long-episode runs — therefore share the same folders and evolve them
once. Rerunning a study
resumes unfinished runs from their checkpoints and skips finished ones; champion evaluations
on held-out scenarios are cached in each run folder (``evaluations.json``), keyed by the
evaluation settings and the champion's generation.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from antjax.config import RunConfig, load_run
from antjax.evolve import champion as champions
from antjax.evolve import folder as run_folder
from antjax.evolve.baseline import evaluate_baseline
from antjax.evolve.folder import NOT_IDENTITY, Busy
from antjax.experiments.common import run_or_resume
from antjax.provenance import recorded_bits
from antjax.stats import t95


def robot_steps(config: RunConfig) -> int:
    """Robot-steps one generation of a run of ``config`` simulates: P × S × T × its robots
    (every count of hybrid training) — what a generation's time is proportional to on the
    native engine (docs/performance.md)."""
    robots = sum(config.evaluation.robot_counts) or config.world.n_robots
    return config.ga.population * config.evaluation.scenarios * config.world.timesteps * robots


def generation_seconds(folder: Path) -> float:
    """A run's generation time: the median of the wall-clock seconds its generations logged
    (``seconds`` of metrics.jsonl) times their number — the median, so that a run paused or
    stopped mid-generation counts its typical generation, not the pause."""
    seconds = run_folder.read_metrics(folder)["seconds"]
    return float(np.median(seconds) * len(seconds)) if len(seconds) else 0.0


def remaining(status: dict[str, dict]) -> dict:
    """The generation time a study still needs, estimated from ``Study.status`` (folder →
    its status): each kind's seconds per robot-step over its finished runs, times the
    robot-steps its conditions have left; a kind with no finished run at the mean rate of
    those that have (``unmeasured``). One process's seconds: with W workers the wall-clock
    time is about 1/W of it. None without any finished run."""
    spent: dict[str, list[float]] = {}
    for s in status.values():
        acc = spent.setdefault(s["kind"], [0.0, 0.0])
        acc[0] += s["seconds"]
        acc[1] += s["finished"] * s["robot_steps"]
    rates = {kind: secs / steps for kind, (secs, steps) in spent.items() if steps > 0}
    if not rates:
        return {"seconds": None, "rates": {}, "unmeasured": sorted(spent)}
    fallback = float(np.mean(list(rates.values())))
    left = sum(s["left"] * s["robot_steps"] * rates.get(s["kind"], fallback)
               for s in status.values())
    return {"seconds": float(left), "rates": rates,
            "unmeasured": sorted(k for k in spent if k not in rates)}


@dataclass(frozen=True)
class Scale:
    """How big a study is: seeds per condition, generations, config overrides on top of the
    base config, and held-out scenarios per champion evaluation."""

    seeds: int
    generations: int
    overrides: tuple[str, ...]
    held_out: int
    experiment_seeds: tuple[tuple[str, int], ...] = ()  # (experiment, seeds): not ``seeds``

    def seeds_for(self, experiment: str) -> int:
        """Independent runs per condition of ``experiment`` at this scale."""
        return dict(self.experiment_seeds).get(experiment, self.seeds)


SCALES = {
    # The paper's generation (P 100, 100 scenarios, 300 steps) for 200 generations
    # (configs/paper.toml; the paper gives no generation count), with 5 seeds: with the
    # native engine about an hour of this 2-core CPU per experiment (docs/results.md).
    # Folder names do not depend on the scale, so the paper scale in the same output folder
    # reuses these runs as its first five seeds.
    "cpu": Scale(seeds=5, generations=200, held_out=1000, overrides=()),
    # The paper's budget (configs/paper.toml: P 100, 100 scenarios, 300 steps); a GPU job.
    "paper": Scale(seeds=10, generations=200, held_out=1000, overrides=()),
    # Issue 25's seeds at the cpu scale's generation: 10 per condition, 20 for the cheap
    # experiments; the same folders, so it reuses the cpu scale's runs as its first seeds
    # (committed as they finish in the repository's results/, docs/decisions.md).
    "cpu20": Scale(seeds=10, generations=200, held_out=1000, overrides=(),
                   experiment_seeds=(("fig5", 20), ("fig7", 20), ("fig10", 20),
                                     ("table3", 20), ("cues", 20))),
}


# The study folder's record of the recorded bits (antjax.provenance) its runs were made with.
BITS_FILE = "bits.json"


def check_bits(out: Path, bits: str | None, write: bool) -> None:
    """Refuse a study folder whose runs were made by code with other recorded bits (its
    ``bits.json``): a study never mixes code versions that give different runs. ``write``:
    record ours when the folder has none yet (the study is about to evolve into it)."""
    path = out / BITS_FILE
    if bits is None:
        return  # no golden files to compare: an installed antjax without its tests
    if path.exists():
        theirs = json.loads(path.read_text()).get("recorded_bits")
        if theirs != bits:
            raise ValueError(f"{out} holds runs made by code whose recorded bits ({path}: "
                             f"{str(theirs)[:12]}…) differ from this code's ({bits[:12]}…, "
                             "tests/golden): a study must not mix code versions; use another "
                             "--out, or rerun its runs")
    elif write:
        out.mkdir(parents=True, exist_ok=True)
        run_folder.replace_text(path, json.dumps({"recorded_bits": bits}, indent=1) + "\n")


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out |= _flat(v, f"{prefix}{k}.")
        else:
            out[prefix + k] = v
    return out


def _value(v) -> str:
    if isinstance(v, list):  # no brackets: checkpoints under such a path cannot be read
        return "+".join(_value(x) for x in v) or "none"
    return json.dumps(v).strip('"')


def condition_name(run: RunConfig, base: RunConfig) -> str:
    """Folder name of a condition: its config values that differ from ``base`` (the seed and
    what does not change a run's results, ``folder.NOT_IDENTITY``, excluded), e.g.
    ``world.n_robots=8`` or ``evaluation.robot_counts=1+16``; ``base`` when none differ.
    A run's length is named although it is not part of its identity (a run resumed to more
    generations is the same run): a longer condition's champion is not the one a shorter
    experiment reads, so the two never share a folder."""
    a, b = _flat(run.to_dict()), _flat(base.to_dict())
    skip = ({"seed"} | {f"{section}.{k}" for section, keys in NOT_IDENTITY.items()
                        for k in keys}) - {"ga.generations"}
    diff = [f"{k}={_value(v)}" for k, v in sorted(a.items()) if k not in skip and b.get(k) != v]
    return "__".join(diff) or "base"


def curve_summary(curves: np.ndarray) -> dict:
    """Per-generation mean and 95 % t-interval across runs of curves [runs, generations]."""
    curves = np.asarray(curves, np.float64)
    mean = curves.mean(0)
    if len(curves) < 2:
        return {"mean": mean.tolist(), "ci95_half": [float("nan")] * len(mean)}
    half = t95(len(curves) - 1) * curves.std(0, ddof=1) / np.sqrt(len(curves))
    return {"mean": mean.tolist(), "ci95_half": half.tolist()}


class Study:
    """Conditions of one study (same base config, scale and output folder)."""

    def __init__(self, out: str | Path, scale: str | Scale = "cpu",
                 config: str | None = "configs/paper.toml", seeds: int | None = None,
                 overrides: tuple[str, ...] = (), progress=sys.stderr, client=None):
        if isinstance(scale, str) and scale not in SCALES:
            raise ValueError(f"scale = {scale!r} is not allowed: must be one of {sorted(SCALES)}")
        if seeds is not None and seeds < 1:
            raise ValueError(f"seeds = {seeds} is not allowed: must be >= 1")
        self.out = Path(out)
        self.scale_name = scale if isinstance(scale, str) else "custom"
        self.scale = SCALES[scale] if isinstance(scale, str) else scale
        self.config_path, self.progress = config, progress
        self.client = client  # a Dask client (``cluster.connect``): runs become its tasks
        self._asked_seeds = seeds  # --seeds: every experiment's, over the scale's own
        self.seeds = seeds or self.scale.seeds
        # Folder names are relative to the scale's base config, not to the study's overrides,
        # so a study with e.g. world.behaviours=primitives never collides with the default one.
        # The scale's length first: a condition (or --set) may ask for other generations.
        scale = (f"ga.generations={self.scale.generations}", *self.scale.overrides)
        self.names_base = load_run(config, list(scale))
        self.overrides = (*scale, *overrides)
        self.base = self.config([])
        self._champions: dict[tuple[Path, int], champions.Champion] = {}
        self.bits = recorded_bits()
        check_bits(self.out, self.bits, write=False)

    def for_experiment(self, name: str) -> Study:
        """This study with experiment ``name``'s seeds (``seeds`` when the study was given
        them, else the scale's for ``name``), sharing the champions loaded so far."""
        view = copy.copy(self)
        view.seeds = self._asked_seeds or self.scale.seeds_for(name)
        return view

    def config(self, overrides: list[str], seed: int = 0) -> RunConfig:
        """The resolved config of a condition (scale and study overrides, then the
        condition's)."""
        return load_run(self.config_path, self._overrides(overrides, seed))

    def _overrides(self, overrides: list[str], seed: int) -> list[str]:
        return [*self.overrides, *overrides, f"seed={seed}"]

    def generations(self, overrides: list[str]) -> int:
        """How many generations a condition's runs evolve: the scale's, unless the condition
        (or the study's overrides) set ``ga.generations``."""
        return self.config(overrides).ga.generations

    def folder(self, overrides: list[str], seed: int) -> Path:
        """Run folder of one seed of a condition."""
        name = condition_name(self.config(overrides, seed), self.names_base)
        return self.out / "runs" / name / f"seed-{seed}"

    def runs(self, overrides: list[str]) -> list[Path]:
        """Evolve (or resume, or skip when done) every seed of a condition; its folders.
        Seeds another process is evolving are left for later, so processes that share a
        condition work on different seeds at once."""
        for seed in self._free_seeds_evolved(overrides):
            self._run(overrides, seed, wait=True)
        return [self.folder(overrides, seed) for seed in range(self.seeds)]

    def evolve(self, conditions: list[list[str]]) -> None:
        """Evolve every seed of every condition that no other process is evolving, without
        waiting. An experiment first calls this on all its conditions (``Experiment.conditions``),
        so that two processes sharing it wait for each other only at its very end, not at the
        end of every condition (where one would idle for up to a whole run). With a Dask
        ``client``, every run (each folder once) is a task of its cluster instead."""
        check_bits(self.out, self.bits, write=True)
        if self.client is None:
            for overrides in conditions:
                self._free_seeds_evolved(overrides)
            return
        from antjax.experiments import cluster

        jobs = {}
        for overrides in conditions:
            for seed in range(self.seeds):
                folder = self.folder(overrides, seed)
                jobs.setdefault(folder, (self.config_path, self._overrides(overrides, seed),
                                         folder, self.generations(overrides)))
        cluster.evolve_on(self.client, list(jobs.values()), self.progress)

    def status(self, conditions: list[list[str]]) -> dict[str, dict]:
        """How far the study's runs are, read from their folders (nothing is evolved or
        written): per condition folder (each once), its finished runs (all generations and an
        exported champion), the runs started but not finished, the seeds asked for; and what
        ``remaining`` estimates from: its controller and trainer (``kind``), the robot-steps
        of one run (``robot_steps``), the runs' worth of generations still to evolve
        (``left``) and the generation seconds of the finished runs (``seconds``)."""
        out: dict[str, dict] = {}
        for overrides in conditions:
            folders = [self.folder(overrides, seed) for seed in range(self.seeds)]
            name = folders[0].parent.name
            if name in out:
                continue
            generations = self.generations(overrides)
            runs = [run_folder.is_run(f) for f in folders]
            logged = [run_folder.last_generation(f) + 1 if run else 0  # generations logged
                      for f, run in zip(folders, runs, strict=True)]
            finished = [n > generations and champions.exported_generation(f) is not None
                        for f, n in zip(folders, logged, strict=True)]
            config, started = self.config(overrides), sum(runs)
            out[name] = {
                "finished": sum(finished), "started": started - sum(finished),
                "seeds": self.seeds, "kind": f"{config.controller} ({config.trainer})",
                "robot_steps": robot_steps(config) * (generations + 1),
                "left": sum(0.0 if done else 1 - min(n, generations + 1) / (generations + 1)
                            for done, n in zip(finished, logged, strict=True)),
                "seconds": sum(generation_seconds(f) for f, done in zip(folders, finished,
                                                                        strict=True) if done)}
        return out

    def _free_seeds_evolved(self, overrides: list[str]) -> list[int]:
        """Evolve the seeds of a condition that no other process holds; the busy ones."""
        busy = []
        for seed in range(self.seeds):
            try:
                self._run(overrides, seed, wait=False)
            except Busy:
                busy.append(seed)
        return busy

    def _run(self, overrides: list[str], seed: int, wait: bool) -> None:
        check_bits(self.out, self.bits, write=True)
        folder = self.folder(overrides, seed)
        if self.progress is not None:
            print(f"== {folder}", file=self.progress, flush=True)
        run_or_resume(self.config_path, self._overrides(overrides, seed), folder,
                      self.generations(overrides), progress=self.progress, wait=wait)

    @staticmethod
    def curves(folders: list[Path], column: str = "best_ever_fitness") -> np.ndarray:
        """float64[runs, generations + 1]: one metrics column of each run."""
        return np.stack([run_folder.read_metrics(f)[column] for f in folders])

    def champion(self, folder: Path, generation: int) -> champions.Champion:
        """The champion of ``folder`` at ``generation``, loaded from its checkpoint once per
        study (Fig. 8 evaluates each champion with five robot counts)."""
        key = (Path(folder), generation)
        if key not in self._champions:
            self._champions[key] = champions.load_champion(folder)
        return self._champions[key]

    def evaluate(self, folder: Path, **world) -> dict:
        """The champion of ``folder`` on the study's held-out scenarios, optionally in another
        world (``n_robots``, ``beacon_on``, ``timesteps``); cached in the run folder."""
        generation = run_folder.last_generation(folder)
        key = {"scenarios": self.scale.held_out, "generation": generation,
               "summary": champions.SUMMARY_VERSION,
               **{k: v for k, v in sorted(world.items()) if v is not None}}
        return run_folder.cached_evaluation(folder, key, lambda: champions.evaluate_champion(
            self.champion(folder, generation), self.scale.held_out, **world))

    def baseline(self, name: str, overrides: list[str], seed: int, **world) -> dict:
        """Hand-designed controller ``name`` (``antjax baseline``) on the held-out scenarios
        of seed ``seed`` of a condition — the scenarios that seed's champion is scored on, so
        the two pair exactly — optionally in another world; cached under
        ``OUT/baselines/<scope>/seed-<k>``, where the scope names only what a baseline
        depends on (the world and the evaluation's rules), so conditions that differ in the
        controller, the GA or the cues share their baselines."""
        run = self.config(overrides, seed)
        scope = dataclasses.replace(RunConfig(), world=run.world, evaluation=run.evaluation)
        names_scope = dataclasses.replace(RunConfig(), world=self.names_base.world,
                                          evaluation=self.names_base.evaluation)
        cache = self.out / "baselines" / condition_name(scope, names_scope) / f"seed-{seed}"
        cache.mkdir(parents=True, exist_ok=True)
        key = {"baseline": name, "scenarios": self.scale.held_out,
               "summary": champions.SUMMARY_VERSION,
               **{k: v for k, v in sorted(world.items()) if v is not None}}
        return run_folder.cached_evaluation(cache, key, lambda: evaluate_baseline(
            name, run, self.scale.held_out, **world))
