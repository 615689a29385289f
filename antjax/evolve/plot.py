"""Fitness curves of a run (best / mean / median) and tissue size, from ``metrics.jsonl``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from antjax.evolve.folder import PLOT_FILE, read_config, read_metrics, replaced

__all__ = ["fitness_figure", "plot_run", "read_metrics"]  # read_metrics: the notebook's import
# the columns fitness_figure draws (best_decision too, where the controller has it)
PLOTTED = ("generation", "best_fitness", "mean_fitness", "median_fitness", "best_neurons",
           "mean_neurons")


def fitness_figure(metrics: dict[str, np.ndarray], title: str = "",
                   solution_threshold: float = 0.9) -> Figure:
    """Two panels: fitness (best, mean, median) and neurons (best, mean) per generation; a
    dotted line at the fitness of a solution (``evaluation.solution_threshold``)."""
    fig = Figure(figsize=(10, 4), layout="constrained")
    FigureCanvasAgg(fig)
    ax, ax2 = fig.subplots(1, 2)
    g = metrics["generation"]
    ax.plot(g, metrics["best_fitness"], label="best", lw=2)
    ax.plot(g, metrics["mean_fitness"], label="mean")
    ax.plot(g, metrics["median_fitness"], label="median", ls="--")
    ax.set(xlabel="generation", ylabel="fitness", ylim=(0, 1), title=title or "fitness")
    ax.axhline(solution_threshold, color="grey", lw=0.8, ls=":")
    ax.legend()
    ax2.plot(g, metrics["best_neurons"], label="best individual")
    ax2.plot(g, metrics["mean_neurons"], label="population mean")
    if "best_decision" in metrics:
        ax2.plot(g, metrics["best_decision"], label="best: decision neurons", ls="--")
    ax2.set(xlabel="generation", ylabel="neurons", title="tissue size")
    ax2.legend()
    return fig


def plot_run(folder: str | Path, out: str | Path | None = None) -> Path:
    """Write the run's fitness plot (default ``FOLDER/fitness.png``); returns its path."""
    folder = Path(folder)
    out = Path(out) if out else folder / PLOT_FILE
    threshold = read_config(folder).evaluation.solution_threshold
    metrics = read_metrics(folder, require=PLOTTED)
    with replaced(out) as tmp:
        fitness_figure(metrics, folder.name, threshold).savefig(tmp)
    return out
