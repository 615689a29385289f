"""Confidence intervals used wherever antjax reports a number (champions, experiments).

Plain NumPy, no SciPy: Student's t quantile from a table (df ≤ 30) and a Cornish–Fisher
expansion beyond it, the Wilson score interval for proportions.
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
