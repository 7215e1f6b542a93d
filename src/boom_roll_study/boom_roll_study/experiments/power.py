"""Power of the two-sided two-sample t-test with equal arms (pooled variance), exactly: the
test statistic under a true difference delta follows the noncentral t with 2n - 2 degrees of
freedom and noncentrality delta / (sigma * sqrt(2 / n)) (scipy.stats.nct), so small n (the
field's 4 passes per arm) get their real power, not a normal approximation's.

Pure: scipy and the standard library only.
"""
from __future__ import annotations

import math

from scipy import optimize, stats

N_MAX = 100_000  # passes per arm beyond any field campaign; the search stops here


class PowerError(ValueError):
    """A power question with a value outside its allowed range (the message names it)."""


def _check(name: str, value: float, low: float, high: float, *, open_low: bool = True,
           open_high: bool = True) -> float:
    v = float(value)
    below = v <= low if open_low else v < low
    above = v >= high if open_high else v > high
    if not math.isfinite(v) or below or above:
        lo, hi = ('(' if open_low else '['), (')' if open_high else ']')
        raise PowerError(f'{name} = {value!r}: allowed {lo}{low:g}, {high:g}{hi}')
    return v


def power(effect: float, n: int, alpha: float = 0.05) -> float:
    """Probability that a two-sided two-sample t-test at level `alpha` with `n` passes in each
    arm rejects equal means when the true difference is `effect` pass-to-pass standard
    deviations (Cohen's d, either sign)."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise PowerError(f'passes per arm = {n!r}: allowed an integer >= 2')
    _check('alpha', alpha, 0.0, 1.0)
    d = abs(_check('effect size', effect, -math.inf, math.inf, open_low=False, open_high=False))
    df = 2 * n - 2
    crit = float(stats.t.ppf(1.0 - alpha / 2.0, df))
    ncp = d * math.sqrt(n / 2.0)
    # both tails: a test that rejects on the wrong side still rejects
    return float(stats.nct.sf(crit, df, ncp) + stats.nct.cdf(-crit, df, ncp))


def passes_needed(effect: float, alpha: float = 0.05, target: float = 0.8) -> int | None:
    """The fewest passes per arm (>= 2) whose power reaches `target`; None if even N_MAX
    passes do not (a zero or vanishing effect)."""
    _check('alpha', alpha, 0.0, 1.0)
    _check('power', target, alpha, 1.0)
    if power(effect, N_MAX, alpha) < target:
        return None
    lo, hi = 1, 2
    while power(effect, hi, alpha) < target:  # power grows with n: bracket, then bisect
        lo, hi = hi, min(2 * hi, N_MAX)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if power(effect, mid, alpha) < target else (lo, mid)
    return hi


def detectable_effect(n: int, alpha: float = 0.05, target: float = 0.8) -> float:
    """The smallest effect size (in pass-to-pass standard deviations) that `n` passes per arm
    detect with power `target`."""
    _check('power', target, alpha, 1.0)
    power(0.0, n, alpha)  # validates n and alpha
    hi = 1.0
    while power(hi, n, alpha) < target:
        hi *= 2.0
    return float(optimize.brentq(lambda d: power(d, n, alpha) - target, 0.0, hi, xtol=1e-10))
