"""Drawing helpers of the experiments' figures, with matplotlib (the only experiments module
that imports it).

Each experiment module (``antjax.experiments.paper.*``) draws its own figure with these
helpers and the axes they hand out, so it needs no matplotlib import of its own. Means over
seeds are drawn with their 95 % Student-t intervals, proportions over runs with their 95 %
Wilson intervals; a figure is a matplotlib ``Figure`` on an Agg canvas (no display needed).
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

__all__ = ["BASELINE_STYLE", "Figure", "bars", "bars_with_baselines", "baseline_lines", "curves",
           "errorbars", "mean_err", "panels", "reference", "robot_axis", "square"]

BASELINE_STYLE = {"designer": {"color": "#111111", "linestyle": "--"},
                  "greedy": {"color": "#555555", "linestyle": ":"},
                  "random": {"color": "#aaaaaa", "linestyle": "-."}}


def panels(ncols: int, width: float = 5.0) -> tuple[Figure, list]:
    """A figure of ``ncols`` panels side by side, each ``width`` × 4 inches, and their axes."""
    fig = Figure(figsize=(width * ncols, 4), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, ncols)
    return fig, list(np.atleast_1d(axes))


def curves(ax, conditions: dict, title: str) -> None:
    """Each condition's mean best training fitness per generation, with its 95 % band."""
    for label, c in conditions.items():
        m, h = np.array(c["curve"]["mean"]), np.array(c["curve"]["ci95_half"])
        g = np.arange(len(m))
        ax.plot(g, m, label=label)
        if np.isfinite(h).all():
            ax.fill_between(g, m - h, m + h, alpha=0.15)
    ax.set(xlabel="generation", ylabel="best training fitness (mean over runs)", title=title)
    ax.legend(fontsize=8)


def mean_err(cis: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """Means and matplotlib ``yerr`` [2, n] of ``{"mean", "ci95": [lo, hi]}`` dicts (an
    undefined interval draws no bar)."""
    m = np.array([c["mean"] for c in cis], float)
    lo, hi = np.array([c["ci95"] for c in cis], float).T
    return m, np.nan_to_num(np.stack([m - lo, hi - m]), nan=0.0)


def robot_axis(ax, robots, **labels) -> None:
    """A log-scaled x axis ticked at the robot counts."""
    ax.set(xscale="log", xticks=robots, xticklabels=robots, **labels)


def errorbars(ax, xs, cis: list[dict], **kw) -> None:
    """Means with their 95 % intervals as markers and error bars."""
    m, err = mean_err(cis)
    ax.errorbar(xs, m, yerr=err, capsize=4, marker="o", **kw)


def bars(ax, labels, cis: list[dict], ylabel: str, title: str) -> None:
    """Means with their 95 % intervals as labelled bars."""
    m, err = mean_err(cis)
    ax.bar(labels, m, yerr=err, capsize=4, color="#3f6fd8")
    ax.set(ylabel=ylabel, title=title)
    ax.tick_params(axis="x", rotation=20)


def reference(ax, xs, cis: list[dict], name: str, label: str = "baseline",
              marker: str = ".") -> None:
    """A hand-designed baseline's means (and 95 % CIs) as a dotted reference line."""
    m, err = mean_err(cis)
    ax.errorbar(xs, m, yerr=err, capsize=2, marker=marker, label=f"{name} ({label})",
                **BASELINE_STYLE[name])


def baseline_lines(ax, xs, conditions: list[dict], metric: str = "fitness") -> None:
    """Reference lines of every baseline stored in the conditions (``baselines``)."""
    for name in BASELINE_STYLE:
        if all(name in c.get("baselines", {}) for c in conditions):
            reference(ax, xs, [c["baselines"][name][metric] for c in conditions], name)


def bars_with_baselines(ax, cond: dict, ylabel: str, title: str) -> None:
    """The conditions' held-out fitness as bars, each baseline's level marked on every bar."""
    bars(ax, list(cond), [c["fitness"] for c in cond.values()], ylabel, title)
    xs = np.arange(len(cond))
    for name in BASELINE_STYLE:
        if all(name in c.get("baselines", {}) for c in cond.values()):
            m, _ = mean_err([c["baselines"][name]["fitness"] for c in cond.values()])
            ax.scatter(xs, m, marker="_", s=600, zorder=3, label=f"{name} (baseline)",
                       color=BASELINE_STYLE[name]["color"])
    ax.legend(fontsize=7)


def curves_and_held_out(cond: dict, title: str) -> Figure:
    """Two panels: the conditions' training curves (``title``), and their champions' held-out
    fitness with the baselines' (``bars_with_baselines``)."""
    fig, (a, b) = panels(2)
    curves(a, cond, title)
    bars_with_baselines(b, cond, "champion fitness, held out (95 % CI)", "held-out fitness")
    return fig


def square(ax, x: float, y: float, size: float, **style) -> None:
    """An unfilled square of side ``size`` with its corner at (x, y) (e.g. the dumping area)."""
    ax.add_patch(Rectangle((x, y), size, size, fill=False, **style))
