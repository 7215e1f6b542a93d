"""Causal filters: the lags the docs state, measured-rate preference, restart after gaps,
and the rolling StDev against numpy."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_controller.filters import FILTER_SPECS, AngleRateFilter, RollingStd


def _run(name: str, angle_fn, rate_fn=None, fs: float = 10.0, n: int = 40):
    spec = FILTER_SPECS[name]
    f = AngleRateFilter([spec.angle_taps], [spec.rate_taps])
    dt = 1.0 / fs
    for k in range(n):
        t = k * dt
        r = rate_fn(t) if rate_fn else math.nan
        f.update(t, np.array([angle_fn(t)]), np.array([r]), np.array([True]), np.array([1.0]))
    return f, (n - 1) * dt, dt


@pytest.mark.parametrize('name, angle_lag, rate_lag_diff, rate_lag_meas', [
    ('ma5', 2.0, 4.5, 2.0), ('lowlag', 1.0, 2.5, 1.0),
])
@pytest.mark.parametrize('fs', [10.0, 100.0])
def test_lags_as_documented(name: str, angle_lag: float, rate_lag_diff: float,
                            rate_lag_meas: float, fs: float) -> None:
    spec = FILTER_SPECS[name]
    assert (spec.angle_lag_samples(), spec.rate_lag_samples(False), spec.rate_lag_samples(True)) == (
        angle_lag, rate_lag_diff, rate_lag_meas)
    a = 0.02  # rad/s^2: rate grows linearly, so a delay shows as a rate offset
    f, t_end, dt = _run(name, lambda t: 0.5 * a * t * t, fs=fs)
    # A moving average of a parabola sits above the delayed parabola by a constant; the delay
    # is what matters here.
    assert f.angle[0] == pytest.approx(0.5 * a * (t_end - angle_lag * dt) ** 2, rel=0.05)
    assert f.rate[0] == pytest.approx(a * (t_end - rate_lag_diff * dt), rel=1e-9)
    f, t_end, dt = _run(name, lambda t: 0.5 * a * t * t, rate_fn=lambda t: a * t, fs=fs)
    assert f.rate[0] == pytest.approx(a * (t_end - rate_lag_meas * dt), rel=1e-9)


def test_ramp_angle_lag_exact() -> None:
    f, t_end, dt = _run('ma5', lambda t: 0.1 * t)
    assert f.angle[0] == pytest.approx(0.1 * (t_end - 2 * dt))
    assert f.rate[0] == pytest.approx(0.1)


def test_masked_cases_keep_state() -> None:
    f = AngleRateFilter([5, 3], [5, 3])
    for k in range(10):
        f.update(k * 0.1, np.array([0.1 * k, 0.2 * k]), np.full(2, math.nan),
                 np.array([True, k < 7]), np.full(2, 1.0))
    assert f.rate[0] == pytest.approx(1.0)
    assert f.rate[1] == pytest.approx(2.0)
    assert f.last_stamp[1] == pytest.approx(0.6)


def test_restart_after_gap_does_not_differentiate_across_it() -> None:
    f = AngleRateFilter([5], [5])
    one = np.array([True])
    for k in range(10):
        f.update(k * 0.1, np.array([0.0]), np.array([math.nan]), one, np.array([0.3]))
    f.update(5.0, np.array([0.5]), np.array([math.nan]), one, np.array([0.3]))  # 4.1 s later
    assert f.angle[0] == 0.5 and f.rate[0] == 0.0


@pytest.mark.parametrize('window', [2, 7, 50])
def test_rolling_std_matches_numpy(window: int) -> None:
    rng = np.random.default_rng(window)
    x = rng.normal(size=(3, 200))
    ok = rng.random(size=(3, 200)) > 0.2
    rs = RollingStd([window, window + 3, 10])
    st = rs.initial()
    for k in range(200):
        got, st = rs.advance(st, x[:, k], ok[:, k])
        rs.store(st)
        for c, L in enumerate([window, window + 3, 10]):
            lo = max(0, k + 1 - L)
            vals = x[c, lo:k + 1][ok[c, lo:k + 1]]
            want = vals.std(ddof=1) if vals.size >= 2 else 0.0
            assert got[c] == pytest.approx(want, abs=1e-9), (k, c)


def test_restart_when_time_goes_back() -> None:
    f = AngleRateFilter([5], [5])
    one = np.array([True])
    for k in range(10):
        f.update(5.0 + k * 0.1, np.array([0.01 * k]), np.array([math.nan]), one, np.array([0.3]))
    f.update(0.0, np.array([0.2]), np.array([math.nan]), one, np.array([0.3]))
    assert f.angle[0] == 0.2 and f.rate[0] == 0.0


def test_history_interpolates_and_clamps() -> None:
    from boom_roll_controller.filters import History
    h = History(2, 4)
    for k in range(6):  # wraps: keeps stamps 2..5
        h.push(float(k), np.array([k, 10.0 * k]), np.array([-k, -10.0 * k]))
    np.testing.assert_allclose(h.at(np.array([2.5, 4.0]), 0), [2.5, 40.0])
    np.testing.assert_allclose(h.at(np.array([0.0, 9.0]), 1), [-2.0, -50.0])  # clamped
    h.push(1.0, np.zeros(2), np.zeros(2))  # time went back: history restarts
    assert h.count == 1


def test_history_holds_a_signal_where_a_sample_is_not_good_and_interpolates_per_case_points() -> None:
    from boom_roll_controller.filters import History
    h = History(2, 4, signals=3)
    good = np.array([True, False])
    h.push(0.0)
    h.set_held(2, np.array([1.0, 2.0]), good, np.nan)  # the first sample: nothing to hold
    assert h.newest(2)[0] == 1.0 and np.isnan(h.newest(2)[1])
    h.push(1.0)
    h.set_held(2, np.array([3.0, 4.0]), good, np.nan)
    np.testing.assert_array_equal(h.newest(2), [3.0, np.nan])
    h.set_held(2, np.array([3.0, 4.0]), np.array([True, True]), np.nan)
    np.testing.assert_array_equal(h.newest(2, back=1), [1.0, np.nan])
    np.testing.assert_array_equal(h.stamps(), [0.0, 1.0])
    # (n, m) times: each case's row of points
    np.testing.assert_allclose(h.at(np.array([[0.5, 1.0], [0.0, 0.25]]), 2), [[2.0, 3.0], [np.nan, np.nan]])
    h.push(0.5)  # back in time: the sample before does not count any more
    h.set_held(2, np.array([5.0, 6.0]), np.array([False, False]), -1.0)
    np.testing.assert_array_equal(h.newest(2), [-1.0, -1.0])


def test_all_cases_path_equals_the_per_case_path() -> None:
    # a batch whose every case takes the sample runs a path of its own (spare buffers): each
    # case must come out as it does alone, where a masked neighbour sends it the general way
    rng = np.random.default_rng(3)
    n = 4
    batch = AngleRateFilter([5, 3, 5, 3], [5, 3, 5, 3])
    alone = [AngleRateFilter([t], [t]) for t in (5, 3, 5, 3)]
    gap = np.full(n, 0.5)
    t = 0.0
    for k in range(300):
        t += 0.8 if k == 150 else 0.01  # one gap: every case restarts
        angle = rng.standard_normal(n)
        rate = np.where(rng.random(n) < 0.3, rng.standard_normal(n), np.nan)
        mask = np.ones(n, bool) if k % 9 else rng.random(n) < 0.5
        batch.update(t, angle, rate, mask, gap)
        for j, f in enumerate(alone):
            f.update(t, angle[j:j + 1], rate[j:j + 1], mask[j:j + 1], gap[j:j + 1])
        for j, f in enumerate(alone):
            assert np.array_equal(batch.angle[j:j + 1], f.angle, equal_nan=True), k
            assert np.array_equal(batch.rate[j:j + 1], f.rate, equal_nan=True), k
