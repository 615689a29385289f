"""Fig. 9, bucket brigades: the fraction of runs whose champion is a bucket-brigade solution
(SPEC §1.7, on relays: docs/decisions.md) per robot count and controller, and what the
hand-offs were worth.

``experiment`` makes the same experiment in another world (config overrides) and with other
team sizes: ``antjax.experiments.beyond.brigade_world`` asks whether brigades emerge where
they could pay.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial

import numpy as np

from antjax.experiments import figures
from antjax.experiments.experiment import Experiment
from antjax.experiments.paper import settings
from antjax.experiments.study import Study
from antjax.experiments.summaries import (
    add_designer,
    all_baselines,
    brigade_rules,
    held_out,
    paired_lists,
    relay_brigades,
    summary,
)
from antjax.experiments.tables import ci, num, pair, wilson_cell
from antjax.experiments.verdicts import (
    INCONCLUSIVE,
    claims,
    order_verdict,
    proportion_verdict,
)
from antjax.stats import fisher_exact, mean_ci, wilson

CONTROLLERS = {  # whose champions are searched for bucket brigades: label → overrides
    "ANT basis": [],
    "ANT primitives": settings.PRIMITIVES,
    "FC": ["controller=fc"],
}


Teams = Callable[[], tuple[int, ...]]  # the robot counts, read when the experiment runs


def paper_teams() -> tuple[int, ...]:
    """Fig. 9's robot counts (``settings.ROBOTS``)."""
    return settings.ROBOTS


def _by_controller(world: tuple[str, ...] = (),
                   teams: Teams = paper_teams) -> dict[tuple[str, int], list[str]]:
    """The conditions: (controller label, robots) → overrides (``world``'s first)."""
    return {(label, n): [*world, *settings.robots(n), *extra]
            for label, extra in CONTROLLERS.items() for n in teams()}


def conditions(study: Study, world: tuple[str, ...] = (),
               teams: Teams = paper_teams) -> list[list[str]]:
    """Every condition the experiment evolves: each controller at each robot count."""
    return list(_by_controller(world, teams).values())


RELAY_RULE = "net deliveries and a random team (issue 26)"  # a result made with this rule


def run(study: Study, world: tuple[str, ...] = (), teams: Teams = paper_teams) -> dict:
    """The probability that a run's champion is a bucket-brigade solution per robot count,
    for each of ``CONTROLLERS``: on relays against net deliveries and a random team in the
    same world (``summaries.relay_brigades``, docs/decisions.md) and, for reference, the gross
    relay share of each champion's evaluation (``bucket_brigade``) and SPEC §1.7's rule on
    hand-offs of any kind, which churn passes; the hand-designed controllers under the same
    rule as the null reference (none may qualify); and two ablations, every champion re-scored
    in a world where no robot can pick up units another robot dropped outside the dump
    (``world.handoffs = false``: what hand-offs of any kind, churn included, were worth) and
    in one where only pickups from another robot's relay offers are forbidden
    (``world.relays = false``: what the relays were worth), each the fitness lost, paired by
    seed; and the relays counted with the ring next to the dump as well (``world.relay_ring =
    1``; bookkeeping only, the episodes are the same), with the relay rule against a random
    team counted the same way. ``world``: overrides of every condition's world; ``teams``:
    the robot counts."""
    out, rules = {}, brigade_rules(study)
    for (label, n), overrides in _by_controller(world, teams).items():
        folders = study.runs(overrides)
        evals = held_out(study, folders)
        c = summary(study, folders, evals, all_baselines(study, overrides))
        units, null = study.config(overrides).world.n_resources, c["baselines"]["random"]
        relays = relay_brigades(c["per_run"]["relayed"], c["per_run"]["fitness"],
                                null["per_run"]["relayed"], units, rules)
        nulls = {name: relay_brigades(b["per_run"]["relayed"], b["per_run"]["fitness"],
                                      null["per_run"]["relayed"], units, rules)["brigade"]
                 for name, b in c["baselines"].items() if name != "random"}
        k, k_gross, runs = sum(relays["brigade"]), c["bucket_brigade_runs"], len(folders)
        k_any = int(sum(e["handoff_brigade"] for e in evals))
        ablated = [e["fitness"]["mean"] for e in held_out(study, folders, handoffs=False)]
        no_relays = [e["fitness"]["mean"] for e in held_out(study, folders, relays=False)]
        ring = [e["relayed"]["mean"] for e in held_out(study, folders, relay_ring=1)]
        null_ring = [study.baseline("random", overrides, seed, relay_ring=1)["relayed"]["mean"]
                     for seed in range(study.seeds)]
        ring_k = sum(relay_brigades(ring, c["per_run"]["fitness"], null_ring, units,
                                    rules)["brigade"])
        out.setdefault(label, {})[str(n)] = {
            "folders": c["folders"], "brigade_runs": k, "runs": runs, "probability": k / runs,
            "ci95": list(wilson(k, runs)), "brigade_per_run": relays["brigade"],
            "net_relay_share": mean_ci(relays["net_share"]), "null_brigades": nulls,
            "gross_brigade_runs": k_gross, "gross_ci95": list(wilson(k_gross, runs)),
            "handoff_brigade_runs": k_any, "handoff_probability": k_any / runs,
            "handoff_ci95": list(wilson(k_any, runs)),
            **{m: c[m] for m in c["per_run"]}, "per_run": c["per_run"],
            "baselines": c["baselines"],
            "no_handoffs_fitness": mean_ci(ablated), "no_handoffs_per_run": ablated,
            "handoffs_worth": paired_lists(c["per_run"]["fitness"], ablated),
            "no_relays_fitness": mean_ci(no_relays), "no_relays_per_run": no_relays,
            "relays_worth": paired_lists(c["per_run"]["fitness"], no_relays),
            "ring1_relayed": mean_ci(ring), "ring1_relayed_per_run": ring,
            "ring1_brigade_runs": ring_k, "ring1_ci95": list(wilson(ring_k, runs))}
    return {"robots": list(teams()), "controllers": out, "thresholds": rules,
            "relay_rule": RELAY_RULE, "world": list(world)}


def add_designer_scores(result: dict, study: Study, world: tuple[str, ...] = (),
                        teams: Teams = paper_teams) -> None:
    """The designer's scores into a result made before the designer existed."""
    by_label: dict[str, dict[str, list[str]]] = {}
    for (label, n), overrides in _by_controller(world, teams).items():
        by_label.setdefault(label, {})[str(n)] = overrides
    for label, overrides in by_label.items():
        add_designer(study, result["controllers"][label], overrides)


def _per_world_baselines(ax, robots, controllers: dict, metric: str) -> None:
    """Each baseline's ``metric`` per robot count, one line per distinct world among the
    controllers (the behaviour set changes what a baseline does), labelled with the
    controllers that share it."""
    for name in figures.BASELINE_STYLE:
        if not all(name in c["baselines"] for per_n in controllers.values()
                   for c in per_n.values()):
            continue
        curves: dict[tuple, tuple[list, list]] = {}
        for label, per_n in controllers.items():
            cis = [c["baselines"][name][metric] for c in per_n.values()]
            curves.setdefault(tuple(c["mean"] for c in cis), (cis, []))[1].append(label)
        for (cis, labels), marker in zip(curves.values(), ".x+*", strict=False):
            figures.reference(ax, robots, cis, name, "world of " + ", ".join(labels), marker)


def figure(r: dict) -> figures.Figure:
    """P(bucket-brigade champion) per robot count and controller (relay rule), and the two
    counts behind it — relayed deliveries and hand-offs of any kind per episode — beside the
    baselines of each controller's world."""
    fig, (prob, relays, handoffs) = figures.panels(3)
    robots, controllers = r["robots"], r["controllers"]
    width = 0.8 / len(controllers)
    for i, (label, per_n) in enumerate(controllers.items()):
        xs = np.arange(len(robots)) + (i - (len(controllers) - 1) / 2) * width
        m, err = figures.mean_err([{"mean": c["probability"], "ci95": c["ci95"]}
                                   for c in per_n.values()])
        prob.bar(xs, m, width, yerr=err, capsize=3, label=label)
        figures.errorbars(relays, robots, [c["relayed"] for c in per_n.values()], label=label)
        figures.errorbars(handoffs, robots, [c["handoffs"] for c in per_n.values()], label=label)
    title = "Fig. 9: bucket brigades" if not r.get("world") else "bucket brigades, " + ", ".join(
        r["world"])
    prob.set(xticks=np.arange(len(robots)), xticklabels=robots, ylim=(0, 1), xlabel="robots",
             ylabel="P(bucket-brigade champion), 95 % Wilson", title=title)
    prob.legend(fontsize=8)
    relays.axhline(r["thresholds"]["relay_units"], color="#d64541", linewidth=0.8,
                   label="brigade threshold (and a share of deliveries)")
    for ax, metric, ylabel in ((relays, "relayed", "relayed deliveries per episode"),
                               (handoffs, "handoffs", "hand-offs (any) per episode")):
        _per_world_baselines(ax, robots, controllers, metric)
        figures.robot_axis(ax, robots, xlabel="robots", ylabel=ylabel,
                           title=f"champions and baselines: {ylabel}")
        ax.legend(fontsize=6)
    return fig


def _rule_text(t: dict, new: bool) -> str:
    """The relay rule a result was made with (thresholds ``t``), and the rules shown beside
    it: issue 26's (``new``: net deliveries and a random team), or the gross share of
    deliveries of the results made before it."""
    spec = (f"SPEC §1.7's rule on hand-offs of any kind (ratio ≥ {t['brigade_ratio']}, "
            f"hand-offs ≥ {t['handoffs']})")
    if new:
        return (f"A champion is a bucket-brigade solution when, on its held-out scenarios, it "
                f"relays ≥ {t['relay_units']} units per episode, ≥ {t['relay_net_share']} per "
                "unit that ends in the dump (net deliveries; reshuffling inside the dump "
                f"inflates gross ones) and ≥ {t['relay_null_ratio']}× a random team in the same "
                "world and scenarios (docs/decisions.md). Beside it: the gross rule (relays ≥ "
                f"{t['relay_units']} and ≥ {t['relay_share']} of all deliveries) and {spec}.")
    return (f"A champion is a bucket-brigade solution when its mean relayed deliveries per "
            f"episode ≥ {t['relay_units']} and their share of deliveries ≥ {t['relay_share']} "
            "(the gross rule of the results made before issue 26's rule on net deliveries and "
            f"a random team, docs/decisions.md). Beside it: {spec}.")


def section(r: dict) -> list[str]:
    """The brigade rules, the table per controller and count (the rules, relays, hand-offs,
    the random baseline's, the ablation), the null controllers, and the paper's claims."""
    new = r.get("relay_rule") == RELAY_RULE
    world = ([f"Every condition in the world `{' '.join(r['world'])}` (the paper's world "
              "otherwise).", ""] if r.get("world") else [])
    out = [*world, _rule_text(r["thresholds"], new), "",
           "| controller | robots | P(brigade), relays [95 % Wilson] | P(brigade), gross relay "
           "share | P(brigade), any hand-off | relayed / episode | relays per net delivery | "
           "relay share (gross) | hand-offs (any) / episode | random: hand-offs, relayed | "
           "fitness lost without hand-offs (paired) | fitness lost without relays (paired) |",
           "|---|---:|---|---|---|---|---|---|---|---|---|---|"]
    for label, per_n in r["controllers"].items():
        for n, c in per_n.items():
            rnd = c["baselines"]["random"]
            gross = (wilson_cell(c["gross_brigade_runs"], c["runs"], c["gross_ci95"]) if new
                     else "(the rule)")
            net = ci(c["net_relay_share"]) if new else "n/a"
            out.append(f"| {label} | {n} | {wilson_cell(c['brigade_runs'], c['runs'], c['ci95'])}"
                       f" | {gross}"
                       f" | {wilson_cell(c['handoff_brigade_runs'], c['runs'], c['handoff_ci95'])}"
                       f" | {ci(c['relayed'], 2)} | {net} | {ci(c['relay_share'])} | "
                       f"{ci(c['handoffs'], 1)} | {num(rnd['handoffs']['mean'], 1)}, "
                       f"{num(rnd['relayed']['mean'], 2)} | {pair(c['handoffs_worth'])} | "
                       f"{_relays_worth(c)} |")
    nulls = [(n, name) for per_n in r["controllers"].values() for n, c in per_n.items()
             for name, passed in _null_passes(c, new).items() if any(passed)]
    out += ["", "Null controllers that pass the relay rule: "
            + (", ".join(f"{name} with {n} robots" for n, name in nulls) or "none") + "."]
    return out + _ring_table(r) + [""] + claims(_claims(r))


def _ring_table(r: dict) -> list[str]:
    """The relays next to the dump as their own ring: each condition's relays counted with
    ring 1 as well (``world.relay_ring = 1``), how many of them lie in it, and the relay rule
    on that count (none for results made before it)."""
    cells = [(label, n, c) for label, per_n in r["controllers"].items()
             for n, c in per_n.items() if "ring1_relayed" in c]
    if not cells:
        return []
    out = ["", "Relays handed over in the ring next to the dump (one cell out: the offer rule "
           "above starts at two) counted too, the same episodes:", "",
           "| controller | robots | relayed / episode, ring 1 counted | of them in ring 1 | "
           "P(brigade), ring 1 counted [95 % Wilson] |", "|---|---:|---|---|---|"]
    for label, n, c in cells:
        extra = c["ring1_relayed"]["mean"] - c["relayed"]["mean"]
        out.append(f"| {label} | {n} | {ci(c['ring1_relayed'], 2)} | {num(extra, 2)} | "
                   f"{wilson_cell(c['ring1_brigade_runs'], c['runs'], c['ring1_ci95'])} |")
    return out


def _null_passes(c: dict, new: bool) -> dict[str, list[bool]]:
    """Per hand-designed controller, which seeds pass the result's relay rule."""
    if new:
        return c["null_brigades"]
    return {name: b["bucket_brigade"] for name, b in c["baselines"].items()}


def _pooled(per_n: dict) -> tuple[int, int]:
    """Brigade champions and runs of one controller over the team sizes that can relay (> 1)."""
    teams = [c for n, c in per_n.items() if int(n) > 1]
    return sum(c["brigade_runs"] for c in teams), sum(c["runs"] for c in teams)


def _more_often(k: tuple[int, int], j: tuple[int, int]) -> tuple[str, str, float]:
    """Verdict of "k's runs are brigades more often than j's" (successes, runs) by Fisher's
    exact test (``proportion_verdict``)."""
    if k[0] == j[0] == 0:
        return (INCONCLUSIVE, "no brigade champion in either: nothing to compare",
                fisher_exact(*k, *j))
    return proportion_verdict(k, j)


def _claims(r: dict) -> list[tuple]:
    """The paper's claims: more robots, more brigades (each controller, smallest vs largest
    team that can relay); ANT with primitives forms more than with basis behaviours; fixed
    networks fail to use brigades; brigades make the group more efficient (the paired
    fitness lost when hand-offs are impossible, at the largest team)."""
    ctrl, rows = r["controllers"], []
    for label, per_n in ctrl.items():
        ns = [n for n in per_n if int(n) > 1]
        lo, hi = per_n[ns[0]], per_n[ns[-1]]
        rows.append((f"more robots, more brigades ({label})", "rising",
                     f"{ns[0]} robots {wilson_cell(lo['brigade_runs'], lo['runs'], lo['ci95'])}"
                     f" → {ns[-1]} robots "
                     f"{wilson_cell(hi['brigade_runs'], hi['runs'], hi['ci95'])}",
                     _more_often((hi["brigade_runs"], hi["runs"]),
                                 (lo["brigade_runs"], lo["runs"]))))
    pooled = {label: _pooled(per_n) for label, per_n in ctrl.items()}
    counts = {label: f"{label} {k}/{n}" for label, (k, n) in pooled.items()}
    prims, basis = "ANT primitives", "ANT basis"
    if {prims, basis} <= set(pooled):
        rows.append((f"{prims} forms more brigades than {basis}", "more",
                     f"brigade champions over teams of 2+ robots: {counts[prims]} vs "
                     f"{counts[basis]}", _more_often(pooled[prims], pooled[basis])))
    ants = [k for k in pooled if k.startswith("ANT")]
    if "FC" in pooled and ants:
        ant = max(ants, key=lambda k: pooled[k][0] / pooled[k][1])
        rows.append(("fixed networks fail to use brigades", "FC fewer than ANT",
                     f"brigade champions over teams of 2+ robots: {counts[ant]} vs "
                     f"{counts['FC']}", _more_often(pooled[ant], pooled["FC"])))
    for label, per_n in ctrl.items():
        n = max(per_n, key=int)
        c = per_n[n]
        rows.append((f"a bucket brigade makes the team more efficient ({label}, {n} robots)",
                     "beneficial", f"brigade champions {c['brigade_runs']}/{c['runs']}; relays "
                     f"{num(100 * c['relay_share']['mean'], 1)} % of deliveries; fitness − "
                     f"fitness without relays: {_relays_worth(c)}; without hand-offs of any "
                     f"kind: {pair(c['handoffs_worth'])}", _worth(c)))
    return rows


def _relays_worth(c: dict) -> str:
    """The paired fitness lost without relays, as text (results made before the relay
    ablation have none)."""
    return pair(c["relays_worth"]) if "relays_worth" in c else "n/a (made before it)"


def _worth(c: dict) -> tuple[str, str, float]:
    """A brigade's worth, read only where the champions are brigades: the fitness lost when
    only pickups from relay offers are forbidden (results made before that ablation: when
    every pickup of another robot's drop is, which churn also pays for)."""
    if c["brigade_runs"] == 0:
        return INCONCLUSIVE, ("no brigade champion: an ablation's loss is not what relays "
                              "are worth"), math.nan
    return order_verdict(c.get("relays_worth", c["handoffs_worth"]))


def experiment(name: str, title: str, world: tuple[str, ...] = (), teams: Teams = paper_teams,
               of_the_paper: bool = True) -> Experiment:
    """This experiment in ``world`` (overrides of every condition) with robot counts
    ``teams``, as command ``name`` under ``title``."""
    where = {"world": tuple(world), "teams": teams}
    return Experiment(name=name, title=title, conditions=partial(conditions, **where),
                      run=partial(run, **where), section=section, figure=figure,
                      designer=partial(add_designer_scores, **where), of_the_paper=of_the_paper)


EXPERIMENT = experiment("fig9", "Fig. 9 — bucket brigades")
