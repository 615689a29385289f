"""The paper's experiments (SPEC §5) as functions of a :class:`Study`.

Each experiment evolves (or resumes) the run folders it needs, evaluates their champions on
held-out scenarios, and returns a JSON-able result; ``figures.FIGURES[name](result)`` draws it
(``antjax.experiments.figures``: all matplotlib lives there). Means
over seeds come with 95 % Student-t intervals (one value per run: its champion's mean
held-out fitness), proportions over runs with 95 % Wilson intervals.

Conditions and the paper's reference values:

* ``fig5`` density — 1, 2, 4, 8, 16 robots, resources fixed: best fitness per generation and
  the optimal density (paper Fig. 5).
* ``fig7`` solutions — the probability that a run finds a solution (best training fitness >
  ``evaluation.solution_threshold``, SPEC §1.7) per method: ANT with basis behaviours, ANT
  with primitives and an evolved order, FC, PC, NEAT, OpenAI-ES over FC, all with the study's
  budget (paper Fig. 7). Its published CPU numbers use the scale ``fig7-cpu``.
* ``fig8`` scalability — champions evolved with n robots, and by hybrid training on 1 and
  n_max robots together, each evaluated with 1..16 robots (paper Fig. 8).
* ``fig9`` bucket brigades — the fraction of runs whose champion is a bucket-brigade
  solution (SPEC §1.7) per robot count (paper Fig. 9).
* ``fig10`` beacon — beacon on / off × long (300) / short (100) episodes (paper Fig. 10).
* ``table3`` templates — 1, 4, 16 partitions with 4 robots (paper: 71 ± 3, 59 ± 3, 49 ± 3 %).
* ``fig6`` snapshots — a 4-robot champion's episode at chosen timesteps, hand-offs marked.
* ``cues`` — fixed cues vs cues co-evolved with the controller (beacon position, partition
  lines), long and short episodes.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import jax
import numpy as np

from antjax.evolve import champion as champions
from antjax.experiments.common import write_json
from antjax.experiments.figures import FIGURES, HYBRID
from antjax.experiments.study import Study, curve_summary
from antjax.stats import mean_ci, wilson
from antjax.world import render
from antjax.world.events import handoff_events

ROBOTS = (1, 2, 4, 8, 16)
TEAM = 4  # robots of the single-count experiments (Table 3, Fig. 6, Fig. 10, cues)
LONG, SHORT = 300, 100
PARTITIONS = (1, 4, 16)
PAPER_TABLE3 = {1: (71, 3), 4: (59, 3), 16: (49, 3)}  # fitness %, mean ± spread
METHODS = {  # Fig. 7: every method on the same world, budget and training scenarios
    "ANT basis": ["controller=ant", "world.behaviours=basis"],
    "ANT primitives": ["controller=ant", "world.behaviours=primitives"],
    "FC": ["controller=fc"],
    "PC": ["controller=pc"],
    "NEAT": ["controller=neat"],
    "ES (FC)": ["controller=fc", "algorithm=es"],
}


def _robots(n: int) -> list[str]:
    return [f"world.n_robots={n}"]


def _hybrid() -> list[str]:
    return [f"world.n_robots={max(ROBOTS)}",
            f"evaluation.robot_counts=[{min(ROBOTS)}, {max(ROBOTS)}]"]


def _held_out(study: Study, folders, **world) -> list[dict]:
    return [study.evaluate(f, **world) for f in folders]


def _condition(study: Study, overrides: list[str]) -> dict:
    """Run a condition; its curves, and its champions' held-out fitness and antagonism."""
    folders = study.runs(overrides)
    evals = _held_out(study, folders)
    return _summary(study, folders, evals)


def _summary(study: Study, folders: list[Path], evals: list[dict]) -> dict:
    """Means over runs (95 % t-intervals) of the champions' held-out metrics, the training
    curves, and how many champions are bucket-brigade solutions."""
    per_run = {k: [e[k]["mean"] for e in evals]
               for k in ("fitness", "handoffs", "brigade_ratio", "removed", "blocked_ratio")}
    curves = study.curves(folders)
    return {"folders": [str(f) for f in folders],
            "curve": curve_summary(curves),
            "final_training_best": mean_ci(curves[:, -1]),
            **{k: mean_ci(v) for k, v in per_run.items()},
            "fitness_per_run": per_run["fitness"],
            "bucket_brigade_runs": int(sum(e["bucket_brigade"] for e in evals))}


def density(study: Study) -> dict:
    """Fig. 5: best fitness per generation for each robot count; the optimal density."""
    by_n = {str(n): _condition(study, _robots(n)) for n in ROBOTS}
    best = max(by_n, key=lambda n: by_n[n]["fitness"]["mean"])
    return {"robots": list(ROBOTS), "conditions": by_n, "optimal_robots": int(best)}


def solved_summary(curves: np.ndarray, threshold: float) -> dict:
    """Fig. 7 per method, from the runs' best-fitness curves [runs, generations + 1]: how many
    runs reached a solution (best fitness > ``threshold``), with a 95 % Wilson interval, and
    the best-so-far curve's mean and spread over runs."""
    finals = np.array([c.max() for c in curves])
    solved = int((finals > threshold).sum())
    stacked = np.stack([np.maximum.accumulate(c) for c in curves])
    return {"runs": len(curves), "solved": solved,
            "solved_fraction": solved / len(curves),
            "solved_ci95": list(wilson(solved, len(curves))),
            "final_best_mean": float(finals.mean()), "final_best": finals.tolist(),
            "curve_mean": stacked.mean(0).tolist(), "curve_std": stacked.std(0).tolist()}


def solutions(study: Study) -> dict:
    """Fig. 7: probability of a solution per method, every method with the study's budget
    (population, generations, training scenarios: the same number of episode evaluations)."""
    threshold = study.base.evaluation.solution_threshold
    out = {}
    for name, overrides in METHODS.items():
        out[name] = solved_summary(study.curves(study.runs(overrides), "best_fitness"),
                                   threshold)
        if study.progress is not None:
            print(f"{name:15s} solved {out[name]['solved']}/{out[name]['runs']}  "
                  f"final best {out[name]['final_best_mean']:.3f}", file=study.progress,
                  flush=True)
    return {"methods": out, "solution_threshold": threshold}


def scalability(study: Study) -> dict:
    """Fig. 8: champions trained with n robots (and hybrid 1 + n_max) evaluated with 1..16."""
    trained = {**{str(n): _robots(n) for n in ROBOTS},
               f"{HYBRID} {min(ROBOTS)}+{max(ROBOTS)}": _hybrid()}
    table = {}
    for label, overrides in trained.items():
        folders = study.runs(overrides)
        table[label] = {str(m): mean_ci([e["fitness"]["mean"]
                                         for e in _held_out(study, folders, n_robots=m)])
                        for m in ROBOTS}
    return {"robots": list(ROBOTS), "trained": table}


def brigades(study: Study) -> dict:
    """Fig. 9: probability that a run's champion is a bucket-brigade solution, per robots."""
    out = {}
    for n in ROBOTS:
        c = _condition(study, _robots(n))
        k, runs = c["bucket_brigade_runs"], len(c["folders"])
        out[str(n)] = {"brigade_runs": k, "runs": runs, "probability": k / runs,
                       "ci95": list(wilson(k, runs)), "handoffs": c["handoffs"],
                       "brigade_ratio": c["brigade_ratio"]}
    return {"robots": list(ROBOTS), "conditions": out,
            "thresholds": {"brigade_ratio": study.base.evaluation.brigade_ratio,
                           "handoffs": study.base.evaluation.brigade_handoffs}}


def beacon(study: Study) -> dict:
    """Fig. 10: beacon on / off for long and short episodes (4 robots)."""
    out = {}
    for on, t in itertools.product((True, False), (LONG, SHORT)):
        key = f"beacon {'on' if on else 'off'}, T={t}"
        out[key] = _condition(study, [f"world.beacon_on={str(on).lower()}", f"world.timesteps={t}",
                                      *_robots(TEAM)]) | {"beacon_on": on, "timesteps": t}
    return {"conditions": out}


def templates(study: Study) -> dict:
    """Table 3: template partitions 1, 4, 16 with 4 robots, held-out fitness in %."""
    out = {}
    for p in PARTITIONS:
        c = _condition(study, [f"world.partitions={p}", *_robots(TEAM)])
        f = c["fitness"]
        out[str(p)] = c | {"fitness_percent": {"mean": 100 * f["mean"],
                                               "ci95": [100 * v for v in f["ci95"]]},
                           "paper_percent": PAPER_TABLE3[p]}
    rows = ["| partitions | this project (%) | paper (%) |", "|---|---|---|"]
    for p in PARTITIONS:
        m, (lo, hi) = out[str(p)]["fitness_percent"]["mean"], out[str(p)]["fitness_percent"]["ci95"]
        rows.append(f"| {p} | {m:.0f} [{lo:.0f}, {hi:.0f}] | {PAPER_TABLE3[p][0]} ± "
                    f"{PAPER_TABLE3[p][1]} |")
    return {"conditions": out, "markdown": "\n".join(rows)}


def snapshots(study: Study, candidates: int = 20) -> dict:
    """Fig. 6: the best 4-robot champion's held-out episode with the most hand-offs, as
    snapshots at 0, T/6, T/2 and T with trajectories and hand-off cells marked."""
    folders = study.runs(_robots(TEAM))
    evals = _held_out(study, folders)
    folder = folders[int(np.argmax([e["fitness"]["mean"] for e in evals]))]
    champ = champions.load_champion(folder)
    table = champions.scenario_table(champ, candidates)
    score = table["handoffs"] * 1000.0 + table["fitness"]  # most hand-offs, then fitness
    scenario = int(np.argmax(score))
    params, traj, metrics = champions.champion_episode(champ, scenario)
    events = handoff_events(params, traj)
    t = params.timesteps
    steps = [0, t // 6, t // 2, t]
    png = study.out / "fig6.png"
    render.snapshot_grid(params, traj, steps, png, marks=[(e["t"], e["x"], e["y"])
                                                          for e in events])
    gif = render.render_gif(params, traj, study.out / "fig6.gif", every=2)
    return {"run": str(folder), "scenario": scenario, "timesteps": steps, "metrics": metrics,
            "handoff_events": events, "png": str(png), "gif": str(gif)}


def cues(study: Study) -> dict:
    """Fixed cues vs co-evolved cues (beacon position and partition lines in the genome),
    for long and short episodes; the champions' evolved layouts."""
    out = {}
    for evolve, t in itertools.product((False, True), (LONG, SHORT)):
        key = f"{'co-evolved' if evolve else 'fixed'} cues, T={t}"
        folders = study.runs([f"world.timesteps={t}", *_robots(TEAM)]
                             + (["cues.evolve=true"] if evolve else []))
        evals = _held_out(study, folders)
        out[key] = _summary(study, folders, evals) | {
            "evolved": evolve, "timesteps": t,
            "layouts": [e["cues"] for e in evals] if evolve else None}
    w = study.base.world
    return {"conditions": out, "grid": [w.width, w.height],
            "dump": [*w.dump_origin, w.dump_size]}


EXPERIMENTS = {"fig5": density, "fig7": solutions, "fig8": scalability, "fig9": brigades,
               "fig10": beacon, "table3": templates, "fig6": snapshots, "cues": cues}


def run_experiment(name: str, study: Study) -> dict:
    """Run one experiment; writes OUT/NAME.json and OUT/NAME.png (Fig. 6 writes its own)."""
    if name not in EXPERIMENTS:
        raise ValueError(f"experiment {name!r} is not known: choose from {sorted(EXPERIMENTS)}")
    result = EXPERIMENTS[name](study) | {"scale": study.scale_name, "seeds": study.seeds,
                                         "generations": study.scale.generations,
                                         "held_out": study.scale.held_out,
                                         "device": jax.devices()[0].platform}
    write_json(study.out / f"{name}.json", result)
    if name in FIGURES:
        FIGURES[name](result).savefig(study.out / f"{name}.png", dpi=110)
    return result
