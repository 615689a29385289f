"""What an experiment is (the paper's, or one beyond it): the record each experiment module
exposes as ``EXPERIMENT`` and ``registry.EXPERIMENTS`` lists.

The record holds everything the commands need of one experiment: the conditions it evolves
(``run_experiment`` evolves all their free runs first, so processes that share an experiment
wait for each other only at its end), how its runs become a JSON-able result, how that result
is drawn and how it reads as a section of docs/results.md.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from antjax.experiments.figures import Figure
from antjax.experiments.study import Study


@dataclass(frozen=True)
class Experiment:
    """One experiment: ``scripts/experiment.py NAME`` writes ``OUT/NAME.json`` from ``run``
    and ``OUT/NAME.png`` from ``figure``; docs/results.md shows it under ``title``."""

    name: str  # the command's NAME and the result's file name
    title: str  # the heading of its section of docs/results.md
    conditions: Callable[[Study], list[list[str]]]  # every condition (overrides) it evolves
    run: Callable[[Study], dict]  # its result, from the study's runs
    section: Callable[[dict], list[str]]  # its section's Markdown lines, from the result
    figure: Callable[[dict], Figure] | None = None  # None: ``run`` draws its own
    # adds the designer's scores to a result made before the designer existed
    # (``designer.with_designer``); None: the experiment has none to add
    designer: Callable[[dict, Study], None] | None = None
    # whether its claim rows are the paper's (tallied on the page); False: beyond the paper,
    # the project's own questions, shown but never counted
    of_the_paper: bool = True
