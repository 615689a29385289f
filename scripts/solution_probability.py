"""Paper Fig. 7: probability of a solution (fitness > 0.9) per method, with the same budget.

N independent runs per method (ANT with basis behaviours, ANT with behaviour primitives and
an evolved order, FC, PC, NEAT, OpenAI-ES over FC weights), every method with the same
population, generations and training scenarios, i.e. the same number of episode
evaluations. Each run is an ordinary resumable run folder of a study
(``antjax.experiments.study``) under OUT/runs/<condition>/seed-K; rerunning the command
resumes unfinished runs and skips finished ones.

    python scripts/solution_probability.py --out results/fig7              # CPU default
    python scripts/solution_probability.py --out results/fig7 --scale paper  # paper size

Writes OUT/solution_probability.json (per method: solved fraction with a 95 % Wilson
interval, best-fitness curve mean and spread, final best fitness) and OUT/fig7.png.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from antjax.experiments.common import script_exit_code, write_json
from antjax.experiments.study import Scale, Study
from antjax.stats import wilson

METHODS = {
    "ANT basis": ["controller=ant", "world.behaviours=basis"],
    "ANT primitives": ["controller=ant", "world.behaviours=primitives"],
    "FC": ["controller=fc"],
    "PC": ["controller=pc"],
    "NEAT": ["controller=neat"],
    "ES (FC)": ["controller=fc", "algorithm=es"],
}
SCALES = {  # runs per method, and the shared budget (held_out: unused, no champion is scored)
    "cpu": Scale(seeds=3, generations=20, held_out=1,
                 overrides=("ga.population=32", "evaluation.scenarios=6",
                            "world.timesteps=150")),
    "paper": Scale(seeds=20, generations=200, held_out=1, overrides=()),
}
SOLVED = 0.9


def summarise(curves: list[np.ndarray]) -> dict:
    finals = np.array([c.max() for c in curves])
    solved = int((finals > SOLVED).sum())
    stacked = np.stack([np.maximum.accumulate(c) for c in curves])
    return {"runs": len(curves), "solved": solved,
            "solved_fraction": solved / len(curves),
            "solved_ci95": list(wilson(solved, len(curves))),
            "final_best_mean": float(finals.mean()), "final_best": finals.tolist(),
            "curve_mean": stacked.mean(0).tolist(), "curve_std": stacked.std(0).tolist()}


def figure(results: dict) -> Figure:
    fig = Figure(figsize=(11, 4), layout="constrained")
    FigureCanvasAgg(fig)
    bars, curves = fig.subplots(1, 2)
    names = list(results)
    frac = [results[n]["solved_fraction"] for n in names]
    lo = [f - results[n]["solved_ci95"][0] for f, n in zip(frac, names, strict=True)]
    hi = [results[n]["solved_ci95"][1] - f for f, n in zip(frac, names, strict=True)]
    bars.bar(names, frac, yerr=[lo, hi], capsize=4, color="#3f6fd8")
    bars.set(ylabel=f"P(solution: fitness > {SOLVED})", ylim=(0, 1),
             title="probability of a solution (95 % Wilson CI)")
    bars.tick_params(axis="x", rotation=30)
    for n in names:
        m = np.array(results[n]["curve_mean"])
        curves.plot(np.arange(len(m)), m, label=n)
    curves.set(xlabel="generation", ylabel="best fitness (mean over runs)", ylim=(0, 1),
               title="best fitness so far")
    curves.legend(fontsize=8)
    return fig


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/fig7")
    ap.add_argument("--scale", choices=sorted(SCALES), default="cpu")
    ap.add_argument("--config", default="configs/paper.toml",
                    help="base config; the scale's overrides apply on top")
    ap.add_argument("--runs", type=int, help="runs per method (default: the scale's)")
    ap.add_argument("--methods", nargs="+", choices=sorted(METHODS), default=list(METHODS))
    args = ap.parse_args()

    def job():
        study = Study(args.out, SCALES[args.scale], args.config, args.runs)
        results = {}
        for name in args.methods:
            curves = study.curves(study.runs(METHODS[name]), "best_fitness")
            results[name] = summarise(list(curves))
            print(f"{name:15s} solved {results[name]['solved']}/{results[name]['runs']}  "
                  f"final best {results[name]['final_best_mean']:.3f}", flush=True)
        write_json(study.out / "solution_probability.json",
                   {"scale": args.scale, "methods": results})
        figure(results).savefig(study.out / "fig7.png")

    return script_exit_code(job)


if __name__ == "__main__":
    sys.exit(main())
