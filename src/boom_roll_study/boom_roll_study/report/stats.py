"""Replicate statistics as the study's tables give them: mean, sigma and 95 % CI per group,
one-way ANOVA, Tukey HSD, and compact letter displays (groups sharing a letter do not differ
at the chosen alpha). Pure: numpy and scipy.stats only."""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats as st

from boom_roll_study.report.errors import StatsError


@dataclass(frozen=True)
class GroupSummary:
    """One group's replicates: n, mean, sample sigma (N-1), 95 % CI of the mean (t)."""

    name: str
    n: int
    mean: float
    sigma: float
    ci_low: float
    ci_high: float

    @property
    def ci_half_width(self) -> float:
        return 0.5 * (self.ci_high - self.ci_low)


@dataclass(frozen=True)
class AnovaResult:
    """One-way ANOVA: F statistic, p value, degrees of freedom (between, within)."""

    f: float
    p: float
    df_between: int
    df_within: int


@dataclass(frozen=True)
class GroupComparison:
    """Everything a study table row needs for one metric over several groups."""

    summaries: tuple[GroupSummary, ...]
    anova: AnovaResult | None  # None when fewer than 2 groups, or no variance at all
    tukey_p: np.ndarray | None  # (k, k) p values in the order of summaries
    letters: dict[str, str]


def _finite(name: str, values: Sequence[float]) -> np.ndarray:
    a = np.asarray(values, dtype=float).reshape(-1)
    return a[np.isfinite(a)]


def summarize(name: str, values: Sequence[float], confidence: float = 0.95) -> GroupSummary:
    """Mean, sigma (ddof 1) and the two-sided t confidence interval of the mean; NaN values are
    dropped. One value gives sigma and CI NaN; none raises StatsError."""
    if not 0.0 < confidence < 1.0:
        raise StatsError(f'confidence = {confidence!r} must be in (0, 1)')
    a = _finite(name, values)
    if a.size == 0:
        raise StatsError(f'group {name!r}: no finite values')
    mean = float(np.mean(a))
    if a.size < 2:
        return GroupSummary(name, 1, mean, math.nan, math.nan, math.nan)
    sigma = float(np.std(a, ddof=1))
    half = float(st.t.ppf(0.5 + confidence / 2, a.size - 1)) * sigma / math.sqrt(a.size)
    return GroupSummary(name, int(a.size), mean, sigma, mean - half, mean + half)


def one_way_anova(groups: Mapping[str, Sequence[float]]) -> AnovaResult:
    """scipy.stats.f_oneway over the groups (NaN dropped); needs >= 2 groups with >= 2 values."""
    arrays = {k: _finite(k, v) for k, v in groups.items()}
    if len(arrays) < 2:
        raise StatsError(f'ANOVA needs at least 2 groups, got {len(arrays)}: {list(arrays)}')
    for k, a in arrays.items():
        if a.size < 2:
            raise StatsError(f'group {k!r}: ANOVA needs at least 2 replicates, got {a.size}')
    res = st.f_oneway(*arrays.values())
    n = sum(a.size for a in arrays.values())
    return AnovaResult(float(res.statistic), float(res.pvalue), len(arrays) - 1, n - len(arrays))


def tukey_pvalues(groups: Mapping[str, Sequence[float]]) -> np.ndarray:
    """(k, k) Tukey HSD p values (scipy.stats.tukey_hsd), in the order of `groups`."""
    arrays = [_finite(k, v) for k, v in groups.items()]
    for k, a in zip(groups, arrays):
        if a.size < 2:
            raise StatsError(f'group {k!r}: Tukey HSD needs at least 2 replicates, got {a.size}')
    return np.asarray(st.tukey_hsd(*arrays).pvalue, dtype=float)


def letter_display(means: Mapping[str, float], differ: Mapping[tuple[str, str], bool]) -> dict[str, str]:
    """Compact letter display (Piepho 2004, insert-absorb): groups that share a letter do not
    differ. `differ[(a, b)]` True when a and b differ significantly (either order given).
    Letters run from the largest mean ('a') down, as the study's tables do."""
    names = sorted(means, key=lambda k: (-means[k], k))
    columns: list[set[str]] = [set(names)]
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            if not (differ.get((a, b)) or differ.get((b, a))):
                continue
            new: list[set[str]] = []
            for col in columns:
                if a in col and b in col:
                    new += [col - {a}, col - {b}]
                else:
                    new.append(col)
            # absorb: a column inside another adds nothing
            uniq = []
            for col in new:
                if col and col not in uniq:
                    uniq.append(col)
            columns = [c for c in uniq if not any(c < d for d in uniq)]
    rank = {n: i for i, n in enumerate(names)}
    columns.sort(key=lambda c: min(rank[n] for n in c))
    if len(columns) > 26:
        raise StatsError(f'{len(columns)} letter columns: more than 26 letters needed')
    letters = {n: '' for n in names}
    for j, col in enumerate(columns):
        for n in sorted(col, key=rank.__getitem__):
            letters[n] += chr(ord('a') + j)
    return letters


def compare_groups(groups: Mapping[str, Sequence[float]], alpha: float = 0.05,
                   confidence: float = 0.95) -> GroupComparison:
    """Summaries, ANOVA, Tukey HSD p values and letters for one metric. With one group, or
    groups of one replicate, or identical values everywhere, no test is possible: every group
    gets letter 'a' and anova/tukey are None."""
    if not 0.0 < alpha < 1.0:
        raise StatsError(f'alpha = {alpha!r} must be in (0, 1)')
    sums = tuple(summarize(k, v, confidence) for k, v in groups.items())
    arrays = {k: _finite(k, v) for k, v in groups.items()}
    testable = len(arrays) >= 2 and all(a.size >= 2 for a in arrays.values())
    pooled = np.concatenate(list(arrays.values())) if arrays else np.zeros(0)
    if not testable or float(np.ptp(pooled)) == 0.0:
        return GroupComparison(sums, None, None, {s.name: 'a' for s in sums})
    if all(np.ptp(a) == 0 for a in arrays.values()):
        # no within-group variance (a noise-free model): any difference of means is real
        differ0 = {(a, b): bool(arrays[a][0] != arrays[b][0]) for a in arrays for b in arrays
                   if a < b}
        return GroupComparison(sums, None, None,
                               letter_display({s.name: s.mean for s in sums}, differ0))
    anova = one_way_anova(arrays)
    p = tukey_pvalues(arrays)
    names = list(arrays)
    differ = {(a, b): bool(p[i, j] < alpha) for i, a in enumerate(names)
              for j, b in enumerate(names) if i < j}
    letters = letter_display({s.name: s.mean for s in sums}, differ)
    return GroupComparison(sums, anova, p, letters)
