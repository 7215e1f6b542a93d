"""The series builders keep numbers in numpy blocks (issue 12: the bench kept ~200 MB of
message tuples per sim hour): SeriesBuilder gives the series the messages carry, sample for
sample; MetricSeriesBuilder keeps a tenth of the boom stream and no unused field, and its
metrics equal SeriesBuilder's bit for bit, in any arrival order; storage per sample is
bounded."""
from __future__ import annotations

import math
import tracemalloc
from collections.abc import Iterator
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from boom_roll_common.stamps import stamp_seconds
from boom_roll_controller.presets import controller_params
from boom_roll_sim import series_columns
from boom_roll_sim.batch import Case, run_batch
from boom_roll_sim.metrics import HOLD_TOLERANCE_S, LOG_PERIOD, RunSeries, resample_hold, study_metrics
from boom_roll_sim.series_columns import Columns, HoldSamples, hold_instant
from boom_roll_sim.series_io import TAIL_S, MetricSeriesBuilder, SeriesBuilder

WINDOW = (0.5, 3.5)


def stamp(t: float) -> SimpleNamespace:
    ns = round(t * 1e9)
    return SimpleNamespace(sec=ns // 10**9, nanosec=ns % 10**9)


def header(t: float) -> SimpleNamespace:
    return SimpleNamespace(stamp=stamp(t))


def as_stamped(t: np.ndarray) -> np.ndarray:
    """Times as they come back from a message's header."""
    return np.array([stamp_seconds(stamp(float(x))) for x in t])


@pytest.fixture(scope='module')
def run() -> RunSeries:
    params, _ = controller_params('5', None, [])
    s = run_batch([Case('sine_3.5deg_4s', params, seed=0, duration=4.0)])[0].series
    rng = np.random.default_rng(12)
    # Dropouts and not-valid samples, so NaN handling is part of the comparison.
    heights = s.heights.copy()
    heights[rng.random(heights.shape) < 0.05] = math.inf
    heights[rng.random(heights.shape) < 0.05] = math.nan
    roll = s.boom_roll.copy()
    roll[rng.random(roll.size) < 0.02] = math.nan
    n = s.command_t.size  # the batch has no truth: a made-up one at the command times
    return RunSeries(**{**s.__dict__, 'heights': heights, 'boom_roll': roll,
                        'truth_t': s.command_t.copy(), 'truth_chassis_roll': rng.normal(0, 0.01, n),
                        'truth_boom_roll': rng.normal(0, 0.01, n),
                        'truth_boom_angle_to_ground': rng.normal(0, 0.02, n),
                        'truth_heights': rng.normal(1.0, 0.1, (n, len(s.height_names)))})


def messages(s: RunSeries) -> Iterator[tuple[str, Any]]:
    """The run's topics as message-like objects, in stamp order (as the collector gets them)."""
    rows: list[tuple[float, str, Any]] = []
    for t, r, rr in zip(s.chassis_t, s.chassis_roll, s.chassis_roll_rate, strict=True):
        rows.append((t, '/chassis/state', SimpleNamespace(
            header=header(t), roll=r, roll_rate=rr, valid=bool(np.isfinite(r)))))
    for t, r, rr, xl, xr in zip(s.boom_t, s.boom_roll, s.boom_roll_rate,
                                s.left_cylinder_extension, s.right_cylinder_extension, strict=True):
        rows.append((t, '/boom/state', SimpleNamespace(
            header=header(t), roll=r, roll_rate=rr, left_cylinder_extension=xl,
            right_cylinder_extension=xr, roll_valid=bool(np.isfinite(r)), cylinders_valid=True)))
    for t, h in zip(s.heights_t, s.heights, strict=True):
        rows.append((t, '/boom/heights', SimpleNamespace(
            header=header(t), names=list(s.height_names), heights=list(h),
            valid=list(np.isfinite(h)), target_height=s.target_height)))
    for t, c, m in zip(s.command_t, s.current, s.mode, strict=True):
        rows.append((t, '/damper/command', SimpleNamespace(
            header=header(t), currents=[c, c, c, c], mode=int(m))))
    assert s.truth_t is not None and s.truth_heights is not None
    for i, t in enumerate(s.truth_t):
        rows.append((t, '/sim/truth', SimpleNamespace(
            header=header(t), chassis_roll=s.truth_chassis_roll[i],  # type: ignore[index]
            boom_roll=s.truth_boom_roll[i],  # type: ignore[index]
            boom_angle_to_ground=s.truth_boom_angle_to_ground[i],  # type: ignore[index]
            heights=list(s.truth_heights[i]))))
    rows.sort(key=lambda r: r[0])
    return ((topic, msg) for _, topic, msg in rows)


def same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def assert_same_metrics(a: dict[str, float], b: dict[str, float]) -> None:
    assert a.keys() == b.keys()
    differ = {k: (a[k], b[k]) for k in a if not same(a[k], b[k])}
    assert not differ, differ


def test_series_builder_gives_the_samples_the_messages_carry(run: RunSeries) -> None:
    got = SeriesBuilder().add_all(messages(run)).series()
    for name in RunSeries.__dataclass_fields__:
        want, have = getattr(run, name), getattr(got, name)
        if name.endswith('_t'):
            want = as_stamped(want)
        if name == 'heights':  # a height flagged not valid is NaN, the codes stay
            want = np.where(np.isfinite(want) | np.isinf(want), want, np.nan)
        if isinstance(want, np.ndarray):
            assert have.dtype == want.dtype and have.shape == want.shape, name
            np.testing.assert_array_equal(have, want, err_msg=name)  # NaN == NaN here
        else:
            assert have == want, name


@pytest.mark.parametrize('order', ['stamp', 'shuffled', 'reversed'])
def test_metric_builder_gives_the_same_metrics_bit_for_bit(run: RunSeries, order: str) -> None:
    msgs = list(messages(run))
    if order == 'shuffled':  # late samples: every instant's hold must still be the right one
        perm = np.random.default_rng(3).permutation(len(msgs))
        msgs = [msgs[i] for i in perm]
    elif order == 'reversed':
        msgs = msgs[::-1]
    full = SeriesBuilder().add_all(msgs).series()
    compact_builder = MetricSeriesBuilder().add_all(msgs)
    compact = compact_builder.series()
    assert compact.boom_t.size <= full.boom_t.size // 9  # a tenth of the 100 Hz stream is kept
    for window in (WINDOW, (0.0, 4.0), (1.234, 2.0)):
        assert_same_metrics(study_metrics(compact, window), study_metrics(full, window))


@pytest.mark.parametrize('order', ['stamp', 'shuffled'])
@pytest.mark.parametrize('window', [(0.5, 2.0), (0.0, 0.8), (1.0, 2.9)])
def test_metric_builder_keeping_only_the_window_gives_the_same_metrics(
        run: RunSeries, window: tuple[float, float], order: str) -> None:
    msgs = list(messages(run))
    if order == 'shuffled':
        msgs = [msgs[i] for i in np.random.default_rng(5).permutation(len(msgs))]
    full = SeriesBuilder().add_all(msgs).series()
    b = MetricSeriesBuilder()
    b.keep_until(window[1])
    compact = b.add_all(msgs).series()
    assert compact.heights_t.max() <= window[1] + TAIL_S < full.heights_t.max()  # a real cut
    assert_same_metrics(study_metrics(compact, window), study_metrics(full, window))


def test_metric_builder_with_stamps_off_the_log_grid_and_ties() -> None:
    """Stamps jittered around the 10 Hz instants (within the hold tolerance and just outside
    it) and repeated stamps: the hold picks what a full series' hold picks."""
    rng = np.random.default_rng(7)
    instants = np.arange(0, 300) * LOG_PERIOD
    t = np.concatenate([rng.uniform(0, 30, 2000), instants + HOLD_TOLERANCE_S,
                        instants + 2 * HOLD_TOLERANCE_S, instants - HOLD_TOLERANCE_S,
                        np.repeat(rng.uniform(0, 30, 50), 3)])
    x = rng.normal(size=t.size)
    order = rng.permutation(t.size)
    kept = HoldSamples()
    for i in order:
        kept.add(float(t[i]), float(x[i]))
    kt, kx = kept.arrays()
    by_time = np.argsort(t[order], kind='stable')
    ft, fx = t[order][by_time], x[order][by_time]
    grid = np.arange(-3, 310) * LOG_PERIOD
    np.testing.assert_array_equal(resample_hold(kt, kx, grid), resample_hold(ft, fx, grid))
    assert kt[-1] == ft[-1] and kt.size <= 301  # one a log instant at most


@pytest.mark.parametrize('t', [0.0, 1e-9, 2e-9, 0.1, 0.1 + 1e-9, 0.1 + 1.1e-9, 0.3, 12.7, -0.05])
def test_hold_instant_is_the_first_instant_that_sees_the_stamp(t: float) -> None:
    k = hold_instant(t)
    assert t <= k * LOG_PERIOD + HOLD_TOLERANCE_S
    assert not t <= (k - 1) * LOG_PERIOD + HOLD_TOLERANCE_S


def test_columns_keep_rows_across_blocks() -> None:
    c = Columns(3, block_rows=4)
    rows = [(i, i * 0.5, -i) for i in range(11)]
    for r in rows:
        c.append(r)
    assert len(c) == 11 and c.nbytes == 3 * 4 * 3 * 8
    np.testing.assert_array_equal(c.array(), np.array(rows, dtype=float))
    assert Columns(2).array().shape == (0, 2)


def hour_rates(seconds: float) -> Iterator[tuple[str, Any]]:
    """The bench's topics at their rates (chassis 10, boom 100, heights 20, command and truth
    50 Hz) for `seconds` of sim time."""
    names = ['L2', 'L1', 'R1', 'R2']
    for i in range(round(seconds * 100)):
        t = i * 0.01
        yield '/boom/state', SimpleNamespace(header=header(t), roll=0.01 * math.sin(t), roll_rate=0.0,
                                             left_cylinder_extension=0.1,
                                             right_cylinder_extension=0.1, roll_valid=True,
                                             cylinders_valid=True)
        if i % 2 == 0:
            yield '/damper/command', SimpleNamespace(header=header(t), currents=[0.5] * 4, mode=1)
            yield '/sim/truth', SimpleNamespace(header=header(t), chassis_roll=0.0, boom_roll=0.0,
                                                boom_angle_to_ground=0.01, heights=[1.0] * 4)
        if i % 5 == 0:
            yield '/boom/heights', SimpleNamespace(header=header(t), names=names, heights=[1.0] * 4,
                                                   valid=[True] * 4, target_height=1.0)
        if i % 10 == 0:
            yield '/chassis/state', SimpleNamespace(header=header(t), roll=0.0, roll_rate=0.0,
                                                    valid=True)


# Bytes per second of sim time at those rates (t, value columns of float64, int16 mode): boom
# 10 Hz * 16 after the hold, chassis 10 * 16, heights 20 * (8 + 2 * 8), command 50 * (16 + 2),
# truth 50 * 16 -> 2500 B/s, 9 MB per sim hour.
METRIC_BYTES_PER_S = 10 * 16 + 10 * 16 + 20 * 24 + 50 * 18 + 50 * 16


def test_metric_builder_keeping_a_window_stops_growing_after_it() -> None:
    short, long = MetricSeriesBuilder(), MetricSeriesBuilder()
    for b in (short, long):
        b.keep_until(20.0)
    short.add_all(hour_rates(22.0))
    long.add_all(hour_rates(200.0))
    assert long.nbytes == short.nbytes


@pytest.mark.parametrize('builder,bound', [(MetricSeriesBuilder, METRIC_BYTES_PER_S),
                                           (SeriesBuilder, None)])
def test_storage_per_sim_second_is_bounded(builder: type, bound: int | None,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(series_columns, 'BLOCK_ROWS', 256)  # blocks being filled: a small part
    seconds = 300.0
    b = builder()
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        b.add_all(hour_rates(seconds))
        traced = tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()
    if bound is None:  # every field of every sample as float64 (mode int16), no message objects
        bound = 10 * 3 * 8 + 100 * 5 * 8 + 20 * 5 * 8 + 50 * (16 + 2) + 50 * 8 * 8
    slack = 1.05 * bound * seconds + 12 * 8 * 256 * 8  # one block each not full yet
    assert b.nbytes <= slack
    assert traced <= slack, f'{traced / seconds:.0f} B per sim second, bound {bound}'
    assert traced >= 0.9 * bound * seconds  # the bound is tight: the samples are really kept
