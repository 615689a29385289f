"""Co-evolved task cues: fixed cues vs cues co-evolved with the controller (the beacon's
position and the partition lines in the genome) from random layouts and from the designed
one, with one fixed random layout as the control, for long and short episodes."""

from __future__ import annotations

from antjax.experiments import figures
from antjax.experiments.experiment import Experiment
from antjax.experiments.paper import settings
from antjax.experiments.study import Study
from antjax.experiments.summaries import (
    add_designer,
    all_baselines,
    held_out,
    paired_runs,
    summary,
)
from antjax.experiments.tables import condition_table, pair
from antjax.experiments.verdicts import REPRODUCED, check_verdict, claims, order_verdict

CONTROL = "fixed random layout"  # the control: cue genes that never mutate
BASE = "fixed designed cues"  # what every other cue condition is compared with
CUES = {  # condition label: overrides (the team's robots; the episode length is added)
    BASE: [],
    "co-evolved from random": ["cues.evolve=true"],
    "co-evolved from designed": ["cues.evolve=true", 'cues.init="designed"'],
    CONTROL: ["cues.evolve=true", "cues.layout_seed=1", "cues.p_mutation=0.0"],
}


def _label(t: int, name: str) -> str:
    """A condition's key in the result."""
    return f"{name}, T={t}"


def _by_cues() -> dict[tuple[int, str], list[str]]:
    """The conditions: (episode length, condition label) → overrides."""
    return {(t, name): [f"world.timesteps={t}", *settings.robots(settings.TEAM), *extra]
            for t in (settings.LONG, settings.SHORT) for name, extra in CUES.items()}


def conditions(study: Study) -> list[list[str]]:
    """Every condition the experiment evolves."""
    return list(_by_cues().values())


def run(study: Study) -> dict:
    """Every cue condition at both episode lengths; the champions' layouts; each condition
    paired by seed with the fixed designed cues."""
    out, vs_fixed = {}, {}
    for (t, name), overrides in _by_cues().items():
        key, evolved = _label(t, name), bool(CUES[name])
        folders = study.runs(overrides)
        evals = held_out(study, folders)
        out[key] = summary(study, folders, evals, all_baselines(study, overrides)) | {
            "evolved": evolved, "control": name == CONTROL, "timesteps": t,
            "layouts": [e["cues"] for e in evals] if evolved else None}
        if evolved:  # the fixed designed cues come first at each length
            vs_fixed[key] = paired_runs(out[key], out[_label(t, BASE)])
    w = study.base.world
    return {"conditions": out, "vs_fixed_designed": vs_fixed, "grid": [w.width, w.height],
            "dump": [*w.dump_origin, w.dump_size]}


def add_designer_scores(result: dict, study: Study) -> None:
    """The designer's scores into a result made before the designer existed."""
    add_designer(study, result["conditions"],
                 {_label(*k): overrides for k, overrides in _by_cues().items()})


def figure(r: dict) -> figures.Figure:
    """Held-out fitness of every cue condition with the baselines'; the champions' evolved
    beacon positions on the grid, beside the dumping area and the designed beacon."""
    fig, (a, b) = figures.panels(2, 6)
    cond = r["conditions"]
    figures.bars_with_baselines(a, cond, "champion fitness, held out (95 % CI)",
                                "fixed vs co-evolved cues")
    a.tick_params(axis="x", rotation=60, labelsize=7)
    (w, h), (ox, oy, size) = r["grid"], r["dump"]
    figures.square(b, ox, oy, size, edgecolor="#3f6fd8", label="dumping area")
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


def section(r: dict) -> list[str]:
    """Each condition against the fixed designed cues: co-evolved cues should help (the
    paper's claim), the control — a fixed random layout — should do worse (cue placement
    matters)."""
    rows = []
    for k, d in r["vs_fixed_designed"].items():
        if r["conditions"][k].get("control"):
            v = order_verdict(d, direction=-1)
            rows.append((f"{k} vs fixed designed cues", "(control) the placement of the cues "
                         "matters: a fixed random layout does worse", pair(d),
                         check_verdict(v[0] == REPRODUCED, v[1])))
        else:
            rows.append((f"{k} vs fixed designed cues", "co-evolved cues help under time "
                         "pressure", pair(d), order_verdict(d)))
    layouts = []
    for k, c in r["conditions"].items():
        if c["layouts"]:
            inside = sum(_beacon_inside(lay["beacon"], r["dump"]) for lay in c["layouts"])
            lines = [len(lay["columns"]) + len(lay["rows"]) for lay in c["layouts"]]
            layouts.append(f"- {k}: beacons {[lay['beacon'] for lay in c['layouts']]}, "
                           f"{inside} of {len(c['layouts'])} inside the dumping area; lines per "
                           f"champion {lines}")
    return condition_table(r["conditions"], "condition") + [""] + claims(rows) + [""] + layouts


def _beacon_inside(vertex, dump) -> bool:
    x, y = vertex
    ox, oy, size = dump
    return ox < x < ox + size and oy < y < oy + size


EXPERIMENT = Experiment(name="cues", title="Co-evolved task cues vs fixed cues (4 robots)",
                        conditions=conditions, run=run, section=section, figure=figure,
                        designer=add_designer_scores)
