"""Longer evolution (issue 26): ANT with basis behaviours, ANT with primitives and FC, with the
team of ``settings.TEAM`` robots, evolved ``LONGER`` times the study's generations (1,000 at
the cpu scales' 200), against the same seeds' runs of the study's length.

A run's first G generations do not depend on how long it will run, so the long runs' champions
at generation G are the short runs' champions of the same seed (Fig. 7's runs at the cpu
scales): the comparison long − short is seed by seed, the same lineages seen later. The
section says per method how far the champions' held-out fitness moved, whether the long
curves still rose over their last quarter, and, for each verdict of the study's length that
these runs bear on (evolution beats a designer; ANT beats FC; primitives beat basis), the
verdict after the longer evolution — a user sees which conclusions hang on the generation
count the paper never gave. The project's own question, not a claim of the paper: shown
apart, never tallied.
"""

from __future__ import annotations

from antjax.experiments import figures
from antjax.experiments.experiment import Experiment
from antjax.experiments.paper import settings
from antjax.experiments.paper.solutions import METHODS as PAPER_METHODS
from antjax.experiments.study import Study
from antjax.experiments.summaries import add_designer, condition, paired_runs
from antjax.experiments.tables import ci, num, pair, rising, vs
from antjax.experiments.verdicts import order_verdict

LONGER = 5  # the long runs' generations, in multiples of the study's
METHODS = ("ANT basis", "ANT primitives", "FC")
# comparisons between methods whose verdict the longer runs may change: (a, b) reads "a beats b"
BETWEEN = (("ANT basis", "FC"), ("ANT primitives", "FC"), ("ANT primitives", "ANT basis"))
SHORT, LONG = "short", "long"


def _lengths(study: Study) -> dict[str, int]:
    """Generations of the short runs (the study's) and the long ones."""
    return {SHORT: study.scale.generations, LONG: LONGER * study.scale.generations}


def _by_method(study: Study) -> dict[str, dict[str, list[str]]]:
    """The conditions: method → {short, long} → overrides (the long one sets its length)."""
    long = f"ga.generations={_lengths(study)[LONG]}"
    out = {}
    for name in METHODS:
        short = [*PAPER_METHODS[name], *settings.robots(settings.TEAM)]
        out[name] = {SHORT: short, LONG: [*short, long]}
    return out


def conditions(study: Study) -> list[list[str]]:
    """Every condition the experiment evolves: each method at both lengths."""
    return [o for lengths in _by_method(study).values() for o in lengths.values()]


def run(study: Study) -> dict:
    """Each method's condition at both lengths, long − short paired by seed, and the
    comparisons between methods (``BETWEEN``, a − b paired by seed) at each length."""
    methods = {name: {k: condition(study, o) for k, o in lengths.items()}
               for name, lengths in _by_method(study).items()}
    for m in methods.values():
        m["long_vs_short"] = paired_runs(m[LONG], m[SHORT])
    between = {k: {f"{a} vs {b}": paired_runs(methods[a][k], methods[b][k]) for a, b in BETWEEN}
               for k in (SHORT, LONG)}
    return {"methods": methods, "between": between,
            "lengths": _lengths(study)}


def add_designer_scores(result: dict, study: Study) -> None:
    """The designer's scores into a result made before the designer existed."""
    by = _by_method(study)
    for name, m in result["methods"].items():
        add_designer(study, {k: m[k] for k in (SHORT, LONG)}, by[name])


def figure(r: dict) -> figures.Figure:
    """The long runs' training curves (mean, 95 % band) with the short runs' beneath them,
    and every condition's champions' held-out fitness with the baselines'."""
    g = r["lengths"]
    cond = {f"{name}, {g[k]} gen.": m[k] for name, m in r["methods"].items()
            for k in (SHORT, LONG)}
    return figures.curves_and_held_out(cond, f"Longer evolution: {g[LONG]} generations")


def _verdict(d: dict | None) -> str:
    return order_verdict(d)[0] if d else "n/a"


def _changes(a: dict | None, b: dict | None) -> str:
    """Whether the verdict at the long length differs from the short one's."""
    va, vb = _verdict(a), _verdict(b)
    return "no" if va == vb else f"**yes**: {va} → {vb}"


def section(r: dict) -> list[str]:
    """Per method: held-out fitness at both lengths, long − short, whether the long runs
    still rose; then each verdict at both lengths and whether it changes."""
    g = r["lengths"]
    out = [f"Runs of {g[SHORT]} generations (the study's; for each seed the same run as the "
           f"other experiments') against the same seeds evolved to {g[LONG]}: a run's first "
           f"{g[SHORT]} generations do not depend on its length, so long − short is the same "
           "lineage seen later, paired by seed.", "",
           f"| method | held-out fitness, {g[SHORT]} generations [95 % CI] | {g[LONG]} "
           f"generations [95 % CI] | best run at {g[LONG]} | {g[LONG]} − {g[SHORT]} (paired) | "
           f"still rising at {g[LONG]}? |", "|---|---|---|---|---|---|"]
    for name, m in r["methods"].items():
        out.append(f"| {name} | {ci(m[SHORT]['fitness'])} | {ci(m[LONG]['fitness'])} | "
                   f"{num(max(m[LONG]['fitness_per_run']))} | {pair(m['long_vs_short'])} | "
                   f"{rising(m[LONG])} |")
    out += ["", f"Verdicts (the paper's labels, on the paired interval) after {g[SHORT]} and "
            f"after {g[LONG]} generations:", "",
            f"| comparison | after {g[SHORT]} (paired) | verdict | after {g[LONG]} (paired) | "
            "verdict | changes? |", "|---|---|---|---|---|---|"]
    for name, m in r["methods"].items():
        a, b = m[SHORT].get("vs_designer"), m[LONG].get("vs_designer")
        out.append(f"| {name} beats the designer | {vs(m[SHORT], 'designer')} | {_verdict(a)} | "
                   f"{vs(m[LONG], 'designer')} | {_verdict(b)} | {_changes(a, b)} |")
    for key in r["between"][SHORT]:
        a, b = r["between"][SHORT][key], r["between"][LONG][key]
        what = key.replace(" vs ", " beats ")
        out.append(f"| {what} | {pair(a)} | {_verdict(a)} | {pair(b)} | {_verdict(b)} | "
                   f"{_changes(a, b)} |")
    return out + ["", "Beyond the paper: the project's own question, not a claim of the "
                  "paper (not counted in the tally)."]


EXPERIMENT = Experiment(name="longer", title="Beyond the paper — longer evolution (ANT basis, "
                        "ANT primitives, FC; 4 robots)", conditions=conditions, run=run,
                        section=section, figure=figure, designer=add_designer_scores,
                        of_the_paper=False)
