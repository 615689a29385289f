"""Figures of the paper's experiments (``antjax.experiments.paper``), drawn with matplotlib.

``FIGURES[name](result)`` draws the JSON-able result of experiment ``name`` as a matplotlib
``Figure`` (Agg canvas, no display needed). Means over seeds are drawn with their 95 %
Student-t intervals, proportions over runs with their 95 % Wilson intervals.
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

HYBRID = "hybrid"  # label prefix of Fig. 8's hybrid-training row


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


def solutions_figure(r: dict) -> Figure:
    """Fig. 7: probability of a solution per method (Wilson CI), and the mean best-so-far
    training curve of each method."""
    fig, (bars, curves) = _figure(2, 5.5)
    methods = r["methods"]
    names = list(methods)
    _bars(bars, names, [{"mean": m["solved_fraction"], "ci95": m["solved_ci95"]}
                        for m in methods.values()],
          f"P(solution: fitness > {r['solution_threshold']})",
          "probability of a solution (95 % Wilson CI)")
    bars.set(ylim=(0, 1))
    bars.tick_params(axis="x", rotation=30)
    for n in names:
        m = np.array(methods[n]["curve_mean"])
        curves.plot(np.arange(len(m)), m, label=n)
    curves.set(xlabel="generation", ylabel="best fitness (mean over runs)", ylim=(0, 1),
               title="best fitness so far")
    curves.legend(fontsize=8)
    return fig


FIGURES = {"fig5": density_figure, "fig7": solutions_figure, "fig8": scalability_figure,
           "fig9": brigades_figure, "fig10": beacon_figure, "table3": templates_figure,
           "cues": cues_figure}
