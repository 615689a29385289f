"""Fisher's exact test, Holm's adjustment and the seeds-to-settle estimates of
``antjax.stats`` against hand-worked values."""

from __future__ import annotations

import math

import pytest

from antjax.stats import fisher_exact, holm, runs_to_separate, seeds_to_settle, t95


def test_fisher_matches_hand_worked_tables():
    # 5/5 vs 0/5: only the two extreme tables are as unlikely, each 1 / C(10, 5) = 1/252
    assert fisher_exact(5, 5, 0, 5) == pytest.approx(2 / 252, rel=1e-12)
    # Fisher's tea: 3/4 vs 1/4, margins 4, 4, 4: P(a) = C(4,a)C(4,4-a)/70 = 1,16,36,16,1 / 70;
    # two-sided: every table with P ≤ 16/70, i.e. all but a = 2
    assert fisher_exact(3, 4, 1, 4) == pytest.approx(34 / 70, rel=1e-12)
    # 1/10 vs 11/14 (the textbook example, two-sided p = 0.0027594...)
    assert fisher_exact(1, 10, 11, 14) == pytest.approx(0.0027594, abs=1e-7)
    # equal proportions: p = 1; symmetric in the groups
    assert fisher_exact(2, 5, 2, 5) == pytest.approx(1.0)
    assert fisher_exact(4, 5, 1, 5) == fisher_exact(1, 5, 4, 5)
    # 4/5 vs 1/5: tables a = 0..5 have C(5,a)C(5,5-a)/C(10,5) = 1,25,100,100,25,1 / 252
    assert fisher_exact(4, 5, 1, 5) == pytest.approx(52 / 252, rel=1e-12)


def test_fisher_refuses_impossible_counts():
    with pytest.raises(ValueError, match="counts 6/5"):
        fisher_exact(6, 5, 0, 5)


def test_holm_adjusts_by_rank_and_stays_monotone():
    # sorted 0.005, 0.01, 0.03, 0.04 → × 4, 3, 2, 1 = 0.02, 0.03, 0.06, 0.04 → monotone 0.06
    assert holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert holm([0.5, 0.9]) == pytest.approx([1.0, 1.0])  # capped at 1
    got = holm([0.01, math.nan, 0.02])  # NaN is not a test: m = 2
    assert got[0] == pytest.approx(0.02) and math.isnan(got[1]) and got[2] == pytest.approx(0.02)


def test_seeds_to_settle_is_the_first_n_whose_interval_excludes_0():
    # mean 1, sd 2: need t_{n−1}·2/√n < 1; n = 18: 2.110·2/√18 = 0.995 < 1, n = 17: 1.03
    assert seeds_to_settle(1.0, 2.0) == 18
    assert t95(16) * 2 / math.sqrt(17) > 1 > t95(17) * 2 / math.sqrt(18)
    assert seeds_to_settle(-1.0, 2.0) == 18  # either sign
    assert seeds_to_settle(0.0, 1.0) is None and seeds_to_settle(0.3, 0.0) == 2
    assert seeds_to_settle(1e-3, 1.0, most=50) is None


def test_runs_to_separate_scales_the_observed_proportions():
    # 4/5 vs 1/5 (p = 0.21) scaled: 5/6 vs 1/6 p = 0.080; 6/7 vs 1/7: the tables a = 0, 1,
    # 6, 7 of C(7,a)C(7,7−a)/C(14,7) = 1, 49, 49, 1 / 3432, p = 100/3432 = 0.029
    assert fisher_exact(6, 7, 1, 7) == pytest.approx(100 / 3432, rel=1e-12)
    assert fisher_exact(5, 6, 1, 6) > 0.05
    assert runs_to_separate(4, 5, 1, 5) == 7
    assert runs_to_separate(2, 5, 2, 5) is None
