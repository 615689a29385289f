"""Experiment helpers: the Wilson interval, resuming run folders."""

from __future__ import annotations

import pytest

from antjax.experiments.common import wilson


@pytest.mark.parametrize("k, n, lo, hi", [
    (0, 10, 0.0, 0.2775),   # hand-worked: z²/(n+z²) = 3.8416/13.8416
    (10, 10, 0.7225, 1.0),
    (5, 10, 0.2366, 0.7634),
])
def test_wilson_interval(k, n, lo, hi):
    a, b = wilson(k, n)
    assert a == pytest.approx(lo, abs=1e-4) and b == pytest.approx(hi, abs=1e-4)


def test_wilson_without_runs_is_uninformative():
    assert wilson(0, 0) == (0.0, 1.0)
