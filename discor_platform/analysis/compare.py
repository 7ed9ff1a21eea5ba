"""The verdict rule of results/README.md: is configuration A above B, judged from per-seed
values by Welch's t interval of the difference of means (unequal variances, Welch-Satterthwaite
degrees of freedom). At n = 4 a percentile bootstrap of each mean under-covers, and two
overlapping per-configuration intervals say nothing about their difference; the t interval of
the difference is what the rule reads."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

LEVEL = 0.95


@dataclass(frozen=True)
class Difference:
    """mean(a) - mean(b) with its Welch interval; for one sample (b empty), mean(a) - 0 with the
    Student t interval."""
    diff: float
    lo: float
    hi: float
    df: float
    n_a: int
    n_b: int

    def outcome(self, ordering: str = ">") -> str:
        """'holds', 'contradicted' or 'unresolved' for a > b ('>'), a < b ('<'), or a >= b ('>='):
        a strict ordering holds when the whole interval is on its side of 0 and is contradicted
        when the whole interval is on the other side; 'a >= b' holds unless contradicted."""
        if ordering not in (">", "<", ">=", "<="):
            raise ValueError(f"unknown ordering {ordering!r}; valid: >, <, >=, <=")
        if not (np.isfinite(self.lo) and np.isfinite(self.hi)):
            return "unresolved"  # no interval (a missing value, or one seed): nothing is decided
        above, below = self.lo > 0, self.hi < 0
        if ordering == ">":
            return "holds" if above else "contradicted" if below else "unresolved"
        if ordering == "<":
            return "holds" if below else "contradicted" if above else "unresolved"
        if ordering == ">=":
            return "contradicted" if below else "holds"
        return "contradicted" if above else "holds"  # "<="

    def __str__(self) -> str:
        return f"{self.diff:+.2f} [{self.lo:+.2f}, {self.hi:+.2f}]"


def welch(a, b=None, level: float = LEVEL) -> Difference:
    """The difference of the means of ``a`` and ``b`` (``b`` None: of ``a`` and 0) and its t
    interval. Fewer than 2 values on a side, or a missing (non-finite) one: no interval (nan bounds),
    which no ordering reads as holding."""
    a = np.asarray(a, float)
    if b is None:
        n = len(a)
        if n < 2 or not np.isfinite(a).all():
            return Difference(float(a.mean()) if n else np.nan, np.nan, np.nan, np.nan, n, 0)
        se, df = a.std(ddof=1) / np.sqrt(n), n - 1
        diff = float(a.mean())
        n_b = 0
    else:
        b = np.asarray(b, float)
        if len(a) < 2 or len(b) < 2 or not (np.isfinite(a).all() and np.isfinite(b).all()):
            return Difference(float(a.mean() - b.mean()), np.nan, np.nan, np.nan, len(a), len(b))
        va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
        se = np.sqrt(va + vb)
        df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1)) if se > 0 else np.inf
        diff, n_b = float(a.mean() - b.mean()), len(b)
    half = float(stats.t.ppf(0.5 + level / 2, df) * se) if se > 0 else 0.0
    return Difference(diff, diff - half, diff + half, float(df), len(a), n_b)


@dataclass(frozen=True)
class Censored:
    """Is A slower than B, from iteration counts censored at the budget (inf: never solved)?
    An exact one-sided permutation test of the rank sum (mid-ranks for ties; every never ties with
    every other never): p_slower is the share of the C(n_a + n_b, n_a) splits whose rank sum for A
    is at least the observed one, p_faster the same the other way."""
    median_a: float
    median_b: float
    p_slower: float
    p_faster: float

    def outcome(self, level: float = LEVEL) -> str:
        alpha = 1 - level
        return "holds" if self.p_slower < alpha else "contradicted" if self.p_faster < alpha else "unresolved"

    def __str__(self) -> str:
        def fmt(m):
            return "never" if not np.isfinite(m) else f"{m:.0f}"
        return f"median {fmt(self.median_a)} vs {fmt(self.median_b)}, p = {self.p_slower:.3f}"


def censored_slower(a, b) -> Censored:
    from itertools import combinations

    a, b = np.asarray(a, float), np.asarray(b, float)
    both = np.concatenate([a, b])
    ranks = stats.rankdata(both)  # inf ranks last; equal values (two nevers) share a mid-rank
    observed = ranks[: len(a)].sum()
    sums = np.array([ranks[list(idx)].sum() for idx in combinations(range(len(both)), len(a))])
    return Censored(float(np.median(a)), float(np.median(b)),
                    float((sums >= observed - 1e-9).mean()), float((sums <= observed + 1e-9).mean()))
