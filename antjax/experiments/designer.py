"""The designer's scores added to an experiment's result that was made before it existed.

A baseline depends only on a condition's world, evaluation rules and seed (``Study.baseline``),
never on its run folders, so the designer's held-out scores of every condition of an
experiment can be computed now for a committed result (docs/figures/NAME_SCALE.json) whose run
folders are gone: ``with_designer(name, result, study)`` adds them where the experiment puts
the baselines of a fresh run (``baselines.designer``), the champions' paired differences from
them (``vs_designer``) and, for Fig. 8, the scalability against the designer (each
experiment's ``designer``). Nothing a champion did is recomputed: its per-run values are read
from the result.
"""

from __future__ import annotations

from antjax.experiments.registry import EXPERIMENTS
from antjax.experiments.study import Study


def with_designer(name: str, result: dict, study: Study) -> dict:
    """``result`` of experiment ``name`` with the designer's scores added (in place; returned).
    ``study`` must have the result's seeds and held-out scenarios."""
    if (study.seeds, study.scale.held_out) != (result["seeds"], result["held_out"]):
        raise ValueError(f"the study has {study.seeds} seeds and {study.scale.held_out} held-out "
                         f"scenarios, the result {result['seeds']} and {result['held_out']}")
    add = EXPERIMENTS[name].designer
    if add is not None:
        add(result, study)
    return result
