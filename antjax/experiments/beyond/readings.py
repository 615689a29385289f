"""How much the results depend on our reading of the paper (issue 26): SPEC's [decision]s
against the other readings of the paper's text, with the team of ``settings.TEAM`` robots.

The paper gives "mutation probability p_m = 0.025" without saying per what, and "a tournament
size of 0.06P". SPEC §2.6 reads p_m per gene element (about 26 point mutations per offspring)
and §3 the tournament as 6 of 100. Each other reading is one condition — p_m per neuron
(``tissue.mutation_unit = "neuron"``: a hit neuron mutates in every gene element), a lower
rate of either kind, the smallest tournament — everything else the base run's, compared with
SPEC's reading seed by seed. The table says, per reading, the champions' held-out fitness,
its difference from SPEC's reading, and whether "evolution beats a designer" (the claim the
readings could overturn) still holds: a user sees which conclusions hang on a [decision].
These are the project's own questions, not claims of the paper: shown apart, never tallied.
"""

from __future__ import annotations

from antjax.experiments import figures
from antjax.experiments.experiment import Experiment
from antjax.experiments.paper import settings
from antjax.experiments.study import Study
from antjax.experiments.summaries import add_designer, condition, paired_runs
from antjax.experiments.tables import ci, num, pair, vs
from antjax.experiments.verdicts import order_verdict

SPEC_READING = "SPEC: p_m 0.025 per gene element, tournament 6"
READINGS = {  # label → overrides of the team's condition
    SPEC_READING: [],
    "p_m 0.005 per gene element": ["tissue.p_mutation=0.005"],
    "p_m 0.025 per neuron": ["tissue.mutation_unit=neuron"],
    "p_m 0.005 per neuron": ["tissue.mutation_unit=neuron", "tissue.p_mutation=0.005"],
    "tournament 2": ["ga.tournament=0.02"],
}


def _by_reading() -> dict[str, list[str]]:
    """The conditions: reading → overrides (the team's condition, changed by the reading)."""
    return {k: [*settings.robots(settings.TEAM), *o] for k, o in READINGS.items()}


def conditions(study: Study) -> list[list[str]]:
    """Every condition the experiment evolves."""
    return list(_by_reading().values())


def run(study: Study) -> dict:
    """Each reading's condition, and its champions − SPEC's reading's, paired by seed."""
    out = {k: condition(study, o) for k, o in _by_reading().items()}
    spec = out[SPEC_READING]
    return {"conditions": out,
            "vs_spec": {k: paired_runs(c, spec) for k, c in out.items() if k != SPEC_READING}}


def add_designer_scores(result: dict, study: Study) -> None:
    """The designer's scores into a result made before the designer existed."""
    add_designer(study, result["conditions"], _by_reading())


def figure(r: dict) -> figures.Figure:
    """The training curves of every reading, and their held-out fitness with the baselines'."""
    return figures.curves_and_held_out(r["conditions"], "Readings of the paper: training")


def _depends(d: dict | None) -> str:
    """Whether fitness depends on the reading: the paired interval against 0."""
    if d is None:
        return "n/a (one seed)"
    lo, hi = d["ci95"]
    if lo > 0 or hi < 0:
        return f"yes: {'higher' if lo > 0 else 'lower'} (the paired 95 % interval excludes 0)"
    return "not shown: " + order_verdict(d)[1].split("; ", 1)[1]


def section(r: dict) -> list[str]:
    """One row per reading: held-out fitness, its difference from SPEC's reading and
    whether that difference is shown, and "evolution beats a designer" under it."""
    out = ["| reading | champions' held-out fitness [95 % CI] | best run | − SPEC's reading "
           "(paired) | does fitness depend on it? | − designer (paired) | evolution beats a "
           "designer? |", "|---|---|---|---|---|---|---|"]
    for k, c in r["conditions"].items():
        d = r["vs_spec"].get(k)
        beats = order_verdict(c["vs_designer"])[0] if c.get("vs_designer") else "n/a"
        out.append(f"| {k} | {ci(c['fitness'])} | {num(max(c['fitness_per_run']))} | "
                   f"{pair(d) if k != SPEC_READING else '—'} | "
                   f"{_depends(d) if k != SPEC_READING else '—'} | {vs(c, 'designer')} | "
                   f"{beats} |")
    return out + ["", "Beyond the paper: the project's own question, not a claim of the "
                  "paper (not counted in the tally). \"Evolution beats a designer?\" uses the "
                  "paper's labels (reproduced, inconclusive, contradicted) on the paired "
                  "interval."]


EXPERIMENT = Experiment(name="readings", title="Beyond the paper — our reading of the paper "
                        "(mutation unit and rate, tournament; 4 robots)",
                        conditions=conditions, run=run, section=section, figure=figure,
                        designer=add_designer_scores, of_the_paper=False)
