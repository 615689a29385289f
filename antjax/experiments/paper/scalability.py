"""Fig. 8, scalability and hybrid training: champions evolved with n robots (basis behaviours
and primitives), by hybrid training on 1 and n_max robots together, and fixed-topology
networks (FC) evolved with n robots, each evaluated with 1..16 robots.

The FC runs are Fig. 9's (the same folders): §5.3's "fixed neural networks show limited
scalability" is a claim on Fig. 8's measure, so it is tested here."""

from __future__ import annotations

import numpy as np

from antjax.experiments import figures
from antjax.experiments.experiment import Experiment
from antjax.experiments.paper import settings
from antjax.experiments.study import Study
from antjax.experiments.summaries import (
    DESIGNER,
    all_baselines,
    baseline_summary,
    held_out,
    paired_lists,
)
from antjax.experiments.tables import BASELINE_NAMES, ci, count, num, pair
from antjax.experiments.verdicts import all_of, check_verdict, claims, order_verdict
from antjax.stats import mean_ci, paired
from antjax.world.scripted import BASELINES

HYBRID = "hybrid"  # label prefix of the hybrid-training rows
KINDS = (("basis", []), ("primitives", settings.PRIMITIVES))  # behaviour sets: overrides
FIXED = ["controller=fc"]  # the fixed networks of §5.3's claim (basis behaviours, as Fig. 9's)
FIXED_CLAIM = "fixed networks show limited scalability"  # its rows' first words
COLLISION_CLAIM = "a controller trained alone lacks collision avoidance"  # §5.2's, likewise
TRAINED = {  # a result's trained kind → its title, the world of its baselines, its bars' colour
    "basis": ("ANT, basis behaviours", "basis", "#3f6fd8"),
    "primitives": ("ANT, behaviour primitives", "primitives", "#e8833a"),
    "fc": ("fixed networks (FC), basis behaviours", "basis", "#4a9a5b"),
}


def _hybrids(study: Study) -> dict[str, list[str]]:
    """The hybrid trainings on the fewest and most robots: the equal-weight mean over the two
    counts (the paper's), the minimum, and the mean of each count's fitness divided by the
    designer's at that count (so the one-robot term weighs as much as it is hard; the
    designer's means on seed 0's held-out scenarios, as the scalability's reference)."""
    lo, hi = min(settings.ROBOTS), max(settings.ROBOTS)
    both = [f"world.n_robots={hi}", f"evaluation.robot_counts=[{lo}, {hi}]"]
    designer = [study.baseline(DESIGNER, settings.robots(n), 0)["fitness"]["mean"]
                for n in (lo, hi)]
    weights = ", ".join(f"{_significant(1 / max(g, 1e-3))}" for g in designer)
    return {f"{HYBRID} mean {lo}+{hi}": both,
            f"{HYBRID} min {lo}+{hi}": [*both, 'evaluation.robot_combine="min"'],
            f"{HYBRID} designer-normalised {lo}+{hi}": [*both,
                                                        f"evaluation.robot_weights=[{weights}]"]}


def _significant(x: float, digits: int = 3) -> float:
    """``x`` rounded to ``digits`` significant digits (stable folder names)."""
    return float(f"{x:.{digits}g}")


def _trained(study: Study) -> tuple[dict, dict, dict]:
    """The trained conditions: label → overrides, ANT with basis behaviours (with the
    hybrids), ANT with behaviour primitives, and FC."""
    return ({str(n): settings.robots(n) for n in settings.ROBOTS} | _hybrids(study),
            {str(n): [*settings.robots(n), *settings.PRIMITIVES] for n in settings.ROBOTS},
            {str(n): [*settings.robots(n), *FIXED] for n in settings.ROBOTS})


def conditions(study: Study) -> list[list[str]]:
    """Every condition the experiment evolves: the trained conditions of ANT's two behaviour
    sets and of FC."""
    return [o for rows in _trained(study) for o in rows.values()]


def _rows(study: Study, trained: dict[str, list[str]]) -> tuple[dict, list[str]]:
    """Each trained condition's champions evaluated with every robot count (label → count →
    the fitness's mean and interval, ``per_run`` its values and ``blocked_per_run`` the
    runs' blocked ratios, the share of attempted moves that were blocked); and the run
    folders they come from."""
    rows, runs = {}, []
    for label, overrides in trained.items():
        folders = study.runs(overrides)
        runs += [str(f) for f in folders]
        rows[label] = {}
        for m in map(str, settings.ROBOTS):
            evals = held_out(study, folders, n_robots=int(m))
            fitness = [e["fitness"]["mean"] for e in evals]
            rows[label][m] = mean_ci(fitness) | {
                "per_run": fitness, "blocked_per_run": [e["blocked_ratio"]["mean"] for e in evals]}
    return rows, runs


def _baseline_fitness(study: Study, extra: list[str]) -> dict:
    """Each baseline's held-out fitness at every robot count, in the world of the behaviour
    set ``extra``."""
    return {name: {str(m): all_baselines(study, [*settings.robots(m), *extra])[name]["fitness"]
                   for m in settings.ROBOTS} for name in BASELINES}


def run(study: Study) -> dict:
    """Champions trained with n robots (ANT with basis behaviours and primitives, FC) and by
    hybrid training on 1 and n_max robots (three weightings, basis behaviours), each evaluated
    with 1..16 robots; the baselines at every count; each trained condition's scalability
    against the designer (``scalability_fields``); paired tests of the paper's claims — teams
    trained with more robots do worse alone, primitives beat basis behaviours, hybrids scale
    best, fixed networks scale worse than ANT, a lone robot's controller lacks collision
    avoidance (with n_max robots its moves are blocked more often than those of the controller
    trained with them) — and of each hybrid against the specialist at 1 and at n_max robots;
    the hybrid weighting chosen."""
    robots = settings.ROBOTS
    (basis, basis_runs), (prims, prims_runs), (fc, fc_runs) = (
        _rows(study, trained) for trained in _trained(study))
    baselines = {kind: _baseline_fitness(study, extra) for kind, extra in KINDS}
    alone = {name: {n: paired_lists(rows[n]["1"]["per_run"], rows["1"]["1"]["per_run"])
                    for n in map(str, robots[1:])}
             for name, rows in (("basis", basis), ("primitives", prims))}
    lo, hi = str(min(robots)), str(max(robots))
    hybrids = [label for label in basis if label.startswith(HYBRID)]
    hybrid_vs = {label: {m: paired_lists(basis[label][m]["per_run"], basis[m][m]["per_run"])
                         for m in (lo, hi)} for label in hybrids}
    blocked = {name: paired_lists(rows[lo][hi]["blocked_per_run"], rows[hi][hi]["blocked_per_run"])
               for name, rows in (("basis", basis), ("primitives", prims))}
    return {"robots": list(robots), "folders": basis_runs + prims_runs + fc_runs,
            "trained": basis, "trained_primitives": prims, "trained_fc": fc,
            "greedy": baselines["basis"]["greedy"],
            "baselines": baselines, "trained_n_alone_vs_trained_1": alone,
            "primitives_vs_basis": {m: paired_lists(prims[m][m]["per_run"], basis[m][m]["per_run"])
                                    for m in map(str, robots)},
            "hybrid_vs_specialist": hybrid_vs, "one_robot_blocked_vs_team": blocked,
            **scalability_fields({"basis": basis, "primitives": prims, "fc": fc},
                                 baselines["basis"]["designer"])}


def _trained_kinds(r: dict) -> dict[str, dict]:
    """A result's trained rows by kind ("basis", "primitives", and "fc" where the result has
    FC runs: results made before them have not)."""
    kinds = {"basis": r["trained"], "primitives": r["trained_primitives"]}
    return kinds | ({"fc": r["trained_fc"]} if "trained_fc" in r else {})


def scalability_fields(trained: dict[str, dict], reference: dict) -> dict:
    """Scalability against ``reference`` (a baseline's fitness per count, the designer's;
    scripted, so the same whatever the behaviour set or controller) of ``trained`` (kind →
    label → row, ``_trained_kinds``): each trained condition's scores
    (``scalability_scores``), each hybrid's paired difference from every specialist's, the
    hybrid weighting chosen, and (with FC) ANT basis − FC per trained count, paired by
    seed."""
    basis = trained["basis"]
    hybrids = [label for label in basis if label.startswith(HYBRID)]
    specialists = [label for label in basis if label not in hybrids]
    scores = {kind: {label: scalability_scores(row, reference) for label, row in rows.items()}
              for kind, rows in trained.items()}
    vs_fixed = {n: paired_lists(scores["basis"][n], v) for n, v in scores.get("fc", {}).items()}
    return {"scalability_reference": "designer",
            "scalability": {kind: {label: mean_ci(v) | {"per_run": v}
                                   for label, v in by_label.items()}
                            for kind, by_label in scores.items()},
            "hybrid_vs_specialists_scalability": {
                h: {m: paired_lists(scores["basis"][h], scores["basis"][m]) for m in specialists}
                for h in hybrids},
            "hybrid_choice": hybrid_choice({h: scores["basis"][h] for h in hybrids}),
            **({"ant_vs_fc_scalability": vs_fixed} if "fc" in trained else {})}


def scalability_scores(row: dict, reference: dict) -> list[float]:
    """A trained condition's scalability, per run: the worst over the evaluated robot counts
    of its champion's held-out fitness divided by a baseline's mean at that count
    (``row[m]["per_run"]``, ``reference[m]["mean"]`` per count ``m``; the designer's). Dividing
    by a designer puts a lone robot's 0.4 and a team's 0.99 on one scale; the worst count is
    what a controller meant for any team size is worth."""
    counts = list(row)
    return [min(row[m]["per_run"][i] / max(reference[m]["mean"], 1e-3) for m in counts)
            for i in range(len(row[counts[0]]["per_run"]))]


def hybrid_choice(scores: dict[str, list[float]]) -> dict:
    """The choice among hybrid weightings: the one with the highest mean scalability
    (``scalability_scores`` per run, by label)."""
    means = {label: float(np.mean(v)) for label, v in scores.items()}
    return {"scalability": means, "chosen": max(means, key=means.get) if means else None}


def add_designer_scores(result: dict, study: Study) -> None:
    """The designer's scores into a result made before the designer existed: its fitness at
    every count in each behaviour set's world, and the scalability against it."""
    for kind, extra in KINDS:
        result["baselines"][kind][DESIGNER] = {
            str(m): baseline_summary(study, DESIGNER, [*settings.robots(m), *extra])["fitness"]
            for m in settings.ROBOTS}
    result.update(scalability_fields(_trained_kinds(result),
                                     result["baselines"]["basis"][DESIGNER]))


def figure(r: dict) -> figures.Figure:
    """Each trained condition's held-out fitness at every evaluated count (ANT with basis
    behaviours and with primitives, FC: a panel each) with the baselines'; every trained
    condition's scalability."""
    kinds = _trained_kinds(r)
    fig, axes = figures.panels(len(kinds) + 1, 5.5)
    for ax, (kind, trained) in zip(axes, kinds.items(), strict=False):
        title, world, _ = TRAINED[kind]
        for label, row in trained.items():
            hybrid = label.startswith(HYBRID)
            figures.errorbars(ax, r["robots"], [row[str(m)] for m in r["robots"]],
                              label=label if hybrid else f"trained with {label}",
                              linestyle="--" if hybrid else "-")
        for name in figures.BASELINE_STYLE:
            if name in r["baselines"][world]:
                figures.reference(ax, r["robots"], [r["baselines"][world][name][str(m)]
                                                    for m in r["robots"]], name)
        figures.robot_axis(ax, r["robots"], xlabel="robots evaluated",
                           ylabel="champion fitness, held out (95 % CI)",
                           title=f"Fig. 8: scalability, {title}")
        ax.legend(fontsize=7)
    scores = [(label if label.startswith(HYBRID) else f"trained with {label}", kind, ci)
              for kind, by_label in r["scalability"].items() for label, ci in by_label.items()]
    m, err = figures.mean_err([ci for *_, ci in scores])
    bars = axes[-1]
    bars.barh(np.arange(len(scores)), m, xerr=err, capsize=3,
              color=[TRAINED[kind][2] for _, kind, _ in scores])
    bars.set_yticks(np.arange(len(scores)), [f"{label} ({kind})" for label, kind, _ in scores],
                    fontsize=7)
    bars.invert_yaxis()
    ref = r.get("scalability_reference", "greedy")
    bars.axvline(1.0, **figures.BASELINE_STYLE[ref])
    bars.set(xlabel=f"worst count's fitness ÷ the {ref}'s (95 % CI; {ref} = 1)",
             title="scalability of each trained condition")
    return fig


def section(r: dict) -> list[str]:
    """Every trained condition evaluated with every robot count, its scalability, and the
    paper's claims (trained with more robots, worse alone; primitives beat basis behaviours;
    hybrids scale best; a lone robot's controller lacks collision avoidance; fixed networks
    scale worse than ANT; each where the result has its fields), the hybrids against the
    specialists, the weighting chosen."""
    robots = [str(m) for m in r["robots"]]
    lo, hi = robots[0], robots[-1]
    ref = r.get("scalability_reference", "greedy")
    out = [f"Scalability = the worst over {lo}–{hi} robots of a champion's held-out fitness ÷ "
           f"the {ref}'s at that count (per run, then mean and interval; the {ref} itself is "
           "1).", ""]
    for kind, trained in _trained_kinds(r).items():
        title, world, _ = TRAINED[kind]
        out += [f"**{title}** (rows: trained with; columns: evaluated with)", "",
                "| trained | " + " | ".join(count(m, "robot") for m in robots)
                + " | scalability |",
                "|---|" + "---|" * (len(robots) + 1)]
        for label, row in trained.items():
            out.append(f"| {label} | " + " | ".join(ci(row[m]) for m in robots)
                       + f" | {ci(r['scalability'][kind][label], 2)} |")
        out += [f"| {name} (baseline) | " + " | ".join(ci(r["baselines"][world][name][m])
                                                   for m in robots)
                + f" | {'1' if name == ref else '—'} |"
                for name in BASELINE_NAMES if name in r["baselines"][world]]
        out.append("")
    rows = []
    for kind, by_n in r["trained_n_alone_vs_trained_1"].items():
        rows += [(f"teams trained with {n} robots do worse alone ({kind})", "worse",
                  f"(trained {n}) − (trained 1), 1 robot: {pair(d)}", order_verdict(d, -1))
                 for n, d in by_n.items()]
    rows += [(f"behaviour primitives beat basis behaviours ({count(m, 'robot')})", "higher",
              f"primitives − basis, trained and evaluated with {m}: {pair(d)}", order_verdict(d))
             for m, d in r["primitives_vs_basis"].items()]
    rows += _team_claims(r, robots)
    for kind, d in r.get("one_robot_blocked_vs_team", {}).items():
        rows.append((f"{COLLISION_CLAIM} ({kind})",
                     "blocked more", f"blocked ratio with {hi} robots, (trained {lo}) − "
                     f"(trained {hi}): {pair(d)}", order_verdict(d)))
    rows += [(f"{FIXED_CLAIM} (trained with {count(n, 'robot')})", "below ANT's",
              f"ANT basis − FC, scalability, both trained with {n}: {pair(d)}",
              order_verdict(d)) for n, d in r.get("ant_vs_fc_scalability", {}).items()]
    scores = r["scalability"]["basis"]
    for label, by_m in r["hybrid_vs_specialists_scalability"].items():
        best = max(by_m, key=lambda m: scores[m]["mean"])
        rows.append((f"{label} shows the best scalability", "best",
                     f"{ci(scores[label], 2)}; − the best-scaling specialist (trained {best}): "
                     f"{pair(by_m[best])}",
                     all_of([order_verdict(d) for d in by_m.values()],
                            "the hybrid − each specialist")))
    for label, by_m in r["hybrid_vs_specialist"].items():
        rows += [(f"{label} keeps the one-robot skill", "—",
                  f"{label} − trained {lo}, at {lo} robot: {pair(by_m[lo])}",
                  _not_worse(by_m[lo])),
                 (f"{label} vs trained {hi}, at {hi} robots", "—", pair(by_m[hi]),
                  _not_worse(by_m[hi]))]
    choice = r["hybrid_choice"]
    if choice["chosen"]:
        out += ["Hybrid weightings by mean scalability: "
                + ", ".join(f"{k} {num(v, 2)}" for k, v in choice["scalability"].items())
                + f"; chosen: **{choice['chosen']}**.", ""]
    return out + claims(rows)


def _team_claims(r: dict, robots: list[str]) -> list[tuple]:
    """§5.2 / Fig. 8's claims on team sizes, both behaviour sets, paired by seed (champions of
    one seed are scored on the same held-out scenarios): a few robots are understaffed
    (trained and evaluated with 1 < with the middle count, 4); a controller trained for one
    robot gains little in a team (trained 1 < trained n, both evaluated with n); controllers
    evaluated beyond their training count decline (trained n at the largest team < trained n
    at n, n ≥ 4)."""
    rows, lo, mid, hi = [], robots[0], robots[len(robots) // 2], robots[-1]
    for kind, key in (("basis", "trained"), ("primitives", "trained_primitives")):
        def diff(a, ma, b, mb, t=r[key]):
            return paired(t[a][ma]["per_run"], t[b][mb]["per_run"])
        d = diff(mid, mid, lo, lo)
        rows.append((f"few robots are understaffed ({kind})", f"low with {count(lo, 'robot')}",
                     f"(trained {mid}, {mid} robots) − (trained {lo}, {count(lo, 'robot')}): "
                     f"{pair(d)}", order_verdict(d)))
        for n in robots[1:]:
            d = diff(lo, n, n, n)
            rows.append((f"a {lo}-robot controller gains little in a team of {n} ({kind})",
                         "below the team-trained", f"(trained {lo}) − (trained {n}), "
                         f"{n} robots: {pair(d)}", order_verdict(d, -1)))
        for n in [m for m in robots if int(mid) <= int(m) < int(hi)]:
            d = diff(n, hi, n, n)
            rows.append((f"beyond its training count a controller declines (trained {n}, "
                         f"{kind})", "lower", f"(at {hi} robots) − (at {n}): {pair(d)}",
                         order_verdict(d, -1)))
    return rows


def _not_worse(d: dict | None) -> tuple[str, str, float]:
    """The project's check "a hybrid is no worse than the specialist": the paired interval
    reaches 0."""
    if d is None:
        return check_verdict(False, "fewer than two seeds")
    if d["ci95"][1] >= 0:
        return check_verdict(True, "no worse: the paired 95 % interval reaches 0 or above")
    return check_verdict(False, "worse: the whole paired 95 % interval is below 0")


EXPERIMENT = Experiment(name="fig8", title="Fig. 8 — scalability, and hybrid training",
                        conditions=conditions, run=run, section=section, figure=figure,
                        designer=add_designer_scores)
