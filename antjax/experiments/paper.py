"""The paper's experiments (SPEC §5) as functions of a :class:`Study`.

Each experiment evolves (or resumes) the run folders it needs, evaluates their champions on
held-out scenarios, and returns a JSON-able result; ``FIGURES[name](result)`` draws it. Means
over seeds come with 95 % Student-t intervals (one value per run: its champion's mean
held-out fitness), proportions over runs with 95 % Wilson intervals.

Conditions and the paper's reference values:

* ``fig5`` density — 1, 2, 4, 8, 16 robots, resources fixed: best fitness per generation and
  the optimal density (paper Fig. 5).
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
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from antjax.evolve import champion as champions
from antjax.experiments.common import write_json
from antjax.experiments.study import Study, curve_summary
from antjax.stats import mean_ci, wilson
from antjax.world import render
from antjax.world.events import handoff_events

ROBOTS = (1, 2, 4, 8, 16)
TEAM = 4  # robots of the single-count experiments (Table 3, Fig. 6, Fig. 10, cues)
HYBRID = "hybrid"
LONG, SHORT = 300, 100
PARTITIONS = (1, 4, 16)
PAPER_TABLE3 = {1: (71, 3), 4: (59, 3), 16: (49, 3)}  # fitness %, mean ± spread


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


# ----------------------------------------------------------------------------------- figures


def _figure(ncols: int, width: float = 5.0) -> tuple[Figure, list]:
    fig = Figure(figsize=(width * ncols, 4), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, ncols)
    return fig, list(np.atleast_1d(axes))


def _curves(ax, conditions: dict, title: str) -> None:
    for label, c in conditions.items():
        m, h = np.array(c["curve"]["mean"]), np.array(c["curve"]["ci95_half"])
        g = np.arange(len(m))
        ax.plot(g, m, label=label)
        if np.isfinite(h).all():
            ax.fill_between(g, m - h, m + h, alpha=0.15)
    ax.set(xlabel="generation", ylabel="best training fitness (mean over runs)", title=title)
    ax.legend(fontsize=8)


def _mean_err(cis: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """Means and matplotlib ``yerr`` [2, n] of ``{"mean", "ci95": [lo, hi]}`` dicts (an
    undefined interval draws no bar)."""
    m = np.array([c["mean"] for c in cis], float)
    lo, hi = np.array([c["ci95"] for c in cis], float).T
    return m, np.nan_to_num(np.stack([m - lo, hi - m]), nan=0.0)


def _robot_axis(ax, robots, **labels) -> None:
    """A log-scaled x axis ticked at the robot counts."""
    ax.set(xscale="log", xticks=robots, xticklabels=robots, **labels)


def _errorbars(ax, xs, cis: list[dict], **kw) -> None:
    m, err = _mean_err(cis)
    ax.errorbar(xs, m, yerr=err, capsize=4, marker="o", **kw)


def _bars(ax, labels, cis: list[dict], ylabel: str, title: str) -> None:
    m, err = _mean_err(cis)
    ax.bar(labels, m, yerr=err, capsize=4, color="#3f6fd8")
    ax.set(ylabel=ylabel, title=title)
    ax.tick_params(axis="x", rotation=20)


def density_figure(r: dict) -> Figure:
    fig, (a, b, c) = _figure(3)
    cond = r["conditions"]
    _curves(a, {f"{n} robots": cond[n] for n in cond}, "Fig. 5: best fitness per generation")
    _errorbars(b, r["robots"], [cond[n]["fitness"] for n in cond])
    _robot_axis(b, r["robots"], xlabel="robots", ylabel="champion fitness, held out (95 % CI)",
                title=f"density: optimum at {r['optimal_robots']} robots")
    _errorbars(c, r["robots"], [cond[n]["removed"] for n in cond], label="units taken from dump")
    c2 = c.twinx()
    _errorbars(c2, r["robots"], [cond[n]["blocked_ratio"] for n in cond], color="#d64541",
               label="blocked ratio")
    _robot_axis(c, r["robots"], xlabel="robots", ylabel="units removed from dump / episode",
                title="antagonism")
    c2.set_ylabel("blocked motions / attempts", color="#d64541")
    return fig


def scalability_figure(r: dict) -> Figure:
    fig, (a,) = _figure(1, 7)
    for label, row in r["trained"].items():
        hybrid = label.startswith(HYBRID)
        _errorbars(a, r["robots"], [row[str(m)] for m in r["robots"]],
                   label=label if hybrid else f"trained with {label}",
                   linestyle="--" if hybrid else "-")
    _robot_axis(a, r["robots"], xlabel="robots evaluated",
                ylabel="champion fitness, held out (95 % CI)", title="Fig. 8: scalability")
    a.legend(fontsize=8)
    return fig


def brigades_figure(r: dict) -> Figure:
    fig, (a, b) = _figure(2)
    cond = r["conditions"]
    _bars(a, [str(n) for n in cond],
          [{"mean": c["probability"], "ci95": c["ci95"]} for c in cond.values()],
          "P(bucket-brigade champion), 95 % Wilson", "Fig. 9: bucket brigades")
    a.set(ylim=(0, 1), xlabel="robots")
    a.tick_params(axis="x", rotation=0)
    _errorbars(b, r["robots"], [cond[n]["brigade_ratio"] for n in cond])
    _robot_axis(b, r["robots"], xlabel="robots", ylabel="hand-offs / units delivered",
                title="brigade ratio of the champions")
    return fig


def beacon_figure(r: dict) -> Figure:
    fig, (a, b) = _figure(2)
    cond = r["conditions"]
    _curves(a, cond, "Fig. 10: beacon on / off")
    _bars(b, list(cond), [c["fitness"] for c in cond.values()],
          "champion fitness, held out (95 % CI)", "held-out fitness")
    return fig


def templates_figure(r: dict) -> Figure:
    fig, (a,) = _figure(1, 6)
    cond = r["conditions"]
    xs = np.arange(len(cond))
    m, err = _mean_err([c["fitness_percent"] for c in cond.values()])
    a.bar(xs - 0.2, m, 0.4, yerr=err, capsize=4, label="this project", color="#3f6fd8")
    paper = np.array([c["paper_percent"] for c in cond.values()], float)
    a.bar(xs + 0.2, paper[:, 0], 0.4, yerr=paper[:, 1], capsize=4, label="paper",
          color="#f39c34")
    a.set(xticks=xs, xticklabels=[f"{p} partition{'s' * (p != '1')}" for p in cond],
          ylabel="fitness (%)", title="Table 3: template partitions, 4 robots")
    a.legend()
    return fig


def cues_figure(r: dict) -> Figure:
    fig, (a, b) = _figure(2)
    cond = r["conditions"]
    _bars(a, list(cond), [c["fitness"] for c in cond.values()],
          "champion fitness, held out (95 % CI)", "fixed vs co-evolved cues")
    (w, h), (ox, oy, size) = r["grid"], r["dump"]
    b.add_patch(Rectangle((ox, oy), size, size, fill=False, edgecolor="#3f6fd8",
                          label="dumping area"))
    b.scatter(ox + size / 2, oy + size / 2, marker="*", s=200, color="#ffd700",
              edgecolors="black", label="fixed beacon", zorder=3)
    evolved = {k: c["layouts"] for k, c in cond.items() if c["layouts"]}
    for i, (label, layouts) in enumerate(evolved.items()):
        xs, ys = zip(*(lay["beacon"] for lay in layouts), strict=True)
        lines = [len(lay["columns"]) + len(lay["rows"]) for lay in layouts]
        b.scatter(xs, ys, color=f"C{i + 1}", s=50, alpha=0.8, zorder=4,
                  label=f"{label} (lines per champion: {', '.join(map(str, lines))})")
    b.set(xlim=(0, w), ylim=(h, 0), aspect="equal", xlabel="x", ylabel="y",
          title="champions' beacon vertices")
    b.legend(fontsize=7, loc="upper center")
    return fig


EXPERIMENTS = {"fig5": density, "fig8": scalability, "fig9": brigades, "fig10": beacon,
               "table3": templates, "fig6": snapshots, "cues": cues}
FIGURES = {"fig5": density_figure, "fig8": scalability_figure, "fig9": brigades_figure,
           "fig10": beacon_figure, "table3": templates_figure, "cues": cues_figure}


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
