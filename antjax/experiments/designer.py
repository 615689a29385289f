"""The designer's scores added to an experiment's result that was made before it existed.

A baseline depends only on a condition's world, evaluation rules and seed (``Study.baseline``),
never on its run folders, so the designer's held-out scores of every condition of an
experiment can be computed now for a committed result (docs/figures/NAME_SCALE.json) whose run
folders are gone: ``with_designer(name, result, study)`` adds them where ``paper`` puts the
baselines of a fresh run (``baselines.designer``), the champions' paired differences from them
(``vs_designer``) and, for Fig. 8, the scalability against the designer. Nothing a champion
did is recomputed: its per-run values are read from the result.
"""

from __future__ import annotations

from antjax.experiments import paper
from antjax.experiments.study import Study

NAME = "designer"


def _add(study: Study, cond: dict, overrides: list[str]) -> None:
    """The designer's summary into ``cond["baselines"]`` and its ``vs_designer`` (from the
    champions' per-run fitness, ``cond["per_run"]``)."""
    cond["baselines"][NAME] = paper.baseline_summary(study, NAME, overrides)
    cond.update(paper.versus_baselines(cond["per_run"]["fitness"], cond["baselines"]))


CONDITION_KEYS = {  # experiment: (its conditions, the key of each in result["conditions"])
    "fig5": (paper._density_conditions, str),
    "fig10": (paper._beacon_conditions, lambda k: f"beacon {'on' if k[0] else 'off'}, T={k[1]}"),
    "table3": (paper._template_conditions, str),
    "cues": (paper._cue_conditions, lambda k: f"{k[1]}, T={k[0]}"),
}


def with_designer(name: str, result: dict, study: Study) -> dict:
    """``result`` of experiment ``name`` with the designer's scores added (in place; returned).
    ``study`` must have the result's seeds and held-out scenarios."""
    if (study.seeds, study.scale.held_out) != (result["seeds"], result["held_out"]):
        raise ValueError(f"the study has {study.seeds} seeds and {study.scale.held_out} held-out "
                         f"scenarios, the result {result['seeds']} and {result['held_out']}")
    if name in CONDITION_KEYS:
        conditions, key = CONDITION_KEYS[name]
        for k, overrides in conditions().items():
            _add(study, result["conditions"][key(k)], overrides)
    elif name == "fig9":
        for (label, n), overrides in paper._brigade_conditions().items():
            _add(study, result["controllers"][label][str(n)], overrides)
    elif name == "fig7":
        designer = paper.baseline_summary(study, NAME, [])
        result[NAME] = designer["fitness"]
        for m in result["methods"].values():
            m["vs_designer"] = paper.paired_lists(m["held_out_per_run"],
                                                  designer["per_run"]["fitness"])
    elif name == "fig8":
        for kind, extra in (("basis", []), ("primitives", paper.PRIMITIVES)):
            result["baselines"][kind][NAME] = {
                str(m): paper.baseline_summary(study, NAME, [*paper._robots(m), *extra])["fitness"]
                for m in paper.ROBOTS}
        result.update(paper.scalability_fields(result["trained"], result["trained_primitives"],
                                               result["baselines"]["basis"][NAME]))
    return result
