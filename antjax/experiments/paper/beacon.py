"""Fig. 10, the beacon: beacon on / off × long / short episodes, with the team of
``settings.TEAM`` robots; "the beacon helps, substantially when time is short"."""

from __future__ import annotations

import itertools

from antjax.experiments import figures
from antjax.experiments.experiment import Experiment
from antjax.experiments.paper import settings
from antjax.experiments.study import Study
from antjax.experiments.summaries import add_designer, condition, paired_runs
from antjax.experiments.tables import condition_table, pair
from antjax.experiments.verdicts import claims, order_verdict
from antjax.stats import paired


def _label(on: bool, t: int) -> str:
    """A condition's key in the result."""
    return f"beacon {'on' if on else 'off'}, T={t}"


def _by_beacon() -> dict[tuple[bool, int], list[str]]:
    """The conditions: (beacon on, episode length) → overrides."""
    return {(on, t): [f"world.beacon_on={str(on).lower()}", f"world.timesteps={t}",
                      *settings.robots(settings.TEAM)]
            for on, t in itertools.product((True, False), (settings.LONG, settings.SHORT))}


def conditions(study: Study) -> list[list[str]]:
    """Every condition the experiment evolves."""
    return list(_by_beacon().values())


def run(study: Study) -> dict:
    """Beacon on / off for long and short episodes; on vs off paired by seed at each episode
    length."""
    out = {}
    for (on, t), overrides in _by_beacon().items():
        out[_label(on, t)] = condition(study, overrides) | {"beacon_on": on, "timesteps": t}
    on_vs_off = {str(t): paired_runs(out[_label(True, t)], out[_label(False, t)])
                 for t in (settings.LONG, settings.SHORT)}
    return {"conditions": out, "on_vs_off": on_vs_off}


def add_designer_scores(result: dict, study: Study) -> None:
    """The designer's scores into a result made before the designer existed."""
    add_designer(study, result["conditions"],
                 {_label(*k): overrides for k, overrides in _by_beacon().items()})


def figure(r: dict) -> figures.Figure:
    """The training curves of the four conditions, and their held-out fitness with the
    baselines'."""
    return figures.curves_and_held_out(r["conditions"], "Fig. 10: beacon on / off")


def section(r: dict) -> list[str]:
    """The paper's claim, "the beacon helps, substantially when time is short", as the
    interaction it is: (on − off at the short length) − (on − off at the long), paired by
    seed; and the beacon's effect at the short length itself."""
    (long_t, long_d), (short_t, short_d) = r["on_vs_off"].items()
    runs = {k: c["per_run"]["fitness"] for k, c in r["conditions"].items()}

    def effect(t):
        return [a - b for a, b in zip(runs[f"beacon on, T={t}"], runs[f"beacon off, T={t}"],
                                      strict=True)]
    inter = paired(effect(short_t), effect(long_t))
    rows = [(f"the beacon helps when time is short (T = {short_t})", "substantial",
             f"on − off: {pair(short_d)}", order_verdict(short_d)),
            (f"it helps more when time is short (T = {short_t}) than long (T = {long_t})",
             "interaction > 0", f"(on − off at {short_t}) − (on − off at {long_t}): "
             f"{pair(inter)}; on − off at {long_t}: {pair(long_d)}", order_verdict(inter))]
    return condition_table(r["conditions"], "condition") + [""] + claims(rows)


EXPERIMENT = Experiment(name="fig10", title="Fig. 10 — beacon on / off, long and short episodes",
                        conditions=conditions, run=run, section=section, figure=figure,
                        designer=add_designer_scores)
