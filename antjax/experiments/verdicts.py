"""Verdicts on the paper's claims, and the claim tables of docs/results.md that show them.

A claim of the paper is a rule on an experiment's JSON (a paired difference between
conditions that share seeds, an ordering, a level), and its verdict follows from the numbers:

- **reproduced** — the paired 95 % t-interval excludes 0 in the paper's direction (a level:
  the paper's value lies in our interval and the interval is informative, i.e. excludes the
  paper's other levels; two proportions, such as solutions or brigades per run: Fisher's
  exact p < 0.05 in the paper's direction);
- **inconclusive** — the interval includes 0 (or the level, uninformatively; or Fisher's
  p ≥ 0.05); the row says how many seeds would settle it at the observed spread;
- **contradicted** — the interval excludes 0 against the paper (or excludes the paper's
  level; or Fisher's p < 0.05 against it).

Each claim row carries its test's p (paired t, one-sample t for a level, Fisher for
proportions). Rows that check the project itself (not claims of the paper) are shown apart.
"""

from __future__ import annotations

import math

from antjax.experiments.tables import num, p_value, vs
from antjax.stats import fisher_exact, runs_to_separate, seeds_to_settle, t95, t_two_sided_p

REPRODUCED, INCONCLUSIVE, CONTRADICTED = "reproduced", "inconclusive", "contradicted"
VERDICTS = (REPRODUCED, INCONCLUSIVE, CONTRADICTED)
PASSED, FAILED = "passed", "failed"  # the project's own checks (not claims of the paper)
ALPHA = 0.05


def _p(p: float) -> str:
    """A claim row's p-value, two significant digits (what the page's Holm note reads)."""
    return "n/a" if math.isnan(p) else f"{p:.2g}"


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
        return ((REPRODUCED, f"more often; Fisher's exact {p_value(p)}", p) if more else
                (CONTRADICTED, f"less often; Fisher's exact {p_value(p)}", p))
    need = runs_to_separate(*k, *j)
    return (INCONCLUSIVE, f"{'more' if more else 'not more'} often, Fisher's exact "
            f"{p_value(p)}; " + (f"about {need} runs each would settle it at these proportions"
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
    where = f"the paper's {num(level, 0)} against our interval [{num(lo, 1)}, {num(hi, 1)}]"
    if not lo <= level <= hi:
        return CONTRADICTED, f"{where}: outside it", p
    if any(lo <= o <= hi for o in others):
        return INCONCLUSIVE, f"{where}: inside, but so is another of the paper's levels", p
    return REPRODUCED, f"{where}: inside, and no other of the paper's levels is", p


def check_verdict(passed: bool, why: str) -> tuple[str, str, float]:
    """A row of the project's own checks (shown apart, not in the tally)."""
    return (PASSED if passed else FAILED), why, math.nan


def all_of(verdicts: list[tuple[str, str, float]], what: str) -> tuple[str, str, float]:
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


def beats_designer(conditions: dict, per_run: str = "fitness_per_run") -> list[tuple]:
    """Claim rows "evolution beats a designer": each condition's champions − the designer,
    paired by seed (verdict on the mean), with the best run and greedy (a second, weaker
    reference) beside it."""
    rows = []
    for name, c in conditions.items():
        d = c.get("vs_designer")
        best = f"; best run {num(max(c[per_run]))}; − greedy: {vs(c, 'greedy')}"
        rows.append((f"evolution beats a designer ({name})", "—",
                     f"ANT − designer: {vs(c, 'designer')}{best}",
                     order_verdict(d) if d else
                     (INCONCLUSIVE, "the designer's scores are not in this result", math.nan)))
    return rows


def claims(rows: list[tuple[str, str, str, tuple[str, str, float]]]) -> list[str]:
    """Markdown tables of the rows (paper says, paper value, ours, (verdict, reason, p)):
    the paper's claims, then (apart, untallied) the project's own checks."""
    paper = [r for r in rows if r[3][0] in VERDICTS]
    checks = [r for r in rows if r[3][0] not in VERDICTS]
    out = ["| the paper | paper | this project | verdict | p | why |",
           "|---|---|---|---|---|---|"]
    out += [f"| {a} | {b} | {c} | **{v}** | {_p(p)} | {why} |" for a, b, c, (v, why, p) in paper]
    if checks:
        out += ["", "The project's own checks (not claims of the paper; not counted):", "",
                "| check | expected | this project | result | why |", "|---|---|---|---|---|"]
        out += [f"| {a} | {b} | {c} | {v} | {why} |" for a, b, c, (v, why, _) in checks]
    return out
