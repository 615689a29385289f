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
    """95 % Wilson score interval of a binomial proportion (sensible at 0 and n)."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))
