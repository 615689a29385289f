"""Fig. 7, the probability of a solution per method: ANT with basis behaviours, ANT with
primitives and an evolved order, FC, PC, NEAT and OpenAI-ES over FC, all with the study's
budget, compared seed by seed.

A run counts as solved when its champion's held-out fitness exceeds
``evaluation.solution_threshold`` (SPEC §1.7).
"""

from __future__ import annotations

import math

import numpy as np

from antjax.experiments import figures
from antjax.experiments.experiment import Experiment
from antjax.experiments.paper import settings
from antjax.experiments.study import Study
from antjax.experiments.summaries import (
    DESIGNER,
    all_baselines,
    baseline_summary,
    held_out,
    paired_lists,
    plateau,
    versus_baselines,
)
from antjax.experiments.tables import ci, num, pair, rising, vs, wilson_cell
from antjax.experiments.verdicts import (
    CONTRADICTED,
    INCONCLUSIVE,
    REPRODUCED,
    all_of,
    claims,
    order_verdict,
    proportion_verdict,
)
from antjax.stats import mean_ci, wilson

METHODS = {  # every method on the same world, budget and training scenarios
    "ANT basis": ["controller=ant", "world.behaviours=basis"],
    "ANT primitives": ["controller=ant", *settings.PRIMITIVES],
    "FC": ["controller=fc"],
    "PC": ["controller=pc"],
    "NEAT": ["controller=neat"],
    "ES (FC)": ["controller=fc", "algorithm=es"],
}
NOT_IN_PAPER = ("ES (FC)",)  # methods of ours: shown, but no claim of the paper on them


def conditions(study: Study) -> list[list[str]]:
    """Every condition the experiment evolves: one per method."""
    return list(METHODS.values())


def solved_summary(curves: np.ndarray, threshold: float) -> dict:
    """A method's runs, from their best-fitness curves [runs, generations + 1]: how many
    reached a solution on their training scenarios (best fitness > ``threshold``), with a
    95 % Wilson interval, and the best-so-far curve's mean and spread over runs."""
    finals = np.array([c.max() for c in curves])
    solved = int((finals > threshold).sum())
    stacked = np.stack([np.maximum.accumulate(c) for c in curves])
    return {"runs": len(curves), "solved": solved,
            "solved_fraction": solved / len(curves),
            "solved_ci95": list(wilson(solved, len(curves))),
            "final_best_mean": float(finals.mean()), "final_best": finals.tolist(),
            "curve_mean": stacked.mean(0).tolist(), "curve_std": stacked.std(0).tolist()}


def run(study: Study) -> dict:
    """The probability of a solution per method, every method with the study's budget
    (population, generations, training scenarios: the same number of episode evaluations).
    A run counts as solved when its champion's mean fitness on the held-out scenarios exceeds
    ``evaluation.solution_threshold`` (the training-scenario count is kept for reference).
    Champions of the same seed are scored on the same held-out scenarios, so methods are also
    compared seed by seed: ``wins[a][b]`` runs in which a's champion beat b's, and
    ``paired[a][b]`` the paired a − b; ``vs_designer`` and ``vs_greedy`` per method likewise."""
    threshold = study.base.evaluation.solution_threshold
    baselines = all_baselines(study, [])
    out = {}
    for name, overrides in METHODS.items():
        folders = study.runs(overrides)
        fitness = [e["fitness"]["mean"] for e in held_out(study, folders)]
        solved = int(sum(f > threshold for f in fitness))
        out[name] = solved_summary(study.curves(folders, "best_fitness"), threshold) | {
            "plateau": plateau(study.curves(folders)),
            "held_out_fitness": mean_ci(fitness), "held_out_per_run": fitness,
            "held_out_solved": solved, "held_out_solved_fraction": solved / len(folders),
            "held_out_solved_ci95": list(wilson(solved, len(folders))),
            **versus_baselines(fitness, baselines),
            "in_paper": name not in NOT_IN_PAPER, "folders": [str(f) for f in folders]}
        if study.progress is not None:
            print(f"{name:15s} solved {solved}/{len(folders)} held out "
                  f"({out[name]['solved']} on training scenarios)  held-out fitness "
                  f"{out[name]['held_out_fitness']['mean']:.3f}", file=study.progress, flush=True)
    per_run = {name: m["held_out_per_run"] for name, m in out.items()}
    return {"methods": out, "solution_threshold": threshold,
            "designer": baselines["designer"]["fitness"], "greedy": baselines["greedy"]["fitness"],
            "wins": {a: {b: int(sum(x > y for x, y in zip(per_run[a], per_run[b], strict=True)))
                         for b in per_run if b != a} for a in per_run},
            "paired": {a: {b: paired_lists(per_run[a], per_run[b]) for b in per_run if b != a}
                       for a in per_run}}


def add_designer_scores(result: dict, study: Study) -> None:
    """The designer's scores into a result made before the designer existed: its fitness
    and every method's champions paired with it."""
    designer = baseline_summary(study, DESIGNER, [])
    result[DESIGNER] = designer["fitness"]
    for m in result["methods"].values():
        m["vs_designer"] = paired_lists(m["held_out_per_run"], designer["per_run"]["fitness"])


def figure(r: dict) -> figures.Figure:
    """The probability of a solution per method on held-out scenarios (Wilson CI); the
    champions' held-out fitness per method (mean, 95 % CI, and each run, seeds joined by
    lines) with the greedy baseline's level; the mean best-so-far training curve of each
    method."""
    fig, (bars, held, curves) = figures.panels(3, 5.5)
    methods = r["methods"]
    names = list(methods)
    figures.bars(bars, names, [{"mean": m["held_out_solved_fraction"],
                                "ci95": m["held_out_solved_ci95"]} for m in methods.values()],
                 f"P(solution: held-out fitness > {r['solution_threshold']})",
                 "probability of a solution (95 % Wilson CI)")
    bars.set(ylim=(0, 1))
    bars.tick_params(axis="x", rotation=30)
    xs = np.arange(len(names))
    runs = np.array([m["held_out_per_run"] for m in methods.values()])  # [methods, seeds]
    held.plot(xs, runs, color="#bbbbbb", linewidth=0.8, marker=".", zorder=1)
    figures.errorbars(held, xs, [m["held_out_fitness"] for m in methods.values()],
                      color="#3f6fd8", linestyle="none", zorder=2,
                      label="mean (95 % CI); grey: each seed")
    for name in ("designer", "greedy"):
        if name in r:
            held.axhline(r[name]["mean"], label=f"{name} (baseline)",
                         **figures.BASELINE_STYLE[name])
    held.set(xticks=xs, xticklabels=names, ylim=(0, 1), ylabel="champion fitness, held out",
             title="held-out fitness, seed by seed")
    held.tick_params(axis="x", rotation=30)
    held.legend(fontsize=7)
    for n in names:
        m = np.array(methods[n]["curve_mean"])
        curves.plot(np.arange(len(m)), m, label=n)
    curves.axhline(r["greedy"]["mean"], label="greedy (baseline, held out)",
                   **figures.BASELINE_STYLE["greedy"])
    curves.set(xlabel="generation", ylabel="best training fitness (mean over runs)",
               ylim=(0, 1), title="best fitness so far")
    curves.legend(fontsize=8)
    return fig


def section(r: dict) -> list[str]:
    """Solutions per method on held-out and training scenarios, held-out fitness, the
    methods seed by seed (wins, paired differences) and the paper's claims about them."""
    methods = r["methods"]
    table = ["| method | solved on held-out scenarios [95 % Wilson] | solved on training "
             "scenarios | held-out fitness [95 % CI] | per run | best run | vs designer (paired) "
             "| vs greedy (paired) | still rising at the end? |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name, m in methods.items():
        runs = ", ".join(num(v) for v in m["held_out_per_run"])
        held = wilson_cell(m["held_out_solved"], m["runs"], m["held_out_solved_ci95"])
        table.append(f"| {name} | {held} | {m['solved']}/{m['runs']} | "
                     f"{ci(m['held_out_fitness'])} | {runs} | {num(max(m['held_out_per_run']))}"
                     f" | {vs(m, 'designer')} | {vs(m, 'greedy')} | {rising(m)} |")
    names = list(methods)
    wins = [f"Seed by seed (the same held-out scenarios): in how many of the "
            f"{methods[names[0]]['runs']} runs the row's champion beat the column's.", "",
            "| beat → | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    wins += [f"| {a} | " + " | ".join("—" if a == b else str(r["wins"][a][b]) for b in names)
             + " |" for a in names]
    return table + [""] + wins + [""] + claims(_method_claims(r))


def _method_claims(r: dict) -> list[tuple]:
    """The paper's claims on its own methods: ANT (with primitives most) beats the
    conventional networks; FC is the worst and finds no solution."""
    methods = {k: m for k, m in r["methods"].items() if m.get("in_paper", True)}
    solved = {k: m["held_out_solved"] for k, m in methods.items()}
    fitness = {k: m["held_out_fitness"]["mean"] for k, m in methods.items()}
    best, most = max(fitness, key=fitness.get), max(solved.values())
    counts = ", ".join(f"{k} {v}" for k, v in solved.items())
    prims = "ANT primitives"
    designer = f"designer {ci(r['designer'])}; " if "designer" in r else ""
    rows = [("ANT, particularly with primitives, is the most likely to find a solution",
             "ANT primitives highest", f"held-out solutions: {counts}; highest held-out "
             f"fitness: {best}; {designer}greedy {ci(r['greedy'])}",
             _most_solutions(methods, prims) if most else
             (INCONCLUSIVE, "no run solves: nothing to compare", math.nan))]
    ants = [k for k in methods if k.startswith("ANT")]
    others = [k for k in methods if not k.startswith("ANT")]
    if prims in ants:
        rows += [(f"{prims} beats {b}", "higher", f"{prims} − {b}: {pair(r['paired'][prims][b])}",
                  order_verdict(r["paired"][prims][b])) for b in ants if b != prims]
    rows += [(f"{a} beats {b}", "higher", f"{a} − {b}: {pair(r['paired'][a][b])}",
              order_verdict(r["paired"][a][b])) for a in ants for b in others]
    if "FC" in methods:
        rest = [k for k in methods if k != "FC"]
        worst = min(fitness, key=fitness.get)
        rows += [("FC is the worst method", "lower than all others",
                  f"FC's held-out fitness {ci(methods['FC']['held_out_fitness'])}; lowest mean: "
                  f"{worst}", all_of([order_verdict(r["paired"][k]["FC"]) for k in rest],
                                     "every other method − FC")),
                 ("FC finds no solution", "0 solutions", f"{solved['FC']} of "
                  f"{methods['FC']['runs']} on held-out scenarios",
                  (REPRODUCED, "no FC champion solves", math.nan) if solved["FC"] == 0 else
                  (CONTRADICTED, "an FC champion solves", math.nan))]
    return rows


def _most_solutions(methods: dict, best: str) -> tuple[str, str, float]:
    """"``best`` finds solutions most often": Fisher's exact test against every other method."""
    k = (methods[best]["held_out_solved"], methods[best]["runs"])
    return all_of([proportion_verdict(k, (m["held_out_solved"], m["runs"]))
                   for name, m in methods.items() if name != best],
                  f"{best}'s solutions against each other method's (Fisher)")


EXPERIMENT = Experiment(name="fig7", title="Fig. 7 — probability of a solution per method",
                        conditions=conditions, run=run, section=section, figure=figure,
                        designer=add_designer_scores)
