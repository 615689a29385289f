"""Numbers and tables of docs/results.md: how a mean with its interval, a paired difference,
a proportion and a condition's row read, the same in every experiment's section."""

from __future__ import annotations

import math

BASELINE_NAMES = ("designer", "greedy", "random")  # the designer first: what evolution faces
NO_DESIGNER = "n/a (run `python scripts/designer_results.py`)"


def num(x: float, digits: int = 3) -> str:
    """``x`` with ``digits`` decimals and a true minus sign ("n/a" for None or NaN)."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    return f"{x:.{digits}f}".replace("-", "−")


def ci(d: dict, digits: int = 3, scale: float = 1.0) -> str:
    """``mean [lo, hi]`` of a ``stats.mean_ci`` dict."""
    lo, hi = d["ci95"]
    return (f"{num(scale * d['mean'], digits)} [{num(scale * lo, digits)}, "
            f"{num(scale * hi, digits)}]")


def pair(d: dict | None) -> str:
    """A ``stats.paired`` dict as text: difference, interval, t, p, sign-flip p."""
    if d is None:
        return "n/a (one seed)"
    lo, hi = d["ci95"]
    sign = "+" if d["mean_difference"] >= 0 else ""
    return (f"{sign}{num(d['mean_difference'])} [{num(lo)}, {num(hi)}], "
            f"t{_sub(d['df'])} = {num(d['t'], 2)}, {p_value(d['p_t'])}, "
            f"sign-flip {p_value(d['p_sign_flip'])}")


def p_value(p: float) -> str:
    """``p = 0.024``, or ``p < 0.001`` below what three decimals show (never "p = 0.000")."""
    return "p < 0.001" if p < 0.0005 else f"p = {num(p)}"


def _sub(n: int) -> str:
    return str(n).translate(str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉"))


def wilson_cell(k: int, n: int, interval) -> str:
    """``k/n [lo, hi]``: a proportion of runs with its Wilson interval."""
    return f"{k}/{n} [{num(interval[0], 2)}, {num(interval[1], 2)}]"


def count(n: str, noun: str) -> str:
    """``n`` (a result key, e.g. "1" or "16") with ``noun`` singular or plural."""
    return f"{n} {noun}{'' if n == '1' else 's'}"


def vs(c: dict, name: str) -> str:
    """The paired champion − baseline ``name`` of a condition as text."""
    return pair(c[f"vs_{name}"]) if f"vs_{name}" in c else NO_DESIGNER


def rising(c: dict) -> str:
    """Whether a condition's best-so-far curves still rose over their last quarter
    (``summaries.plateau``'s trend), with the gain: mean over runs [95 % CI]."""
    p = c["plateau"]
    word = {"rising": "yes", "plateau": "no: plateau", "unclear": "unclear"}[p["trend"]]
    return f"{word} (+{ci(p['gain'])} over the last quarter)"


def _baseline_cells(cond: dict) -> str:
    b = cond.get("baselines", {})
    return " · ".join(f"{name} {ci(b[name]['fitness'])}" for name in BASELINE_NAMES
                      if name in b)


def condition_table(conditions: dict, label: str) -> list[str]:
    """One row per condition (``summaries.summary``): the champions' held-out fitness, each
    run's, the best, the solutions, the paired differences from the designer and greedy, the
    baselines and whether the runs still rose at the end."""
    out = [f"| {label} | champions' held-out fitness [95 % CI] | per run | best run | held-out "
           "solutions (fitness > threshold) | vs designer (paired) | vs greedy (paired) | "
           "baselines | still rising at the end? |", "|---|---|---|---|---|---|---|---|---|"]
    for name, c in conditions.items():
        runs = ", ".join(num(v) for v in c["fitness_per_run"])
        out.append(f"| {name} | {ci(c['fitness'])} | {runs} | {num(max(c['fitness_per_run']))} "
                   f"| {c['held_out_solutions']} of {len(c['fitness_per_run'])} | "
                   f"{vs(c, 'designer')} | {vs(c, 'greedy')} | {_baseline_cells(c)} | "
                   f"{rising(c)} |")
    return out
