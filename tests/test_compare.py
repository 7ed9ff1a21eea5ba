"""The verdict rule's interval (analysis/compare.py) against hand computation and scipy's own
Welch test, and its outcomes at the edges."""
import numpy as np
import pytest
from scipy import stats

from discor_platform.analysis.compare import welch


def test_welch_interval_by_hand():
    """a = [1, 2, 3, 4] (mean 2.5, var 5/3), b = [0, 0, 1, 1] (mean 0.5, var 1/3):
    se^2 = 5/12 + 1/12 = 1/2; df = (1/2)^2 / ((5/12)^2/3 + (1/12)^2/3) = 0.25 / (26/432) = 4.1538;
    half-width = t_{0.975, 4.1538} * sqrt(1/2)."""
    d = welch([1, 2, 3, 4], [0, 0, 1, 1])
    assert d.diff == pytest.approx(2.0)
    assert d.df == pytest.approx(0.25 / (26 / 432))
    half = stats.t.ppf(0.975, 0.25 / (26 / 432)) * np.sqrt(0.5)
    assert (d.lo, d.hi) == (pytest.approx(2 - half), pytest.approx(2 + half))
    assert 1.9 < half < 2.0  # t_{0.975, ~4.15} ~ 2.75 (the table value near df 4), times 0.707
    # scipy's Welch test (an independent route) gives the same interval
    ci = stats.ttest_ind([1, 2, 3, 4], [0, 0, 1, 1], equal_var=False).confidence_interval(0.95)
    assert (d.lo, d.hi) == (pytest.approx(ci.low), pytest.approx(ci.high))


def test_outcomes_of_the_rule():
    assert welch([5.0, 5.1, 4.9, 5.0], [1.0, 1.1, 0.9, 1.0]).outcome(">") == "holds"
    assert welch([1.0, 1.1, 0.9, 1.0], [5.0, 5.1, 4.9, 5.0]).outcome(">") == "contradicted"
    overlapping = welch([1, 2, 3, 4], [2, 3, 1, 2])
    assert overlapping.outcome(">") == "unresolved" and overlapping.outcome(">=") == "holds"
    assert welch([1.0, 1.1, 0.9, 1.0], [5.0, 5.1, 4.9, 5.0]).outcome("<") == "holds"
    assert welch([1.0, 1.1, 0.9, 1.0], [5.0, 5.1, 4.9, 5.0]).outcome(">=") == "contradicted"
    with pytest.raises(ValueError, match="valid"):
        overlapping.outcome("!=")


def test_one_sample_and_degenerate_cases():
    """Against 0: Student's t interval, df = n - 1 (scipy's one-sample test agrees)."""
    d = welch([-0.06, -0.05, -0.07, -0.04])
    ci = stats.ttest_1samp([-0.06, -0.05, -0.07, -0.04], 0.0).confidence_interval(0.95)
    assert d.df == 3 and (d.lo, d.hi) == (pytest.approx(ci.low), pytest.approx(ci.high))
    assert d.outcome("<") == "holds"
    one = welch([1.0], [0.0, 1.0])
    assert np.isnan(one.lo) and one.outcome(">") == "unresolved"
    same = welch([1.0, 1.0], [1.0, 1.0])  # no spread at all: the interval is the point
    assert (same.lo, same.hi) == (0.0, 0.0) and same.outcome(">") == "unresolved"
    assert welch([2.0, 2.0], [1.0, 1.0]).outcome(">") == "holds"
    # a missing value (a seed without the metric) decides nothing, not even "not worse"
    missing = welch([1.0, float("nan"), 1.2, 0.9], [0.0, 0.1, 0.2, 0.1])
    assert np.isnan(missing.lo) and missing.outcome(">=") == "unresolved" and missing.outcome(">") == "unresolved"


def test_censored_permutation_test_by_hand():
    """4 vs 4 with complete separation: the observed split is 1 of C(8, 4) = 70, p = 1/70."""
    from discor_platform.analysis.compare import censored_slower

    inf = float("inf")
    slow = censored_slower([100, 200, inf, inf], [4, 5, 6, 7])
    assert slow.p_slower == pytest.approx(1 / 70) and slow.outcome() == "holds"
    assert censored_slower([4, 5, 6, 7], [100, 200, inf, inf]).outcome() == "contradicted"
    # all never on both sides: every split ties, nothing is decided
    tie = censored_slower([inf] * 4, [inf] * 4)
    assert tie.p_slower == 1.0 and tie.outcome() == "unresolved"
    # one overlap: A's ranks {3, 5, 6, 8}... sum 22 of max 26: the splits with sum >= 22 are
    # those of sum 22..26 = 1 + 1 + 2 + 3 + 5 = 12 of 70 (counted by hand from the partitions)
    mixed = censored_slower([3, 5, 6, 8], [1, 2, 4, 7])
    assert mixed.p_slower == pytest.approx(12 / 70) and mixed.outcome() == "unresolved"
