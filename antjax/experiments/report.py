"""docs/results.md from the experiments' JSON: every number and every verdict is computed here.

``render(results, scale)`` takes the JSON results of ``paper.run_experiment`` (a dict name →
result; missing experiments are listed as not run) and returns the Markdown of
docs/results.md. Nothing in the text is typed by hand: a claim of the paper is a rule on the
JSON (a paired difference between conditions that share seeds, an ordering, a level), and its
verdict follows from the numbers:

- **reproduced** — the paired difference has the paper's sign and its 95 % t-interval
  excludes 0 (for a level: the paper's value lies in our 95 % interval; for two proportions,
  such as solutions or brigades per run: their Wilson intervals separate);
- **weaker** — the paper's sign, but the interval includes 0 (or the level is below the
  paper's interval, or the Wilson intervals overlap);
- **not reproduced** — the opposite sign (or nothing to compare, e.g. no run solves).
"""

from __future__ import annotations

import math
import re

from antjax.experiments.study import SCALES
from antjax.stats import wilson

PAPER_EPISODES_PER_RUN = 100 * (SCALES["paper"].generations + 1) * 100  # P × (G + 1) × S
REPRODUCED, WEAKER, NOT_REPRODUCED = "reproduced", "weaker", "not reproduced"
VERDICTS = (REPRODUCED, WEAKER, NOT_REPRODUCED)


def _num(x: float, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    return f"{x:.{digits}f}".replace("-", "−")


def ci(d: dict, digits: int = 3, scale: float = 1.0) -> str:
    """``mean [lo, hi]`` of a ``stats.mean_ci`` dict."""
    lo, hi = d["ci95"]
    return (f"{_num(scale * d['mean'], digits)} [{_num(scale * lo, digits)}, "
            f"{_num(scale * hi, digits)}]")


def pair(d: dict | None) -> str:
    """A ``stats.paired`` dict as text: difference, interval, t, p, sign-flip p."""
    if d is None:
        return "n/a (one seed)"
    lo, hi = d["ci95"]
    sign = "+" if d["mean_difference"] >= 0 else ""
    return (f"{sign}{_num(d['mean_difference'])} [{_num(lo)}, {_num(hi)}], "
            f"t{_sub(d['df'])} = {_num(d['t'], 2)}, p = {_num(d['p_t'], 3)}, "
            f"sign-flip p = {_num(d['p_sign_flip'], 3)}")


def _sub(n: int) -> str:
    return str(n).translate(str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉"))


def order_verdict(d: dict | None, direction: int = 1) -> tuple[str, str]:
    """Verdict on "a > b" (``direction`` 1) or "a < b" (−1) from the paired a − b."""
    if d is None:
        return NOT_REPRODUCED, "fewer than two seeds: nothing to compare"
    m, lo = direction * d["mean_difference"], min(direction * v for v in d["ci95"])
    if m > 0 and lo > 0:
        return REPRODUCED, "the paired 95 % interval excludes 0"
    if m > 0:
        return WEAKER, "the paper's direction, but the paired 95 % interval includes 0"
    return NOT_REPRODUCED, "the paired mean difference has the opposite sign"


def _claims(rows: list[tuple[str, str, str, tuple[str, str]]]) -> list[str]:
    """A Markdown table of claims: (paper says, paper value, ours, (verdict, reason))."""
    out = ["| the paper | paper | this project | verdict | why |", "|---|---|---|---|---|"]
    out += [f"| {a} | {b} | {c} | **{v}** | {why} |" for a, b, c, (v, why) in rows]
    return out


def _tally(lines: list[str]) -> dict[str, int]:
    """How many claims of each verdict the rendered lines of a section hold."""
    found = [m.group(1) for line in lines
             if (m := re.search(r"\| \*\*(" + "|".join(VERDICTS) + r")\*\* \|", line))]
    return {v: found.count(v) for v in VERDICTS}


def _baseline_cells(cond: dict) -> str:
    b = cond.get("baselines", {})
    return " · ".join(f"{name} {ci(b[name]['fitness'])}" for name in ("greedy", "random")
                      if name in b)


def _condition_table(conditions: dict, label: str) -> list[str]:
    out = [f"| {label} | champions' held-out fitness [95 % CI] | per run | held-out solutions "
           "(fitness > threshold) | vs greedy (paired) | baselines | still rising at the end? |",
           "|---|---|---|---|---|---|---|"]
    for name, c in conditions.items():
        runs = ", ".join(_num(v) for v in c["fitness_per_run"])
        out.append(f"| {name} | {ci(c['fitness'])} | {runs} | "
                   f"{c['held_out_solutions']} of {len(c['fitness_per_run'])} | "
                   f"{pair(c['vs_greedy'])} | {_baseline_cells(c)} | {_rising(c)} |")
    return out


def _count(n: str, noun: str) -> str:
    """``n`` (a result key, e.g. "1" or "16") with ``noun`` singular or plural."""
    return f"{n} {noun}{'' if n == '1' else 's'}"


def _rising(c: dict) -> str:
    """Whether a condition's best-so-far curves still rose over their last quarter
    (``paper.plateau``'s trend), with the gain: mean over runs [95 % CI]."""
    p = c["plateau"]
    word = {"rising": "yes", "plateau": "no: plateau", "unclear": "unclear"}[p["trend"]]
    return f"{word} (+{ci(p['gain'])} over the last quarter)"


def _beats_greedy(conditions: dict) -> list[tuple]:
    """Claim rows "evolution beats a designer": each condition's champions − greedy, paired."""
    return [(f"evolution beats a designer ({name})", "—",
             f"ANT − greedy: {pair(c['vs_greedy'])}", order_verdict(c["vs_greedy"]))
            for name, c in conditions.items()]


def _density(r: dict) -> list[str]:
    cond, best = r["conditions"], str(r["optimal_robots"])
    lo, hi = str(min(r["robots"])), str(max(r["robots"]))
    rows = [("fitness rises with robots up to an optimal density", "optimum inside 1..16",
             f"optimum at {best} robots; {best} − {lo}: {pair(r['optimum_vs'].get(lo))}",
             order_verdict(r["optimum_vs"].get(lo)) if best != lo else
             (NOT_REPRODUCED, "the optimum is one robot")),
            ("beyond it, more robots reduce fitness (antagonism)", "falls after the optimum",
             f"{best} − {hi}: {pair(r['optimum_vs'].get(hi))}" if best != hi else
             f"the optimum is the largest team tried ({hi} robots): no fall seen",
             order_verdict(r["optimum_vs"].get(hi)) if best != hi else
             (NOT_REPRODUCED, "the optimum is the largest team"))]
    rows += _beats_greedy({_count(n, "robot"): c for n, c in cond.items()})
    antagonism = ["| robots | units taken out of the dump / episode | blocked ratio |",
                  "|---:|---:|---:|"]
    antagonism += [f"| {n} | {ci(c['removed'], 1)} | {ci(c['blocked_ratio'])} |"
                   for n, c in cond.items()]
    return (_condition_table({_count(n, "robot"): c for n, c in cond.items()}, "robots")
            + [""] + antagonism + [""] + _claims(rows))


def _solutions(r: dict) -> list[str]:
    """Fig. 7: solutions per method on held-out and training scenarios, held-out fitness, the
    methods seed by seed (wins, paired differences) and the paper's claims about them."""
    methods = r["methods"]
    table = ["| method | solved on held-out scenarios [95 % Wilson] | solved on training "
             "scenarios | held-out fitness [95 % CI] | per run | vs greedy (paired) | still "
             "rising at the end? |", "|---|---|---|---|---|---|---|"]
    for name, m in methods.items():
        runs = ", ".join(_num(v) for v in m["held_out_per_run"])
        held = _wilson_cell(m["held_out_solved"], m["runs"], m["held_out_solved_ci95"])
        table.append(f"| {name} | {held} | {m['solved']}/{m['runs']} | "
                     f"{ci(m['held_out_fitness'])} | {runs} | {pair(m['vs_greedy'])} | "
                     f"{_rising(m)} |")
    names = list(methods)
    wins = [f"Seed by seed (the same held-out scenarios): in how many of the "
            f"{methods[names[0]]['runs']} runs the row's champion beat the column's.", "",
            "| beat → | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    wins += [f"| {a} | " + " | ".join("—" if a == b else str(r["wins"][a][b]) for b in names)
             + " |" for a in names]
    return table + [""] + wins + [""] + _claims(_method_claims(r))


def _method_claims(r: dict) -> list[tuple]:
    """The paper's Fig. 7 claims on its own methods: ANT (with primitives most) beats the
    conventional networks; FC is the worst and finds no solution."""
    methods = {k: m for k, m in r["methods"].items() if m.get("in_paper", True)}
    solved = {k: m["held_out_solved"] for k, m in methods.items()}
    fitness = {k: m["held_out_fitness"]["mean"] for k, m in methods.items()}
    best, most = max(fitness, key=fitness.get), max(solved.values())
    leaders = [k for k, v in solved.items() if v == most]
    counts = ", ".join(f"{k} {v}" for k, v in solved.items())
    prims = "ANT primitives"
    apart = prims in methods and all(
        methods[prims]["held_out_solved_ci95"][0] > m["held_out_solved_ci95"][1]
        for k, m in methods.items() if k != prims)
    rows = [("ANT, particularly with primitives, is the most likely to find a solution",
             "ANT primitives highest", f"held-out solutions: {counts}; highest held-out "
             f"fitness: {best}; greedy {ci(r['greedy'])}",
             (NOT_REPRODUCED, "no run solves") if most == 0 else
             (REPRODUCED, "the most solutions; the Wilson intervals separate") if
             leaders == [prims] and apart else
             (WEAKER, "the most solutions, but the Wilson intervals overlap") if
             leaders == [prims] else
             (WEAKER, "tied for the most solutions") if prims in leaders else
             (NOT_REPRODUCED, f"the most solutions: {', '.join(leaders)}"))]
    ants = [k for k in methods if k.startswith("ANT")]
    others = [k for k in methods if not k.startswith("ANT")]
    if prims in ants:
        rows += [(f"{prims} beats {b}", "higher", f"{prims} − {b}: {pair(r['paired'][prims][b])}",
                  order_verdict(r["paired"][prims][b])) for b in ants if b != prims]
    rows += [(f"{a} beats {b}", "higher", f"{a} − {b}: {pair(r['paired'][a][b])}",
              order_verdict(r["paired"][a][b])) for a in ants for b in others]
    if "FC" in methods:
        rest = [k for k in methods if k != "FC"]
        worst = min(fitness, key=fitness.get)
        lowest = worst == "FC"
        separated = all(order_verdict(r["paired"][k]["FC"])[0] == REPRODUCED for k in rest)
        rows += [("FC is the worst method", "lower than all others",
                  f"FC's held-out fitness {ci(methods['FC']['held_out_fitness'])}; lowest mean: "
                  f"{worst}",
                  (REPRODUCED, "the lowest mean, every paired interval excludes 0") if
                  lowest and separated else
                  (WEAKER, "the lowest mean, not every paired interval excludes 0") if lowest
                  else (NOT_REPRODUCED, "another method is lower")),
                 ("FC finds no solution", "0 solutions", f"{solved['FC']} of "
                  f"{methods['FC']['runs']} on held-out scenarios",
                  (REPRODUCED, "no FC champion solves") if solved["FC"] == 0 else
                  (NOT_REPRODUCED, "an FC champion solves"))]
    return rows


def _scalability(r: dict) -> list[str]:
    """Fig. 8: every trained condition evaluated with every robot count, its scalability, and
    the paper's claims (trained with more robots, worse alone; primitives beat basis
    behaviours; hybrids scale best), the hybrids against the specialists, the weighting chosen."""
    robots = [str(m) for m in r["robots"]]
    lo, hi = robots[0], robots[-1]
    out = [f"Scalability = the worst over {lo}–{hi} robots of a champion's held-out fitness ÷ "
           "greedy's at that count (per run, then mean and interval; greedy itself is 1).", ""]
    for title, key, kind in (("basis behaviours", "trained", "basis"),
                             ("behaviour primitives", "trained_primitives", "primitives")):
        out += [f"**{title}** (rows: trained with; columns: evaluated with)", "",
                "| trained | " + " | ".join(_count(m, "robot") for m in robots)
                + " | scalability |",
                "|---|" + "---|" * (len(robots) + 1)]
        for label, row in r[key].items():
            out.append(f"| {label} | " + " | ".join(ci(row[m]) for m in robots)
                       + f" | {ci(r['scalability'][kind][label], 2)} |")
        out += [f"| {name} (baseline) | " + " | ".join(ci(r["baselines"][kind][name][m])
                                                   for m in robots) + f" | {score} |"
                for name, score in (("greedy", "1"), ("random", "—"))]
        out.append("")
    rows = []
    for kind, claims in r["trained_n_alone_vs_trained_1"].items():
        rows += [(f"teams trained with {n} robots do worse alone ({kind})", "worse",
                  f"(trained {n}) − (trained 1), 1 robot: {pair(d)}", order_verdict(d, -1))
                 for n, d in claims.items()]
    rows += [(f"behaviour primitives beat basis behaviours ({_count(m, 'robot')})", "higher",
              f"primitives − basis, trained and evaluated with {m}: {pair(d)}", order_verdict(d))
             for m, d in r["primitives_vs_basis"].items()]
    scores = r["scalability"]["basis"]
    for label, vs in r["hybrid_vs_specialists_scalability"].items():
        best = max(vs, key=lambda m: scores[m]["mean"])
        rows.append((f"{label} shows the best scalability", "best",
                     f"{ci(scores[label], 2)}; − the best-scaling specialist (trained {best}): "
                     f"{pair(vs[best])}", _scales_best(vs)))
    for label, by_m in r["hybrid_vs_specialist"].items():
        rows += [(f"{label} keeps the one-robot skill", "—",
                  f"{label} − trained {lo}, at {lo} robot: {pair(by_m[lo])}",
                  _not_worse(by_m[lo])),
                 (f"{label} vs trained {hi}, at {hi} robots", "—", pair(by_m[hi]),
                  _not_worse(by_m[hi]))]
    choice = r["hybrid_choice"]
    if choice["chosen"]:
        out += ["Hybrid weightings by mean scalability: "
                + ", ".join(f"{k} {_num(v, 2)}" for k, v in choice["scalability"].items())
                + f"; chosen: **{choice['chosen']}**.", ""]
    return out + _claims(rows)


def _scales_best(vs: dict[str, dict | None]) -> tuple[str, str]:
    """A hybrid's "best scalability": its paired scalability minus every specialist's."""
    verdicts = {m: order_verdict(d)[0] for m, d in vs.items()}
    if all(v == REPRODUCED for v in verdicts.values()):
        return REPRODUCED, "above every specialist; every paired interval excludes 0"
    behind = [m for m, v in verdicts.items() if v == NOT_REPRODUCED]
    if not behind:
        return WEAKER, "above every specialist, but not every paired interval excludes 0"
    return NOT_REPRODUCED, "trained " + ", ".join(behind) + " scale at least as well"


def _not_worse(d: dict | None) -> tuple[str, str]:
    """A hybrid's claim "no worse than the specialist": the paired interval reaches 0."""
    if d is None:
        return NOT_REPRODUCED, "fewer than two seeds"
    if d["ci95"][1] >= 0:
        return REPRODUCED, "no worse: the paired 95 % interval reaches 0 or above"
    return NOT_REPRODUCED, "worse: the whole paired 95 % interval is below 0"


def _wilson_cell(k: int, n: int, interval) -> str:
    return f"{k}/{n} [{_num(interval[0], 2)}, {_num(interval[1], 2)}]"


def _brigades(r: dict) -> list[str]:
    t = r["thresholds"]
    out = [f"A champion is a bucket-brigade solution when its mean relayed deliveries per episode "
           f"≥ {t['relay_units']} and their share of deliveries ≥ {t['relay_share']} "
           "(docs/decisions.md); SPEC §1.7's rule on hand-offs of any kind (ratio ≥ "
           f"{t['brigade_ratio']}, hand-offs ≥ {t['handoffs']}) is shown beside it.", "",
           "| controller | robots | P(brigade), relays [95 % Wilson] | P(brigade), any hand-off "
           "| relayed / episode | relay share | hand-offs (any) / episode | random: hand-offs, "
           "relayed | fitness lost without hand-offs (paired) |",
           "|---|---:|---|---|---|---|---|---|---|"]
    for label, per_n in r["controllers"].items():
        for n, c in per_n.items():
            rnd = c["baselines"]["random"]
            out.append(f"| {label} | {n} | {_wilson_cell(c['brigade_runs'], c['runs'], c['ci95'])}"
                       f" | {_wilson_cell(c['handoff_brigade_runs'], c['runs'], c['handoff_ci95'])}"
                       f" | {ci(c['relayed'], 2)} | {ci(c['relay_share'])} | "
                       f"{ci(c['handoffs'], 1)} | {_num(rnd['handoffs']['mean'], 1)}, "
                       f"{_num(rnd['relayed']['mean'], 2)} | {pair(c['handoffs_worth'])} |")
    nulls = [(label, n, name) for label, per_n in r["controllers"].items()
             for n, c in per_n.items() for name, b in c["baselines"].items()
             if any(b["bucket_brigade"])]
    out += ["", "Null controllers that pass the relay rule: "
            + (", ".join(f"{name} with {n} robots" for _, n, name in nulls) or "none") + "."]
    return out + [""] + _claims(_brigade_claims(r))


def _pooled(per_n: dict) -> tuple[int, int]:
    """Brigade champions and runs of one controller over the team sizes that can relay (> 1)."""
    teams = [c for n, c in per_n.items() if int(n) > 1]
    return sum(c["brigade_runs"] for c in teams), sum(c["runs"] for c in teams)


def _more_often(k: tuple[int, int], j: tuple[int, int]) -> tuple[str, str]:
    """Verdict of "k's runs are brigades more often than j's" (successes, runs): the paper's
    direction with separated Wilson intervals, the direction only, or neither."""
    if k[0] == j[0] == 0:
        return NOT_REPRODUCED, "no brigade champion in either"
    if k[0] / k[1] <= j[0] / j[1]:
        return NOT_REPRODUCED, "not more often"
    if wilson(*k)[0] > wilson(*j)[1]:
        return REPRODUCED, "more often; the Wilson intervals separate"
    return WEAKER, "more often, but the Wilson intervals overlap"


def _brigade_claims(r: dict) -> list[tuple]:
    """The paper's Fig. 9 claims: more robots, more brigades (each controller, smallest vs
    largest team that can relay); ANT with primitives forms more than with basis behaviours;
    fixed networks fail to use brigades; brigades make the group more efficient (the paired
    fitness lost when hand-offs are impossible, at the largest team)."""
    ctrl, rows = r["controllers"], []
    for label, per_n in ctrl.items():
        ns = [n for n in per_n if int(n) > 1]
        lo, hi = per_n[ns[0]], per_n[ns[-1]]
        rows.append((f"more robots, more brigades ({label})", "rising",
                     f"{ns[0]} robots {_wilson_cell(lo['brigade_runs'], lo['runs'], lo['ci95'])}"
                     f" → {ns[-1]} robots "
                     f"{_wilson_cell(hi['brigade_runs'], hi['runs'], hi['ci95'])}",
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
                     f"{_num(100 * c['relay_share']['mean'], 1)} % of deliveries; fitness − "
                     f"fitness without hand-offs: {pair(c['handoffs_worth'])}",
                     _brigade_worth(c)))
    return rows


def _brigade_worth(c: dict) -> tuple[str, str]:
    """The ablation read as a brigade's worth only where the champions are brigades: without
    one, the fitness lost when no robot may pick up another's drop is what hand-offs of any
    kind (churn included) were worth to these controllers, not what relays were."""
    if c["brigade_runs"] == 0:
        return NOT_REPRODUCED, ("no brigade champion: the ablation's loss is what picking up "
                                "other robots' drops of any kind is worth, not relays")
    return order_verdict(c["handoffs_worth"])


def _beacon(r: dict) -> list[str]:
    rows = [(f"the beacon helps, T = {t}", "substantial when time is short" if i else "smaller",
             f"on − off: {pair(d)}", order_verdict(d))
            for i, (t, d) in enumerate(r["on_vs_off"].items())]
    return _condition_table(r["conditions"], "condition") + [""] + _claims(rows)


def _templates(r: dict) -> list[str]:
    cond = r["conditions"]
    table = ["| partitions | this project (%) [95 % CI] | per run (%) | greedy (%) | paper (%) "
             "| still rising at the end? |", "|---|---|---|---|---|---|"]
    for p, c in cond.items():
        per_run = ", ".join(_num(100 * v, 0) for v in c["fitness_per_run"])
        table.append(f"| {p} | {ci(c['fitness'], 0, 100)} | {per_run} | "
                     f"{ci(c['baselines']['greedy']['fitness'], 0, 100)} | "
                     f"{c['paper_percent'][0]} ± {c['paper_percent'][1]} | {_rising(c)} |")
    one = cond["1"]
    lo, hi = (100 * v for v in one["fitness"]["ci95"])
    level = (REPRODUCED if lo <= 71 <= hi else WEAKER if hi < 71 else NOT_REPRODUCED,
             f"the paper's 71 % against our interval [{_num(lo, 0)}, {_num(hi, 0)}] %")
    rows = [(f"{k}: fewer partitions, higher fitness", "71 > 59 > 49 %", pair(d), order_verdict(d))
            for k, d in r["paired"].items()]
    rows.append(("4 robots, 1 partition: 71 %", "71 ± 3 %", ci(one["fitness"], 0, 100), level))
    rows += _beats_greedy({_count(p, "partition"): c for p, c in cond.items()})
    return table + [""] + _claims(rows)


def _cues(r: dict) -> list[str]:
    """Each condition against the fixed designed cues: co-evolved cues should help (the
    paper's claim), the control — a fixed random layout — should do worse (cue placement
    matters)."""
    rows = []
    for k, d in r["vs_fixed_designed"].items():
        if r["conditions"][k].get("control"):
            rows.append((f"{k} vs fixed designed cues", "(control) the placement of the cues "
                         "matters: a fixed random layout does worse", pair(d),
                         order_verdict(d, direction=-1)))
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
    return _condition_table(r["conditions"], "condition") + [""] + _claims(rows) + [""] + layouts


def _beacon_inside(vertex, dump) -> bool:
    x, y = vertex
    ox, oy, size = dump
    return ox < x < ox + size and oy < y < oy + size


def _snapshots(r: dict) -> list[str]:
    """Fig. 6: the episode shown, and the paper's "evidence for bucket-brigade behaviour" as
    the relay rule applied to that one episode."""
    m, t = r["metrics"], r["thresholds"]
    brigade = m["relayed"] >= t["relay_units"] and m["relay_share"] >= t["relay_share"]
    share = f"{_num(100 * m['relay_share'], 1)} %"
    return [f"Champion `{r['run']}`, held-out scenario {r['scenario']}, snapshots at "
            f"t = {', '.join(map(str, r['timesteps']))}: fitness {_num(m['fitness'])}; "
            f"hand-offs (any): {m['handoffs']}; units delivered: {m['delivered']}, of them "
            f"relayed: {m['relayed']}; located hand-off events: {len(r['handoff_events'])}, "
            f"of them taking a relay offer: {r['relay_offer_events']}.", "",
            *_claims([("a 4-robot champion's episode shows a bucket brigade", "at t = 271",
                       f"relayed {m['relayed']} of {m['delivered']} deliveries ({share}); the "
                       f"relay rule: ≥ {t['relay_units']} and ≥ "
                       f"{_num(100 * t['relay_share'], 0)} %",
                       (REPRODUCED, "the episode passes the relay rule") if brigade else
                       (NOT_REPRODUCED, f"the episode richest in relays of "
                        f"{r['candidates']} held-out scenarios fails the relay rule"))])]


SECTIONS = {  # name: (title, body)
    "fig5": ("Fig. 5 — optimal density (1, 2, 4, 8, 16 robots, 30 units)", _density),
    "fig7": ("Fig. 7 — probability of a solution per method", _solutions),
    "fig8": ("Fig. 8 — scalability, and hybrid training", _scalability),
    "fig9": ("Fig. 9 — bucket brigades", _brigades),
    "fig10": ("Fig. 10 — beacon on / off, long and short episodes", _beacon),
    "table3": ("Table 3 — template partitions (4 robots)", _templates),
    "cues": ("Co-evolved task cues vs fixed cues (4 robots)", _cues),
    "fig6": ("Fig. 6 — snapshots of a 4-robot champion", _snapshots),
}


def _budget(results: dict) -> list[str]:
    any_r = next(iter(results.values()))
    b = any_r.get("budget", {})
    lines = [f"Scale `{any_r['scale']}`: {any_r['seeds']} seeds per condition × "
             f"{any_r['generations']} generations, champions scored on {any_r['held_out']} "
             f"held-out scenarios, device `{any_r['device']}`."]
    if b:
        per_run = b["population"] * (any_r["generations"] + 1) * b["scenarios"]
        lines.append(f"A run evaluates P {b['population']} × ({any_r['generations']} + 1) "
                     f"generations × S {b['scenarios']} = {per_run:,} episodes of "
                     f"{b['timesteps']} steps: {_num(100 * per_run / PAPER_EPISODES_PER_RUN, 1)} "
                     f"% of a paper-size run ({PAPER_EPISODES_PER_RUN:,}).")
    return lines


def render(results: dict[str, dict]) -> str:
    """docs/results.md for the experiments in ``results`` (name → JSON result)."""
    out = ["# What this project measured", "",
           "Generated by `python scripts/results_report.py` from `docs/figures/*.json` (the "
           "experiments' own output); do not edit by hand. Intervals are 95 % Student-t over "
           "runs (one value per run: its champion's mean on the held-out scenarios), "
           "proportions 95 % Wilson; conditions that share seeds are compared seed by seed "
           "(paired t, and the exact sign-flip test, whose smallest two-sided p with 5 seeds "
           "is 1/16). Verdicts: **reproduced** = the paper's direction with a paired interval "
           "that excludes 0 (a level: the paper's value inside our interval; proportions: "
           "their Wilson intervals separate); **weaker** = the paper's direction, interval "
           "includes 0 (or overlap); **not reproduced** = the opposite "
           "direction, or nothing to compare.", ""]
    summary: list[tuple[str, dict[str, int]]] = []
    if results:
        out += _budget(results) + [""]
    sections = []
    for name, (title, body) in SECTIONS.items():
        sections += [f"## {title}", ""]
        if name not in results:
            sections += [f"Not run at this scale yet: `python scripts/experiment.py {name}`.",
                         ""]
            continue
        spent = results[name].get("evolution")
        if spent and spent["runs"]:
            sections += [f"Evolution: {spent['runs']} runs, {_num(spent['seconds'] / 3600, 1)} "
                         "h of generation time (per run: its median wall-clock seconds per "
                         "generation × generations).", ""]
        png = results[name].get("png_name")
        if png:
            sections += [f"![{title}](figures/{png})", ""]
        lines = body(results[name])
        summary.append((title, _tally(lines)))
        sections += lines + [""]
    if summary:
        out += ["Verdicts per result (every row of each section's claims table; rows whose "
                "paper value is — test the paper's point rather than a number of it, e.g. "
                "evolution against the greedy designer):", "",
                "| result | " + " | ".join(VERDICTS) + " |", "|---|" + "---:|" * len(VERDICTS)]
        out += [f"| {title} | " + " | ".join(str(n[v]) for v in VERDICTS) + " |"
                for title, n in summary]
        total = {v: sum(n[v] for _, n in summary) for v in VERDICTS}
        out += ["| all | " + " | ".join(f"**{total[v]}**" for v in VERDICTS) + " |", ""]
    out += sections
    return "\n".join(out)
