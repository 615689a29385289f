"""The experiments — the paper's, then those beyond it — listed once, and how one is run.

``EXPERIMENTS`` (name → ``experiment.Experiment``, in the order of docs/results.md) is the
only list of them: ``scripts/experiment.py`` takes its names and conditions from it,
``report.render`` its sections, ``designer.with_designer`` its designer scores. Adding an
experiment is a module in ``antjax.experiments.paper`` (or ``.beyond``) with its
``EXPERIMENT``, and its line here.
"""

from __future__ import annotations

from pathlib import Path

import jax

from antjax.experiments.beyond import brigade_world, longer, readings
from antjax.experiments.common import write_json
from antjax.experiments.paper import (
    beacon,
    brigades,
    cues,
    density,
    scalability,
    snapshots,
    solutions,
    templates,
)
from antjax.experiments.study import Study

EXPERIMENTS = {e.name: e for e in (
    density.EXPERIMENT,  # fig5
    solutions.EXPERIMENT,  # fig7
    scalability.EXPERIMENT,  # fig8
    brigades.EXPERIMENT,  # fig9
    beacon.EXPERIMENT,  # fig10
    templates.EXPERIMENT,  # table3
    cues.EXPERIMENT,  # cues
    snapshots.EXPERIMENT,  # fig6
    readings.EXPERIMENT,  # beyond the paper: our reading of it
    longer.EXPERIMENT,  # beyond the paper: 5× the generations
    brigade_world.EXPERIMENT,  # beyond the paper: Fig. 9 where brigades could pay
)}


def summary_path(out: Path, name: str) -> Path:
    """Where experiment ``name``'s summary of the study in ``out`` is written: OUT/NAME.json."""
    return Path(out) / f"{name}.json"


def run_experiment(name: str, study: Study) -> dict:
    """Run one experiment; writes OUT/NAME.json and OUT/NAME.png (Fig. 6 writes its own)."""
    if name not in EXPERIMENTS:
        raise ValueError(f"experiment {name!r} is not known: choose from {sorted(EXPERIMENTS)}")
    experiment, study = EXPERIMENTS[name], study.for_experiment(name)
    base = study.base
    study.evolve(experiment.conditions(study))  # every free run first: processes meet at the end
    result = experiment.run(study) | {"scale": study.scale_name, "seeds": study.seeds,
                                      "generations": study.scale.generations,
                                      "held_out": study.scale.held_out,
                                      "budget": {"population": base.ga.population,
                                                 "scenarios": base.evaluation.scenarios,
                                                 "timesteps": base.world.timesteps},
                                      "device": jax.devices()[0].platform}
    write_json(summary_path(study.out, name), result)
    if experiment.figure is not None:
        experiment.figure(result).savefig(study.out / f"{name}.png", dpi=110)
    return result
