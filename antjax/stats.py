"""Confidence intervals used wherever antjax reports a number (champions, experiments).

Plain NumPy, no SciPy: Student's t quantile from a table (df ≤ 30) and a Cornish–Fisher
expansion beyond it, the Wilson score interval for proportions, Fisher's exact test of two
proportions, Holm's adjustment for many tests, and how many seeds would settle a difference.
"""

from __future__ import annotations

import math

import numpy as np

Z95 = 1.959963984540054  # standard normal 0.975 quantile
# Student's t 0.975 quantiles for 1..30 degrees of freedom (standard tables).
_T95 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
        2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
        2.060, 2.056, 2.052, 2.048, 2.045, 2.042)


def t95(df: int) -> float:
    """Two-sided 95 % Student's t quantile (t_{0.975, df}); error < 2e-3 for df > 30."""
    if df < 1:
        raise ValueError(f"degrees of freedom = {df} is not allowed: must be >= 1")
    if df <= len(_T95):
        return _T95[df - 1]
    z = Z95
    return z + (z ** 3 + z) / (4 * df) + (5 * z ** 5 + 16 * z ** 3 + 3 * z) / (96 * df * df)


def mean_ci(x) -> dict:
    """Mean and 95 % Student-t confidence interval of independent values (NaN bounds for a
    single value: one sample says nothing about its spread)."""
    x = np.asarray(x, np.float64).ravel()
    if x.size == 0:
        raise ValueError("mean_ci needs at least one value")
    mean = float(x.mean())
    if x.size == 1:
        return {"mean": mean, "ci95": [math.nan, math.nan], "n": 1}
    half = t95(x.size - 1) * float(x.std(ddof=1)) / math.sqrt(x.size)
    return {"mean": mean, "ci95": [mean - half, mean + half], "n": int(x.size)}


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial proportion (sensible at 0 and n).

    The interval always holds ``successes / n``: at 0 and n the float arithmetic of the
    formula can miss the exact bound (0 or 1) by a rounding error, which is clamped."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (min(p, max(0.0, centre - half)), max(p, min(1.0, centre + half)))


def _betacf(a: float, b: float, x: float) -> float:
    """Continued fraction of the regularised incomplete beta function (modified Lentz)."""
    tiny, qab, qap, qam = 1e-300, a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 300):
        m2 = 2 * m
        for num in (m * (b - m) * x / ((qam + m2) * (a + m2)),
                    -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))):
            d = 1.0 + num * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + num / c
            c = c if abs(c) > tiny else tiny
            h *= d * c
        if abs(d * c - 1.0) < 1e-15:
            break
    return h


def incomplete_beta(a: float, b: float, x: float) -> float:
    """The regularised incomplete beta function I_x(a, b), x in [0, 1]."""
    if x <= 0.0 or x >= 1.0:
        return 0.0 if x <= 0.0 else 1.0
    front = math.exp(math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b)
                     + a * math.log(x) + b * math.log1p(-x))
    if x < (a + 1.0) / (a + b + 2.0):
        return front * _betacf(a, b, x) / a
    return 1.0 - front * _betacf(b, a, 1.0 - x) / b


def t_two_sided_p(t: float, df: float) -> float:
    """P(|T| ≥ |t|) for Student's t with ``df`` degrees of freedom."""
    if math.isnan(t):
        return math.nan
    if math.isinf(t):
        return 0.0
    return incomplete_beta(df / 2.0, 0.5, df / (df + t * t))


def paired(a, b) -> dict:
    """Paired comparison of ``a`` and ``b`` (the same seeds / scenarios, in the same order):
    the mean difference a − b with its 95 % t-interval, the t statistic, its two-sided p, and
    the exact two-sided p of the sign-flip permutation test (all 2ⁿ sign patterns of the
    differences, for n ≤ 20; no normality assumed; NaN beyond)."""
    d = np.asarray(a, np.float64).ravel() - np.asarray(b, np.float64).ravel()
    n = d.size
    if n < 2:
        raise ValueError(f"a paired comparison needs at least 2 pairs, not {n}")
    ci = mean_ci(d)
    sd = float(d.std(ddof=1))
    t = ci["mean"] / (sd / math.sqrt(n)) if sd > 0 else (0.0 if ci["mean"] == 0 else math.inf)
    flip = math.nan
    if n <= 20:
        signs = 1 - 2 * ((np.arange(2 ** n)[:, None] >> np.arange(n)) & 1)  # [2ⁿ, n] of ±1
        sums = np.abs(signs @ d)
        flip = float(np.mean(sums >= abs(d.sum()) - 1e-12 * max(1.0, abs(d.sum()))))
    return {"mean_difference": ci["mean"], "ci95": ci["ci95"], "n": n, "t": t, "df": n - 1,
            "p_t": t_two_sided_p(t, n - 1), "p_sign_flip": flip}


def welch(a, b) -> dict:
    """Unpaired comparison (Welch): mean difference a − b, its 95 % interval with
    Welch–Satterthwaite degrees of freedom, t and the two-sided p."""
    a, b = (np.asarray(x, np.float64).ravel() for x in (a, b))
    if a.size < 2 or b.size < 2:
        raise ValueError(f"Welch's test needs at least 2 values per group, not {a.size}, "
                         f"{b.size}")
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    diff, se = float(a.mean() - b.mean()), math.sqrt(va + vb)
    if se == 0:
        return {"mean_difference": diff, "ci95": [diff, diff], "t": math.nan, "df": math.nan,
                "p_t": math.nan}
    df = (va + vb) ** 2 / (va ** 2 / (a.size - 1) + vb ** 2 / (b.size - 1))
    half = t95(max(1, int(df))) * se  # df rounded down: the interval errs on the wide side
    t = diff / se
    return {"mean_difference": diff, "ci95": [diff - half, diff + half], "t": t, "df": float(df),
            "p_t": t_two_sided_p(t, df)}


def _hypergeometric(a: int, row: int, col: int, n: int) -> float:
    """P(the top-left cell = a) for a 2 × 2 table with first row sum ``row``, first column sum
    ``col`` and total ``n`` (margins fixed)."""
    return math.exp(_log_comb(row, a) + _log_comb(n - row, col - a) - _log_comb(n, col))


def _log_comb(n: int, k: int) -> float:
    return math.lgamma(n + 1) - math.lgamma(k + 1) - math.lgamma(n - k + 1)


def fisher_exact(k1: int, n1: int, k2: int, n2: int) -> float:
    """Two-sided p of Fisher's exact test that ``k1`` successes of ``n1`` and ``k2`` of ``n2``
    come from one proportion: the total probability, with all margins fixed, of the tables no
    more likely than the observed one (the usual two-sided rule, with a relative tolerance of
    1e-7 for ties)."""
    if not (0 <= k1 <= n1 and 0 <= k2 <= n2) or n1 + n2 == 0:
        raise ValueError(f"counts {k1}/{n1}, {k2}/{n2} are not allowed: need 0 <= k <= n")
    n, col = n1 + n2, k1 + k2
    lo, hi = max(0, col - (n - n1)), min(n1, col)
    observed = _hypergeometric(k1, n1, col, n)
    p = sum(q for a in range(lo, hi + 1)
            if (q := _hypergeometric(a, n1, col, n)) <= observed * (1 + 1e-7))
    return min(1.0, p)


def holm(p_values) -> list[float]:
    """Holm–Bonferroni adjusted p-values, in the input's order: the i-th smallest p times
    (m − i + 1), made monotone and capped at 1. Rejecting where the adjusted p < α controls
    the family-wise error at α over the m tests. NaN inputs stay NaN and do not count."""
    p = [float(x) for x in p_values]
    ranked = sorted((x, i) for i, x in enumerate(p) if not math.isnan(x))
    m, out, running = len(ranked), [math.nan] * len(p), 0.0
    for j, (x, i) in enumerate(ranked):
        running = max(running, min(1.0, (m - j) * x))
        out[i] = running
    return out


def seeds_to_settle(mean: float, sd: float, most: int = 1000) -> int | None:
    """The fewest seeds n ≥ 2 whose paired 95 % t-interval, at this mean difference and
    standard deviation of the differences, excludes 0 (t_{0.975, n−1}·sd/√n < |mean|); None
    when no n ≤ ``most`` does (a zero mean never does)."""
    if sd == 0:
        return 2 if mean != 0 else None
    for n in range(2, most + 1):
        if t95(n - 1) * sd / math.sqrt(n) < abs(mean):
            return n
    return None


def runs_to_separate(k1: int, n1: int, k2: int, n2: int, most: int = 200) -> int | None:
    """The fewest runs n per group at which the observed proportions k1/n1 and k2/n2 (counts
    rounded) give a Fisher p < 0.05; None when no n ≤ ``most`` does (equal proportions)."""
    p1, p2 = k1 / n1, k2 / n2
    for n in range(2, most + 1):
        if fisher_exact(round(p1 * n), n, round(p2 * n), n) < 0.05:
            return n
    return None
