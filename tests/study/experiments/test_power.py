"""The field plan's power core: the two-sided two-sample t-test's exact power (noncentral t)
against published sample sizes and a Monte Carlo of the test itself; bad values refused."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from boom_roll_study.experiments.power import PowerError, detectable_effect, passes_needed, power


# Per-arm n for alpha 0.05 two-sided, power 0.8: statsmodels TTestIndPower.solve_power gives
# 393.41, 63.77, 25.52, 16.71 for d = 0.2, 0.5, 0.8, 1.0 (Cohen 1988, table 2.4.1: 393, 64,
# 26, 17), so the fewest whole passes are:
@pytest.mark.parametrize(('d', 'n'), [(0.2, 394), (0.5, 64), (0.8, 26), (1.0, 17)])
def test_passes_needed_matches_the_published_sample_sizes(d: float, n: int) -> None:
    assert passes_needed(d) == n
    assert power(d, n) >= 0.8 > power(d, n - 1)


def test_power_of_no_effect_is_the_level_and_grows_with_n_and_effect() -> None:
    # scipy 1.11's noncentral t (Ubuntu 24.04) is off by 2e-10 at noncentrality 0
    assert power(0.0, 4) == pytest.approx(0.05, abs=1e-8)
    assert power(0.0, 30, alpha=0.01) == pytest.approx(0.01, abs=1e-8)
    assert power(1.0, 4) < power(1.0, 8) < power(1.0, 16)
    assert power(0.5, 10) < power(1.0, 10) < power(2.0, 10)
    assert power(-1.2, 6) == power(1.2, 6)


def test_power_agrees_with_a_monte_carlo_of_the_t_test() -> None:
    rng = np.random.default_rng(2025)
    reps, n, d = 40_000, 4, 2.0
    a = rng.standard_normal((reps, n))
    b = rng.standard_normal((reps, n)) + d
    p = stats.ttest_ind(a, b, axis=1).pvalue
    rate = float(np.mean(p < 0.05))
    sigma = math.sqrt(rate * (1 - rate) / reps)
    assert abs(rate - power(d, n)) < 4 * sigma
    # a normal approximation would be far off at 4 passes: the exact power is well below it
    z = stats.norm.ppf(0.975)
    assert power(d, n) < stats.norm.sf(z - d * math.sqrt(n / 2)) - 0.1


def test_detectable_effect_is_where_the_power_reaches_the_target() -> None:
    for n in (2, 4, 17, 64):
        d = detectable_effect(n)
        assert power(d, n) == pytest.approx(0.8, abs=1e-8)
    assert detectable_effect(64) < 0.5 < detectable_effect(63)
    assert detectable_effect(4) == pytest.approx(2.38, abs=0.01)  # 4 passes: 2.4 SD or more


def test_no_effect_never_reaches_the_power() -> None:
    assert passes_needed(0.0) is None


@pytest.mark.parametrize(('call', 'match'), [
    (lambda: power(1.0, 1), r'passes per arm = 1: allowed an integer >= 2'),
    (lambda: power(1.0, 4, alpha=1.5), r'alpha = 1.5: allowed \(0, 1\)'),
    (lambda: power(math.nan, 4), r'effect size = nan'),
    (lambda: passes_needed(1.0, target=0.01), r'power = 0.01: allowed \(0.05, 1\)'),
    (lambda: detectable_effect(4, target=1.0), r'power = 1.0: allowed \(0.05, 1\)'),
])
def test_bad_values_are_refused_by_name(call, match: str) -> None:
    with pytest.raises(PowerError, match=match):
        call()
