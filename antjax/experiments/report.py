"""docs/results.md from the experiments' JSON: every number and every verdict is computed here.

``render(results, scale)`` takes the JSON results of ``paper.run_experiment`` (a dict name →
result; missing experiments are listed as not run) and returns the Markdown of
docs/results.md. Nothing in the text is typed by hand: a claim of the paper is a rule on the
JSON (a paired difference between conditions that share seeds, an ordering, a level), and its
verdict follows from the numbers:

- **reproduced** — the paired 95 % t-interval excludes 0 in the paper's direction (a level:
  the paper's value lies in our interval and the interval is informative, i.e. excludes the
  paper's other levels; two proportions, such as solutions or brigades per run: Fisher's
  exact p < 0.05 in the paper's direction);
- **inconclusive** — the interval includes 0 (or the level, uninformatively; or Fisher's
  p ≥ 0.05); the row says how many seeds would settle it at the observed spread;
- **contradicted** — the interval excludes 0 against the paper (or excludes the paper's
  level; or Fisher's p < 0.05 against it).

Each claim row carries its test's p (paired t, one-sample t for a level, Fisher for
proportions); the page counts each comparison once (a row whose comparison an earlier
section already counted is marked so) and gives Holm's adjustment over the counted tests.
Rows that check the project itself (not claims of the paper) are shown apart, untallied.
"""

from __future__ import annotations

import math
import re

from antjax.experiments.study import SCALES
from antjax.stats import (
    fisher_exact,
    holm,
    paired,
    runs_to_separate,
    seeds_to_settle,
    t95,
    t_two_sided_p,
)

PAPER_EPISODES_PER_RUN = 100 * (SCALES["paper"].generations + 1) * 100  # P × (G + 1) × S
REPRODUCED, INCONCLUSIVE, CONTRADICTED = "reproduced", "inconclusive", "contradicted"
VERDICTS = (REPRODUCED, INCONCLUSIVE, CONTRADICTED)
PASSED, FAILED = "passed", "failed"  # the project's own checks (not claims of the paper)
ALPHA = 0.05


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


def _p(p: float) -> str:
    """A claim row's p-value, two significant digits (what the page's Holm note reads)."""
    return "n/a" if math.isnan(p) else f"{p:.2g}"


def _sub(n: int) -> str:
    return str(n).translate(str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉"))


def _settle(d: dict) -> str:
    """How many seeds would make a paired interval exclude 0 at its mean and spread."""
    n, half = d["n"], (d["ci95"][1] - d["ci95"][0]) / 2
    sd = half * math.sqrt(n) / t95(n - 1) if n >= 2 else math.nan
    need = seeds_to_settle(d["mean_difference"], sd) if not math.isnan(sd) else None
    return (f"about {need} seeds would settle it at this spread" if need else
            "no number of seeds up to 1000 settles it at this mean and spread")


def order_verdict(d: dict | None, direction: int = 1) -> tuple[str, str, float]:
    """Verdict on "a > b" (``direction`` 1) or "a < b" (−1) from the paired a − b, with the
    reason and the paired t-test's two-sided p."""
    if d is None:
        return INCONCLUSIVE, "fewer than two seeds: nothing to compare", math.nan
    lo, hi = sorted(direction * v for v in d["ci95"])
    if lo > 0:
        return REPRODUCED, "the paired 95 % interval excludes 0", d["p_t"]
    if hi < 0:
        return CONTRADICTED, "the paired 95 % interval excludes 0 against the paper", d["p_t"]
    side = "the paper's" if direction * d["mean_difference"] > 0 else "the opposite"
    return (INCONCLUSIVE, f"the paired 95 % interval includes 0 ({side} direction); "
            f"{_settle(d)}", d["p_t"])


def proportion_verdict(k: tuple[int, int], j: tuple[int, int]) -> tuple[str, str, float]:
    """Verdict on "k's runs succeed more often than j's" ((successes, runs) each) by Fisher's
    exact test, with the runs per group that would settle it at the observed proportions."""
    p = fisher_exact(k[0], k[1], j[0], j[1])
    more = k[0] / k[1] > j[0] / j[1]
    if p < ALPHA:
        return ((REPRODUCED, f"more often; Fisher's exact p = {_num(p)}", p) if more else
                (CONTRADICTED, f"less often; Fisher's exact p = {_num(p)}", p))
    need = runs_to_separate(*k, *j)
    return (INCONCLUSIVE, f"{'more' if more else 'not more'} often, Fisher's exact p = "
            f"{_num(p)}; " + (f"about {need} runs each would settle it at these proportions"
                              if need else "no number of runs settles equal proportions"), p)


def level_verdict(level: float, d: dict, others: list[float],
                  scale: float = 1.0) -> tuple[str, str, float]:
    """Verdict on "the paper's ``level``" against our ``stats.mean_ci`` ``d`` (times
    ``scale``): reproduced when the interval holds it and excludes the paper's ``others``
    (informative), contradicted when it excludes it; the one-sample t-test's p."""
    lo, hi = (scale * v for v in d["ci95"])
    mean, n = scale * d["mean"], d["n"]
    se = (hi - lo) / 2 / t95(n - 1)
    p = t_two_sided_p((mean - level) / se, n - 1) if se > 0 else math.nan
    where = f"the paper's {_num(level, 0)} against our interval [{_num(lo, 1)}, {_num(hi, 1)}]"
    if not lo <= level <= hi:
        return CONTRADICTED, f"{where}: outside it", p
    if any(lo <= o <= hi for o in others):
        return INCONCLUSIVE, f"{where}: inside, but so is another of the paper's levels", p
    return REPRODUCED, f"{where}: inside, and no other of the paper's levels is", p


def check_verdict(passed: bool, why: str) -> tuple[str, str, float]:
    """A row of the project's own checks (shown apart, not in the tally)."""
    return (PASSED if passed else FAILED), why, math.nan


def _claims(rows: list[tuple[str, str, str, tuple[str, str, float]]]) -> list[str]:
    """Markdown tables of the rows (paper says, paper value, ours, (verdict, reason, p)):
    the paper's claims, then (apart, untallied) the project's own checks."""
    claims = [r for r in rows if r[3][0] in VERDICTS]
    checks = [r for r in rows if r[3][0] not in VERDICTS]
    out = ["| the paper | paper | this project | verdict | p | why |",
           "|---|---|---|---|---|---|"]
    out += [f"| {a} | {b} | {c} | **{v}** | {_p(p)} | {why} |" for a, b, c, (v, why, p) in claims]
    if checks:
        out += ["", "The project's own checks (not claims of the paper; not counted):", "",
                "| check | expected | this project | result | why |", "|---|---|---|---|---|"]
        out += [f"| {a} | {b} | {c} | {v} | {why} |" for a, b, c, (v, why, _) in checks]
    return out


CLAIM_ROW = re.compile(r"^\| .* \| (.*) \| \*\*(" + "|".join(VERDICTS)
                       + r")\*\* \| ([^|]*) \| .* \|$")


def _tally(lines: list[str], seen: dict[str, str], title: str) -> tuple[list[str], dict, list]:
    """The section's lines with every claim row whose paired comparison an earlier section
    already counted marked so; the verdicts counted here; their p-values. A paired comparison
    is known by its "this project" cell (difference, interval, t, p and sign-flip p of the
    same runs: Table 3's one-partition runs are Fig. 5's four-robot runs); other rows (counts
    of runs, levels) are each their own test."""
    out, counts, ps = [], {v: 0 for v in VERDICTS}, []
    for line in lines:
        m = CLAIM_ROW.match(line)
        if m and "sign-flip p" not in m.group(1):
            counts[m.group(2)] += 1
            ps.append(float("nan") if m.group(3) == "n/a" else float(m.group(3)))
        elif m and m.group(1) in seen:
            line = line[:-2] + f"; the same comparison as in {seen[m.group(1)]}: counted there |"
        elif m:
            seen[m.group(1)] = title
            counts[m.group(2)] += 1
            ps.append(float("nan") if m.group(3) == "n/a" else float(m.group(3)))
        out.append(line)
    return out, counts, ps


BASELINE_NAMES = ("designer", "greedy", "random")  # the designer first: what evolution faces
NO_DESIGNER = "n/a (run `python scripts/designer_results.py`)"


def _baseline_cells(cond: dict) -> str:
    b = cond.get("baselines", {})
    return " · ".join(f"{name} {ci(b[name]['fitness'])}" for name in BASELINE_NAMES
                      if name in b)


def _vs(c: dict, name: str) -> str:
    """The paired champion − baseline ``name`` of a condition as text."""
    return pair(c[f"vs_{name}"]) if f"vs_{name}" in c else NO_DESIGNER


def _condition_table(conditions: dict, label: str) -> list[str]:
    out = [f"| {label} | champions' held-out fitness [95 % CI] | per run | best run | held-out "
           "solutions (fitness > threshold) | vs designer (paired) | vs greedy (paired) | "
           "baselines | still rising at the end? |", "|---|---|---|---|---|---|---|---|---|"]
    for name, c in conditions.items():
        runs = ", ".join(_num(v) for v in c["fitness_per_run"])
        out.append(f"| {name} | {ci(c['fitness'])} | {runs} | {_num(max(c['fitness_per_run']))} "
                   f"| {c['held_out_solutions']} of {len(c['fitness_per_run'])} | "
                   f"{_vs(c, 'designer')} | {_vs(c, 'greedy')} | {_baseline_cells(c)} | "
                   f"{_rising(c)} |")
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


def _beats_designer(conditions: dict, per_run: str = "fitness_per_run") -> list[tuple]:
    """Claim rows "evolution beats a designer": each condition's champions − the designer,
    paired by seed (verdict on the mean), with the best run and greedy (a second, weaker
    reference) beside it."""
    rows = []
    for name, c in conditions.items():
        d = c.get("vs_designer")
        best = f"; best run {_num(max(c[per_run]))}; − greedy: {_vs(c, 'greedy')}"
        rows.append((f"evolution beats a designer ({name})", "—",
                     f"ANT − designer: {_vs(c, 'designer')}{best}",
                     order_verdict(d) if d else
                     (INCONCLUSIVE, "the designer's scores are not in this result", math.nan)))
    return rows


def _density(r: dict) -> list[str]:
    cond, best = r["conditions"], str(r["optimal_robots"])
    lo, hi = str(min(r["robots"])), str(max(r["robots"]))
    rows = _optimum_rows(r, best, lo, hi)
    rows += _beats_designer({_count(n, "robot"): c for n, c in cond.items()})
    antagonism = ["| robots | units taken out of the dump / episode | blocked ratio |",
                  "|---:|---:|---:|"]
    antagonism += [f"| {n} | {ci(c['removed'], 1)} | {ci(c['blocked_ratio'])} |"
                   for n, c in cond.items()]
    return (_condition_table({_count(n, "robot"): c for n, c in cond.items()}, "robots")
            + [""] + antagonism + [""] + _claims(rows))


def _optimum_rows(r: dict, best: str, lo: str, hi: str) -> list[tuple]:
    """Fig. 5's claims: fitness rises up to an optimum inside the counts tried, then falls.
    An optimum at a boundary is no optimum inside: the claim is then tested against the
    neighbouring count (the optimum − its neighbour excluding 0 contradicts it)."""
    counts = [str(n) for n in r["robots"]]
    vs = r["optimum_vs"]
    if best in (lo, hi):
        near = counts[1] if best == lo else counts[-2]
        d = vs.get(near)
        verdict = order_verdict(d, -1)
        where = "the fewest" if best == lo else "the most"
        return [("fitness rises with robots up to an optimal density, then falls",
                 f"optimum inside {lo}..{hi}",
                 f"optimum at {best} robots ({where} tried); {best} − {near}: {pair(d)}",
                 (verdict[0], f"the optimum lies at the boundary; {verdict[1]}", verdict[2]))]
    return [("fitness rises with robots up to an optimal density", f"optimum inside {lo}..{hi}",
             f"optimum at {best} robots; {best} − {lo}: {pair(vs.get(lo))}",
             order_verdict(vs.get(lo))),
            ("beyond it, more robots reduce fitness (antagonism)", "falls after the optimum",
             f"{best} − {hi}: {pair(vs.get(hi))}", order_verdict(vs.get(hi)))]


def _solutions(r: dict) -> list[str]:
    """Fig. 7: solutions per method on held-out and training scenarios, held-out fitness, the
    methods seed by seed (wins, paired differences) and the paper's claims about them."""
    methods = r["methods"]
    table = ["| method | solved on held-out scenarios [95 % Wilson] | solved on training "
             "scenarios | held-out fitness [95 % CI] | per run | best run | vs designer (paired) "
             "| vs greedy (paired) | still rising at the end? |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name, m in methods.items():
        runs = ", ".join(_num(v) for v in m["held_out_per_run"])
        held = _wilson_cell(m["held_out_solved"], m["runs"], m["held_out_solved_ci95"])
        table.append(f"| {name} | {held} | {m['solved']}/{m['runs']} | "
                     f"{ci(m['held_out_fitness'])} | {runs} | {_num(max(m['held_out_per_run']))}"
                     f" | {_vs(m, 'designer')} | {_vs(m, 'greedy')} | {_rising(m)} |")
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
    counts = ", ".join(f"{k} {v}" for k, v in solved.items())
    prims = "ANT primitives"
    designer = f"designer {ci(r['designer'])}; " if "designer" in r else ""
    rows = [("ANT, particularly with primitives, is the most likely to find a solution",
             "ANT primitives highest", f"held-out solutions: {counts}; highest held-out "
             f"fitness: {best}; {designer}greedy {ci(r['greedy'])}",
             _most_solutions(methods, prims) if most else
             (INCONCLUSIVE, "no run solves: nothing to compare", math.nan))]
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
        rows += [("FC is the worst method", "lower than all others",
                  f"FC's held-out fitness {ci(methods['FC']['held_out_fitness'])}; lowest mean: "
                  f"{worst}", _all_of([order_verdict(r["paired"][k]["FC"]) for k in rest],
                                      "every other method − FC")),
                 ("FC finds no solution", "0 solutions", f"{solved['FC']} of "
                  f"{methods['FC']['runs']} on held-out scenarios",
                  (REPRODUCED, "no FC champion solves", math.nan) if solved["FC"] == 0 else
                  (CONTRADICTED, "an FC champion solves", math.nan))]
    return rows


def _all_of(verdicts: list[tuple[str, str, float]], what: str) -> tuple[str, str, float]:
    """A claim made of several tests (each a verdict): reproduced when all are, contradicted
    when any is; its p the largest (the claim stands or falls with its weakest test)."""
    kinds = [v[0] for v in verdicts]
    ps = [v[2] for v in verdicts if not math.isnan(v[2])]
    p = max(ps) if len(ps) == len(verdicts) else math.nan  # a test without p: no p at all
    if all(k == REPRODUCED for k in kinds):
        return REPRODUCED, f"{what}: every test excludes 0 in the paper's direction", p
    if CONTRADICTED in kinds:
        return CONTRADICTED, f"{what}: {kinds.count(CONTRADICTED)} test(s) against the paper", p
    return INCONCLUSIVE, f"{what}: {kinds.count(INCONCLUSIVE)} of {len(kinds)} inconclusive", p


def _most_solutions(methods: dict, best: str) -> tuple[str, str, float]:
    """"``best`` finds solutions most often": Fisher's exact test against every other method."""
    k = (methods[best]["held_out_solved"], methods[best]["runs"])
    return _all_of([proportion_verdict(k, (m["held_out_solved"], m["runs"]))
                    for name, m in methods.items() if name != best],
                   f"{best}'s solutions against each other method's (Fisher)")


def _scalability(r: dict) -> list[str]:
    """Fig. 8: every trained condition evaluated with every robot count, its scalability, and
    the paper's claims (trained with more robots, worse alone; primitives beat basis
    behaviours; hybrids scale best), the hybrids against the specialists, the weighting chosen."""
    robots = [str(m) for m in r["robots"]]
    lo, hi = robots[0], robots[-1]
    ref = r.get("scalability_reference", "greedy")
    out = [f"Scalability = the worst over {lo}–{hi} robots of a champion's held-out fitness ÷ "
           f"the {ref}'s at that count (per run, then mean and interval; the {ref} itself is "
           "1).", ""]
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
                                                   for m in robots)
                + f" | {'1' if name == ref else '—'} |"
                for name in BASELINE_NAMES if name in r["baselines"][kind]]
        out.append("")
    rows = []
    for kind, claims in r["trained_n_alone_vs_trained_1"].items():
        rows += [(f"teams trained with {n} robots do worse alone ({kind})", "worse",
                  f"(trained {n}) − (trained 1), 1 robot: {pair(d)}", order_verdict(d, -1))
                 for n, d in claims.items()]
    rows += [(f"behaviour primitives beat basis behaviours ({_count(m, 'robot')})", "higher",
              f"primitives − basis, trained and evaluated with {m}: {pair(d)}", order_verdict(d))
             for m, d in r["primitives_vs_basis"].items()]
    rows += _team_claims(r, robots)
    scores = r["scalability"]["basis"]
    for label, vs in r["hybrid_vs_specialists_scalability"].items():
        best = max(vs, key=lambda m: scores[m]["mean"])
        rows.append((f"{label} shows the best scalability", "best",
                     f"{ci(scores[label], 2)}; − the best-scaling specialist (trained {best}): "
                     f"{pair(vs[best])}",
                     _all_of([order_verdict(d) for d in vs.values()],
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
                + ", ".join(f"{k} {_num(v, 2)}" for k, v in choice["scalability"].items())
                + f"; chosen: **{choice['chosen']}**.", ""]
    return out + _claims(rows)


def _team_claims(r: dict, robots: list[str]) -> list[tuple]:
    """§5.2 / Fig. 8's claims on team sizes, both behaviour sets, paired by seed (champions of
    one seed are scored on the same held-out scenarios): a few robots are understaffed
    (trained and evaluated with 1 < with the middle count, 4); a controller trained for one
    robot gains little
    in a team (trained 1 < trained n, both evaluated with n); controllers evaluated beyond
    their training count decline (trained n at the largest team < trained n at n, n ≥ 4)."""
    rows, lo, mid, hi = [], robots[0], robots[len(robots) // 2], robots[-1]
    for kind, key in (("basis", "trained"), ("primitives", "trained_primitives")):
        def diff(a, ma, b, mb, t=r[key]):
            return paired(t[a][ma]["per_run"], t[b][mb]["per_run"])
        d = diff(mid, mid, lo, lo)
        rows.append((f"few robots are understaffed ({kind})", f"low with {_count(lo, 'robot')}",
                     f"(trained {mid}, {mid} robots) − (trained {lo}, {_count(lo, 'robot')}): "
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


def _more_often(k: tuple[int, int], j: tuple[int, int]) -> tuple[str, str, float]:
    """Verdict of "k's runs are brigades more often than j's" (successes, runs) by Fisher's
    exact test (``proportion_verdict``)."""
    if k[0] == j[0] == 0:
        return (INCONCLUSIVE, "no brigade champion in either: nothing to compare",
                fisher_exact(*k, *j))
    return proportion_verdict(k, j)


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
        return INCONCLUSIVE, ("no brigade champion: the ablation's loss is what picking up "
                              "other robots' drops of any kind is worth, not relays"), math.nan
    return order_verdict(c["handoffs_worth"])


def _beacon(r: dict) -> list[str]:
    """Fig. 10's claim, "the beacon helps, substantially when time is short", as the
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
    return _condition_table(r["conditions"], "condition") + [""] + _claims(rows)


def _templates(r: dict) -> list[str]:
    cond = r["conditions"]
    table = ["| partitions | this project (%) [95 % CI] | per run (%) | best run (%) | "
             "designer (%) | greedy (%) | paper (%) | still rising at the end? |",
             "|---|---|---|---|---|---|---|---|"]
    for p, c in cond.items():
        per_run = ", ".join(_num(100 * v, 0) for v in c["fitness_per_run"])
        designer = (ci(c["baselines"]["designer"]["fitness"], 0, 100)
                    if "designer" in c["baselines"] else "n/a")
        table.append(f"| {p} | {ci(c['fitness'], 0, 100)} | {per_run} | "
                     f"{_num(100 * max(c['fitness_per_run']), 0)} | {designer} | "
                     f"{ci(c['baselines']['greedy']['fitness'], 0, 100)} | "
                     f"{c['paper_percent'][0]} ± {c['paper_percent'][1]} | {_rising(c)} |")
    levels = {p: c["paper_percent"][0] for p, c in cond.items()}
    rows = [(f"{k}: fewer partitions, higher fitness", "71 > 59 > 49 %", pair(d), order_verdict(d))
            for k, d in r["paired"].items()]
    rows += [(f"4 robots, {_count(p, 'partition')}: {levels[p]} %",
              f"{levels[p]} ± {c['paper_percent'][1]} %", ci(c["fitness"], 1, 100),
              level_verdict(levels[p], c["fitness"], [v for q, v in levels.items() if q != p],
                            100)) for p, c in cond.items()]
    rows += _beats_designer({_count(p, "partition"): c for p, c in cond.items()})
    return table + [""] + _claims(rows)


def _cues(r: dict) -> list[str]:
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
                       (REPRODUCED, "the episode passes the relay rule", math.nan) if brigade
                       else (INCONCLUSIVE, f"the episode richest in relays of "
                             f"{r['candidates']} held-out scenarios fails the relay rule (one "
                             "episode cannot refute that some show it)", math.nan))])]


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
    by_seeds: dict[int, list[str]] = {}
    for name, r in results.items():
        by_seeds.setdefault(r["seeds"], []).append(name)
    seeds = (f"{any_r['seeds']} seeds" if len(by_seeds) == 1 else ", ".join(
        f"{k} seeds ({', '.join(names)})" for k, names in sorted(by_seeds.items(), reverse=True)))
    lines = [f"Scale `{any_r['scale']}`: {seeds} per condition × "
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
           "runs (one value per run: its champion's mean on the held-out scenarios; the best "
           "run, the paper's \"fittest solution\", is shown beside the mean, the verdict is on "
           "the mean), proportions 95 % Wilson; conditions that share seeds are compared seed "
           "by seed (paired t, and the exact sign-flip test, whose smallest two-sided p with 5 "
           "seeds is 1/16); proportions by Fisher's exact test. Verdicts: **reproduced** = the "
           "paired interval excludes 0 in the paper's direction (a level: the paper's value "
           "inside our interval, which excludes its other levels; proportions: Fisher p < "
           "0.05 in its direction); **inconclusive** = the interval includes 0 (or the level, "
           "or Fisher p ≥ 0.05), with the seeds that would settle it at the observed spread; "
           "**contradicted** = the interval excludes 0 (or the level) against the paper. "
           "\"Designer\" is the hand-designed controller of docs/decisions.md; greedy, a "
           "simpler one, is a second reference.", ""]
    if results:
        out += _budget(results) + [""]
    summary, sections, seen, p_values = [], [], {}, []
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
        lines, counts, ps = _tally(body(results[name]), seen, title.split(" — ")[0])
        summary.append((title, counts))
        p_values += ps
        sections += lines + [""]
    if summary:
        out += ["Claims of the paper per result (each comparison counted once, in the first "
                "section that shows it; the project's own checks are not counted; rows whose "
                "paper value is — test the paper's point rather than a number of it, e.g. "
                "evolution against the designer):", "",
                "| result | " + " | ".join(VERDICTS) + " |", "|---|" + "---:|" * len(VERDICTS)]
        out += [f"| {title} | " + " | ".join(str(n[v]) for v in VERDICTS) + " |"
                for title, n in summary]
        total = {v: sum(n[v] for _, n in summary) for v in VERDICTS}
        out += ["| all | " + " | ".join(f"**{total[v]}**" for v in VERDICTS) + " |", "",
                _multiplicity(p_values), "", *UNTESTED, ""]
    out += sections
    return "\n".join(out)


def _multiplicity(p_values: list[float]) -> str:
    """The multiplicity note: how many of the page's counted tests stay below 0.05 after
    Holm's adjustment over all of them."""
    tested = [p for p in p_values if not math.isnan(p)]
    raw = sum(p < ALPHA for p in tested)
    adjusted = sum(p < ALPHA for p in holm(tested))
    return (f"Multiplicity: the page counts {len(tested)} tests with a p-value; {raw} have p "
            f"< {ALPHA} alone, {adjusted} after Holm's adjustment over all {len(tested)} "
            "(family-wise error 5 %). A verdict above is per test; read a single "
            "\"reproduced\" with this in mind.")


UNTESTED = [  # claims of the paper the committed results cannot test (docs/decisions.md)
    "Claims of the paper with no test on this page yet (they need runs the committed "
    "results do not have: the rerun of issue 25, item 4):",
    "",
    "- §5.3 / Fig. 9: \"fixed neural networks show limited scalability\" — needs FC champions "
    "trained at every robot count, each evaluated with 1–16 robots.",
    "- §5.2: \"we analyze the fittest ANT solutions\" — the paper's curves are of its best "
    "runs; the page shows each condition's best run beside the mean, but a verdict on best "
    "runs needs many more seeds than 5 (the maximum of 5 is a noisy statistic).",
]
