"""Fig. 5, optimal density: 1, 2, 4, 8, 16 robots with the resources fixed — best fitness per
generation, the optimal density, and the antagonism beyond it."""

from __future__ import annotations

from antjax.experiments import figures
from antjax.experiments.experiment import Experiment
from antjax.experiments.paper import settings
from antjax.experiments.study import Study
from antjax.experiments.summaries import add_designer, condition, paired_runs
from antjax.experiments.tables import ci, condition_table, count, pair
from antjax.experiments.verdicts import beats_designer, claims, order_verdict


def _by_count() -> dict[str, list[str]]:
    """The conditions: robots (the result's key) → overrides."""
    return {str(n): settings.robots(n) for n in settings.ROBOTS}


def conditions(study: Study) -> list[list[str]]:
    """Every condition the experiment evolves."""
    return list(_by_count().values())


def run(study: Study) -> dict:
    """Best fitness per generation for each robot count; the optimal density, and the
    optimum's paired difference from every other count."""
    by_n = {n: condition(study, overrides) for n, overrides in _by_count().items()}
    best = max(by_n, key=lambda n: by_n[n]["fitness"]["mean"])
    return {"robots": list(settings.ROBOTS), "conditions": by_n, "optimal_robots": int(best),
            "optimum_vs": {n: paired_runs(by_n[best], c) for n, c in by_n.items() if n != best}}


def add_designer_scores(result: dict, study: Study) -> None:
    """The designer's scores into a result made before the designer existed."""
    add_designer(study, result["conditions"], _by_count())


def figure(r: dict) -> figures.Figure:
    """The training curves per robot count; the champions' held-out fitness per count with
    the baselines'; the antagonism: units taken back out of the dump and blocked motions."""
    fig, (a, b, c) = figures.panels(3)
    cond = r["conditions"]
    figures.curves(a, {f"{n} robots": cond[n] for n in cond},
                   "Fig. 5: best fitness per generation")
    figures.errorbars(b, r["robots"], [cond[n]["fitness"] for n in cond], label="evolved ANT")
    figures.baseline_lines(b, r["robots"], list(cond.values()))
    figures.robot_axis(b, r["robots"], xlabel="robots",
                       ylabel="champion fitness, held out (95 % CI)",
                       title=f"density: optimum at {r['optimal_robots']} robots")
    b.legend(fontsize=8)
    figures.errorbars(c, r["robots"], [cond[n]["removed"] for n in cond],
                      label="units taken from dump")
    c2 = c.twinx()
    figures.errorbars(c2, r["robots"], [cond[n]["blocked_ratio"] for n in cond],
                      color="#d64541", label="blocked ratio")
    figures.robot_axis(c, r["robots"], xlabel="robots",
                       ylabel="units removed from dump / episode", title="antagonism")
    c2.set_ylabel("blocked motions / attempts", color="#d64541")
    return fig


def section(r: dict) -> list[str]:
    """The conditions' table, the antagonism per count, and the claims: an optimal density
    inside the counts tried, and evolution against the designer at every count."""
    cond, best = r["conditions"], str(r["optimal_robots"])
    lo, hi = str(min(r["robots"])), str(max(r["robots"]))
    rows = _optimum_rows(r, best, lo, hi)
    rows += beats_designer({count(n, "robot"): c for n, c in cond.items()})
    antagonism = ["| robots | units taken out of the dump / episode | blocked ratio |",
                  "|---:|---:|---:|"]
    antagonism += [f"| {n} | {ci(c['removed'], 1)} | {ci(c['blocked_ratio'])} |"
                   for n, c in cond.items()]
    return (condition_table({count(n, "robot"): c for n, c in cond.items()}, "robots")
            + [""] + antagonism + [""] + claims(rows))


def _optimum_rows(r: dict, best: str, lo: str, hi: str) -> list[tuple]:
    """Fig. 5's claims: fitness rises up to an optimum inside the counts tried, then falls.
    An optimum at a boundary is no optimum inside: the claim is then tested against the
    neighbouring count (the optimum − its neighbour excluding 0 contradicts it)."""
    counts = [str(n) for n in r["robots"]]
    vs = r["optimum_vs"]
    if best in (lo, hi):
        near = counts[1] if best == lo else counts[-2]
        d = vs.get(near)
        verdict = order_verdict(d, -1)
        where = "the fewest" if best == lo else "the most"
        return [("fitness rises with robots up to an optimal density, then falls",
                 f"optimum inside {lo}..{hi}",
                 f"optimum at {best} robots ({where} tried); {best} − {near}: {pair(d)}",
                 (verdict[0], f"the optimum lies at the boundary; {verdict[1]}", verdict[2]))]
    return [("fitness rises with robots up to an optimal density", f"optimum inside {lo}..{hi}",
             f"optimum at {best} robots; {best} − {lo}: {pair(vs.get(lo))}",
             order_verdict(vs.get(lo))),
            ("beyond it, more robots reduce fitness (antagonism)", "falls after the optimum",
             f"{best} − {hi}: {pair(vs.get(hi))}", order_verdict(vs.get(hi)))]


EXPERIMENT = Experiment(name="fig5", title="Fig. 5 — optimal density (1, 2, 4, 8, 16 robots, "
                        "30 units)", conditions=conditions, run=run, section=section,
                        figure=figure, designer=add_designer_scores)
