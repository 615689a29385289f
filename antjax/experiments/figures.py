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


BASELINE_STYLE = {"designer": {"color": "#111111", "linestyle": "--"},
                  "greedy": {"color": "#555555", "linestyle": ":"},
                  "random": {"color": "#aaaaaa", "linestyle": "-."}}


def _reference(ax, xs, cis: list[dict], name: str, label: str = "baseline",
               marker: str = ".") -> None:
    """A hand-designed baseline's means (and 95 % CIs) as a dotted reference line."""
    m, err = _mean_err(cis)
    ax.errorbar(xs, m, yerr=err, capsize=2, marker=marker, label=f"{name} ({label})",
                **BASELINE_STYLE[name])


def _baseline_lines(ax, xs, conditions: list[dict], metric: str = "fitness") -> None:
    """Reference lines of every baseline stored in the conditions (``baselines``)."""
    for name in BASELINE_STYLE:
        if all(name in c.get("baselines", {}) for c in conditions):
            _reference(ax, xs, [c["baselines"][name][metric] for c in conditions], name)


def density_figure(r: dict) -> Figure:
    fig, (a, b, c) = _figure(3)
    cond = r["conditions"]
    _curves(a, {f"{n} robots": cond[n] for n in cond}, "Fig. 5: best fitness per generation")
    _errorbars(b, r["robots"], [cond[n]["fitness"] for n in cond], label="evolved ANT")
    _baseline_lines(b, r["robots"], list(cond.values()))
    _robot_axis(b, r["robots"], xlabel="robots", ylabel="champion fitness, held out (95 % CI)",
                title=f"density: optimum at {r['optimal_robots']} robots")
    b.legend(fontsize=8)
    _errorbars(c, r["robots"], [cond[n]["removed"] for n in cond], label="units taken from dump")
    c2 = c.twinx()
    _errorbars(c2, r["robots"], [cond[n]["blocked_ratio"] for n in cond], color="#d64541",
               label="blocked ratio")
    _robot_axis(c, r["robots"], xlabel="robots", ylabel="units removed from dump / episode",
                title="antagonism")
    c2.set_ylabel("blocked motions / attempts", color="#d64541")
    return fig


def scalability_figure(r: dict) -> Figure:
    panels = [("basis behaviours", r["trained"], "basis"),
              ("behaviour primitives", r["trained_primitives"], "primitives")]
    fig, axes = _figure(3, 5.5)
    for ax, (title, trained, kind) in zip(axes, panels, strict=False):
        for label, row in trained.items():
            hybrid = label.startswith(HYBRID)
            _errorbars(ax, r["robots"], [row[str(m)] for m in r["robots"]],
                       label=label if hybrid else f"trained with {label}",
                       linestyle="--" if hybrid else "-")
        for name in BASELINE_STYLE:
            if name in r["baselines"][kind]:
                _reference(ax, r["robots"], [r["baselines"][kind][name][str(m)]
                                             for m in r["robots"]], name)
        _robot_axis(ax, r["robots"], xlabel="robots evaluated",
                    ylabel="champion fitness, held out (95 % CI)",
                    title=f"Fig. 8: scalability, {title}")
        ax.legend(fontsize=7)
    scores = [(label if label.startswith(HYBRID) else f"trained with {label}", kind, ci)
              for kind, by_label in r["scalability"].items() for label, ci in by_label.items()]
    m, err = _mean_err([ci for *_, ci in scores])
    bars = axes[2]
    bars.barh(np.arange(len(scores)), m, xerr=err, capsize=3,
              color=["#3f6fd8" if kind == "basis" else "#e8833a" for _, kind, _ in scores])
    bars.set_yticks(np.arange(len(scores)), [f"{label} ({kind})" for label, kind, _ in scores],
                    fontsize=7)
    bars.invert_yaxis()
    ref = r.get("scalability_reference", "greedy")
    bars.axvline(1.0, **BASELINE_STYLE[ref])
    bars.set(xlabel=f"worst count's fitness ÷ the {ref}'s (95 % CI; {ref} = 1)",
             title="scalability of each trained condition")
    return fig


def _per_world_baselines(ax, robots, controllers: dict, metric: str) -> None:
    """Each baseline's ``metric`` per robot count, one line per distinct world among the
    controllers (the behaviour set changes what a baseline does), labelled with the
    controllers that share it."""
    for name in BASELINE_STYLE:
        if not all(name in c["baselines"] for per_n in controllers.values()
                   for c in per_n.values()):
            continue
        curves: dict[tuple, tuple[list, list]] = {}
        for label, per_n in controllers.items():
            cis = [c["baselines"][name][metric] for c in per_n.values()]
            curves.setdefault(tuple(c["mean"] for c in cis), (cis, []))[1].append(label)
        for (cis, labels), marker in zip(curves.values(), ".x+*", strict=False):
            _reference(ax, robots, cis, name, "world of " + ", ".join(labels), marker)


def brigades_figure(r: dict) -> Figure:
    """Fig. 9: P(bucket-brigade champion) per robot count and controller (relay rule), and the
    two counts behind it — relayed deliveries and hand-offs of any kind per episode — beside
    the baselines of each controller's world."""
    fig, (prob, relays, handoffs) = _figure(3)
    robots, controllers = r["robots"], r["controllers"]
    width = 0.8 / len(controllers)
    for i, (label, per_n) in enumerate(controllers.items()):
        xs = np.arange(len(robots)) + (i - (len(controllers) - 1) / 2) * width
        m, err = _mean_err([{"mean": c["probability"], "ci95": c["ci95"]}
                            for c in per_n.values()])
        prob.bar(xs, m, width, yerr=err, capsize=3, label=label)
        _errorbars(relays, robots, [c["relayed"] for c in per_n.values()], label=label)
        _errorbars(handoffs, robots, [c["handoffs"] for c in per_n.values()], label=label)
    prob.set(xticks=np.arange(len(robots)), xticklabels=robots, ylim=(0, 1), xlabel="robots",
             ylabel="P(bucket-brigade champion), 95 % Wilson", title="Fig. 9: bucket brigades")
    prob.legend(fontsize=8)
    relays.axhline(r["thresholds"]["relay_units"], color="#d64541", linewidth=0.8,
                   label="brigade threshold (and a share of deliveries)")
    for ax, metric, ylabel in ((relays, "relayed", "relayed deliveries per episode"),
                               (handoffs, "handoffs", "hand-offs (any) per episode")):
        _per_world_baselines(ax, robots, controllers, metric)
        _robot_axis(ax, robots, xlabel="robots", ylabel=ylabel,
                    title=f"champions and baselines: {ylabel}")
        ax.legend(fontsize=6)
    return fig


def _bars_with_baselines(ax, cond: dict, ylabel: str, title: str) -> None:
    _bars(ax, list(cond), [c["fitness"] for c in cond.values()], ylabel, title)
    xs = np.arange(len(cond))
    for name in BASELINE_STYLE:
        if all(name in c.get("baselines", {}) for c in cond.values()):
            m, _ = _mean_err([c["baselines"][name]["fitness"] for c in cond.values()])
            ax.scatter(xs, m, marker="_", s=600, zorder=3, label=f"{name} (baseline)",
                       color=BASELINE_STYLE[name]["color"])
    ax.legend(fontsize=7)


def beacon_figure(r: dict) -> Figure:
    fig, (a, b) = _figure(2)
    cond = r["conditions"]
    _curves(a, cond, "Fig. 10: beacon on / off")
    _bars_with_baselines(b, cond, "champion fitness, held out (95 % CI)", "held-out fitness")
    return fig


def templates_figure(r: dict) -> Figure:
    fig, (a,) = _figure(1, 6)
    cond = r["conditions"]
    xs = np.arange(len(cond))
    m, err = _mean_err([c["fitness_percent"] for c in cond.values()])
    a.bar(xs - 0.27, m, 0.27, yerr=err, capsize=4, label="this project", color="#3f6fd8")
    paper = np.array([c["paper_percent"] for c in cond.values()], float)
    a.bar(xs, paper[:, 0], 0.27, yerr=paper[:, 1], capsize=4, label="paper", color="#f39c34")
    g, gerr = _mean_err([c["baselines"]["greedy"]["fitness"] for c in cond.values()])
    a.bar(xs + 0.27, 100 * g, 0.27, yerr=100 * gerr, capsize=4, label="greedy (baseline)",
          color="#888888")
    a.set(xticks=xs, xticklabels=[f"{p} partition{'s' * (p != '1')}" for p in cond],
          ylabel="fitness (%)", title="Table 3: template partitions, 4 robots")
    a.legend()
    return fig


def cues_figure(r: dict) -> Figure:
    fig, (a, b) = _figure(2, 6)
    cond = r["conditions"]
    _bars_with_baselines(a, cond, "champion fitness, held out (95 % CI)",
                         "fixed vs co-evolved cues")
    a.tick_params(axis="x", rotation=60, labelsize=7)
    (w, h), (ox, oy, size) = r["grid"], r["dump"]
    b.add_patch(Rectangle((ox, oy), size, size, fill=False, edgecolor="#3f6fd8",
                          label="dumping area"))
    b.scatter(ox + size / 2, oy + size / 2, marker="*", s=200, color="#ffd700",
              edgecolors="black", label="designed beacon", zorder=3)
    evolved = {k: c["layouts"] for k, c in cond.items() if c["layouts"]}
    for i, (label, layouts) in enumerate(evolved.items()):
        xs, ys = zip(*(lay["beacon"] for lay in layouts), strict=True)
        b.scatter(xs, ys, color=f"C{i + 1}", s=40, alpha=0.8, zorder=4, label=label)
    b.set(xlim=(0, w), ylim=(h, 0), aspect="equal", xlabel="x", ylabel="y",
          title="champions' beacon vertices")
    b.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.02, 1))  # beside the grid
    return fig


def solutions_figure(r: dict) -> Figure:
    """Fig. 7: probability of a solution per method on held-out scenarios (Wilson CI); the
    champions' held-out fitness per method (mean, 95 % CI, and each run, seeds joined by
    lines) with the greedy baseline's level; the mean best-so-far training curve of each
    method."""
    fig, (bars, held, curves) = _figure(3, 5.5)
    methods = r["methods"]
    names = list(methods)
    _bars(bars, names, [{"mean": m["held_out_solved_fraction"], "ci95": m["held_out_solved_ci95"]}
                        for m in methods.values()],
          f"P(solution: held-out fitness > {r['solution_threshold']})",
          "probability of a solution (95 % Wilson CI)")
    bars.set(ylim=(0, 1))
    bars.tick_params(axis="x", rotation=30)
    xs = np.arange(len(names))
    runs = np.array([m["held_out_per_run"] for m in methods.values()])  # [methods, seeds]
    held.plot(xs, runs, color="#bbbbbb", linewidth=0.8, marker=".", zorder=1)
    _errorbars(held, xs, [m["held_out_fitness"] for m in methods.values()], color="#3f6fd8",
               linestyle="none", zorder=2, label="mean (95 % CI); grey: each seed")
    for name in ("designer", "greedy"):
        if name in r:
            held.axhline(r[name]["mean"], label=f"{name} (baseline)", **BASELINE_STYLE[name])
    held.set(xticks=xs, xticklabels=names, ylim=(0, 1), ylabel="champion fitness, held out",
             title="held-out fitness, seed by seed")
    held.tick_params(axis="x", rotation=30)
    held.legend(fontsize=7)
    for n in names:
        m = np.array(methods[n]["curve_mean"])
        curves.plot(np.arange(len(m)), m, label=n)
    curves.axhline(r["greedy"]["mean"], label="greedy (baseline, held out)",
                   **BASELINE_STYLE["greedy"])
    curves.set(xlabel="generation", ylabel="best training fitness (mean over runs)",
               ylim=(0, 1), title="best fitness so far")
    curves.legend(fontsize=8)
    return fig


FIGURES = {"fig5": density_figure, "fig7": solutions_figure, "fig8": scalability_figure,
           "fig9": brigades_figure, "fig10": beacon_figure, "table3": templates_figure,
           "cues": cues_figure}
