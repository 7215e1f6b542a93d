"""REP 117 heights (issue 14): the sensor model codes out of range as +inf (no echo) / -inf (too
close); the series builder keeps the codes; the metrics exclude and count every non-finite
height (+inf, -inf, NaN) the same way."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from boom_roll_sim.metrics import RunSeries, format_metric, study_metrics
from boom_roll_sim.sensors import range_limited
from boom_roll_sim.series_io import SeriesBuilder

INF, NAN = math.inf, math.nan
NAMES = ('L2', 'L1', 'R1', 'R2')


def test_range_limited_codes_rep117():
    true = np.array([[0.05, 1.0, 6.0, NAN]])
    meas, valid = range_limited(true, np.zeros_like(true), 0.0, 0.2, 5.0)
    np.testing.assert_array_equal(valid, [[False, True, False, False]])
    assert meas[0, 0] == -INF and meas[0, 1] == 1.0 and meas[0, 2] == INF and math.isnan(meas[0, 3])


def test_range_limited_at_the_limits_is_a_height():
    true = np.array([[0.2, 5.0]])
    meas, valid = range_limited(true, np.zeros_like(true), 0.0, 0.2, 5.0)
    assert valid.all() and np.array_equal(meas, true)


def series(l2: list[float], r2: list[float]) -> RunSeries:
    t = np.arange(len(l2)) * 0.1
    grid_t = np.arange(0.0, 2.0, 0.01)
    zeros = np.zeros(grid_t.size)
    h = np.column_stack([l2, np.ones(len(l2)), np.ones(len(l2)), r2])
    return RunSeries(chassis_t=grid_t, chassis_roll=zeros, chassis_roll_rate=zeros, boom_t=grid_t,
                     boom_roll=zeros, boom_roll_rate=zeros, left_cylinder_extension=zeros,
                     right_cylinder_extension=zeros, heights_t=t, heights=h, height_names=NAMES,
                     target_height=1.0)


@pytest.mark.parametrize('code', [INF, -INF, NAN], ids=['+inf', '-inf', 'NaN'])
def test_metrics_exclude_and_count_every_non_finite_height(code):
    l2 = [1.1, code, 0.9, 1.1, code, 0.9, 1.0, 1.0]
    r2 = [1.0, 1.0, code, 1.0, 1.0, 1.0, 1.0, 1.0]
    m = study_metrics(series(l2, r2), (0.0, 1.0))
    ok_l2 = np.array([1.1, 0.9, 1.1, 0.9, 1.0, 1.0])  # the finite samples, excluded not clipped
    e = np.concatenate([ok_l2 - 1.0, np.zeros(7)])
    assert m['l2_dropouts'] == 2 and m['r2_dropouts'] == 1
    assert m['std_l2_height_m'] == pytest.approx(np.std(ok_l2, ddof=1))
    assert m['std_r2_height_m'] == pytest.approx(0.0)
    assert m['rms_height_error_m'] == pytest.approx(np.sqrt(np.mean(e ** 2)))
    assert m['share_within_0_10_m'] == pytest.approx(np.mean(np.abs(e) <= 0.10))


def test_metrics_count_mixed_codes():
    m = study_metrics(series([INF, -INF, NAN, 1.0], [1.0] * 4), (0.0, 1.0))
    assert m['l2_dropouts'] == 3 and m['r2_dropouts'] == 0
    assert m['rms_height_error_m'] == pytest.approx(0.0)


def heights_msg(t: float, heights: list[float], valid: list[bool]) -> SimpleNamespace:
    stamp = SimpleNamespace(sec=int(t), nanosec=int(round((t % 1) * 1e9)))
    return SimpleNamespace(header=SimpleNamespace(stamp=stamp), names=list(NAMES), heights=heights,
                           valid=valid, target_height=1.0)


def test_series_builder_keeps_rep117_codes_and_drops_flagged_finite_heights():
    b = SeriesBuilder()
    b.add('/boom/heights', heights_msg(1.0, [INF, -INF, NAN, 1.2], [False, False, False, False]))
    b.add('/boom/heights', heights_msg(1.1, [1.0, 1.0, 1.0, INF], [True, True, True, True]))
    h = b.series().heights
    assert h[0, 0] == INF and h[0, 1] == -INF and math.isnan(h[0, 2]) and math.isnan(h[0, 3])
    assert list(h[1, :3]) == [1.0, 1.0, 1.0] and h[1, 3] == INF


@pytest.mark.parametrize('value', [INF, -INF, NAN])
def test_format_metric_non_finite_is_na(value):
    assert format_metric('std_r2_height_m', value) == 'n/a'
