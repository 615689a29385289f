"""Table 3, template partitions: 1, 4 and 16 partitions with the team of ``settings.TEAM``
robots, against the paper's 71 ± 3, 59 ± 3 and 49 ± 3 %."""

from __future__ import annotations

import itertools

import numpy as np

from antjax.experiments import figures
from antjax.experiments.experiment import Experiment
from antjax.experiments.paper import settings
from antjax.experiments.study import Study
from antjax.experiments.summaries import add_designer, condition, paired_runs
from antjax.experiments.tables import ci, count, num, pair, rising
from antjax.experiments.verdicts import beats_designer, claims, level_verdict, order_verdict

PARTITIONS = (1, 4, 16)
PAPER = {1: (71, 3), 4: (59, 3), 16: (49, 3)}  # the paper's fitness %, mean ± spread


def _by_partitions() -> dict[str, list[str]]:
    """The conditions: partitions (the result's key) → overrides."""
    return {str(p): [f"world.partitions={p}", *settings.robots(settings.TEAM)]
            for p in PARTITIONS}


def conditions(study: Study) -> list[list[str]]:
    """Every condition the experiment evolves."""
    return list(_by_partitions().values())


def run(study: Study) -> dict:
    """Held-out fitness in % per partition count, with the greedy baseline per layout and the
    partitions compared pairwise, paired by seed."""
    out = {}
    for p, overrides in _by_partitions().items():
        c = condition(study, overrides)
        f = c["fitness"]
        out[p] = c | {"fitness_percent": {"mean": 100 * f["mean"],
                                          "ci95": [100 * v for v in f["ci95"]]},
                      "paper_percent": PAPER[int(p)]}
    pairs = {f"{a} vs {b}": paired_runs(out[str(a)], out[str(b)])
             for a, b in itertools.combinations(PARTITIONS, 2)}
    return {"conditions": out, "paired": pairs}


def add_designer_scores(result: dict, study: Study) -> None:
    """The designer's scores into a result made before the designer existed."""
    add_designer(study, result["conditions"], _by_partitions())


def figure(r: dict) -> figures.Figure:
    """Held-out fitness per partition count beside the paper's and the greedy baseline's (%)."""
    fig, (a,) = figures.panels(1, 6)
    cond = r["conditions"]
    xs = np.arange(len(cond))
    m, err = figures.mean_err([c["fitness_percent"] for c in cond.values()])
    a.bar(xs - 0.27, m, 0.27, yerr=err, capsize=4, label="this project", color="#3f6fd8")
    paper = np.array([c["paper_percent"] for c in cond.values()], float)
    a.bar(xs, paper[:, 0], 0.27, yerr=paper[:, 1], capsize=4, label="paper", color="#f39c34")
    g, gerr = figures.mean_err([c["baselines"]["greedy"]["fitness"] for c in cond.values()])
    a.bar(xs + 0.27, 100 * g, 0.27, yerr=100 * gerr, capsize=4, label="greedy (baseline)",
          color="#888888")
    a.set(xticks=xs, xticklabels=[f"{p} partition{'s' * (p != '1')}" for p in cond],
          ylabel="fitness (%)", title="Table 3: template partitions, 4 robots")
    a.legend()
    return fig


def section(r: dict) -> list[str]:
    """The partitions' table (%, with the paper's levels), and the claims: fewer partitions,
    higher fitness; the paper's three levels; evolution against the designer."""
    cond = r["conditions"]
    table = ["| partitions | this project (%) [95 % CI] | per run (%) | best run (%) | "
             "designer (%) | greedy (%) | paper (%) | still rising at the end? |",
             "|---|---|---|---|---|---|---|---|"]
    for p, c in cond.items():
        per_run = ", ".join(num(100 * v, 0) for v in c["fitness_per_run"])
        designer = (ci(c["baselines"]["designer"]["fitness"], 0, 100)
                    if "designer" in c["baselines"] else "n/a")
        table.append(f"| {p} | {ci(c['fitness'], 0, 100)} | {per_run} | "
                     f"{num(100 * max(c['fitness_per_run']), 0)} | {designer} | "
                     f"{ci(c['baselines']['greedy']['fitness'], 0, 100)} | "
                     f"{c['paper_percent'][0]} ± {c['paper_percent'][1]} | {rising(c)} |")
    levels = {p: c["paper_percent"][0] for p, c in cond.items()}
    rows = [(f"{k}: fewer partitions, higher fitness", "71 > 59 > 49 %", pair(d), order_verdict(d))
            for k, d in r["paired"].items()]
    rows += [(f"4 robots, {count(p, 'partition')}: {levels[p]} %",
              f"{levels[p]} ± {c['paper_percent'][1]} %", ci(c["fitness"], 1, 100),
              level_verdict(levels[p], c["fitness"], [v for q, v in levels.items() if q != p],
                            100)) for p, c in cond.items()]
    rows += beats_designer({count(p, "partition"): c for p, c in cond.items()})
    return table + [""] + claims(rows)


EXPERIMENT = Experiment(name="table3", title="Table 3 — template partitions (4 robots)",
                        conditions=conditions, run=run, section=section, figure=figure,
                        designer=add_designer_scores)
