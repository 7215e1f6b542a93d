"""The study's test metrics from recorded streams (sim, batch or rosbag; no sim import).

Signal processing (docs/field_figures.md): every stream is first read as a 10 Hz logger would record it
(the latest sample at each 0.1 s instant), angles get a centered 5-sample moving average,
rates are differences of the filtered angles / 0.1 s smoothed by another 5-sample moving
average. Heights are used sample by sample (out-of-range samples are excluded and counted:
every non-finite height, REP 117's +inf no echo, -inf too close and NaN invalid).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

F = npt.NDArray[np.float64]
LOG_PERIOD = 0.1  # s, the study's 10 Hz signals
RAISED_MODES = (1, 2, 3)  # DamperMode TRIGGERED, HOLD, RAMP
HOLD_TOLERANCE_S = 1e-9  # a sample stamped this much after a log instant still counts for it
METRIC_HEIGHTS = ('L2', 'R2')  # the height sensors the metrics read


@dataclass(frozen=True)
class RunSeries:
    """What the topics of one run carried, as numpy arrays (SI units, times in s)."""

    chassis_t: F
    chassis_roll: F
    chassis_roll_rate: F
    boom_t: F
    boom_roll: F
    boom_roll_rate: F
    left_cylinder_extension: F
    right_cylinder_extension: F
    heights_t: F
    heights: F  # (m, k)
    height_names: tuple[str, ...]
    target_height: float
    command_t: F = field(default_factory=lambda: np.zeros(0))
    current: F = field(default_factory=lambda: np.zeros(0))
    mode: npt.NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    truth_t: F | None = None
    truth_chassis_roll: F | None = None
    truth_boom_roll: F | None = None
    truth_boom_angle_to_ground: F | None = None
    truth_heights: F | None = None  # (m, k)


def ma5(x: F) -> F:
    """Centered 5-sample moving average (edges: the window shrinks)."""
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        return x
    # 'full' sliced to the centre, not 'same': for fewer than 5 samples 'same' returns 5.
    c = np.convolve(x, np.ones(5), mode='full')[2:2 + x.size]
    n = np.convolve(np.ones_like(x), np.ones(5), mode='full')[2:2 + x.size]
    return c / n


def resample_hold(t: F, x: F, grid: F) -> F:
    """The latest sample at or before each grid time (NaN before the first)."""
    t = np.asarray(t, dtype=float)
    if t.size == 0:
        return np.full(grid.shape, np.nan)
    idx = np.searchsorted(t, grid + HOLD_TOLERANCE_S, side='right') - 1
    out = np.asarray(x, dtype=float)[np.clip(idx, 0, None)]
    return np.where(idx >= 0, out, np.nan)


def filtered_angle_rate(t: F, angle: F, grid: F) -> tuple[F, F]:
    """Study filter: (MA5 angle, MA5 of its difference / 0.1 s) on the 10 Hz grid."""
    a = ma5(resample_hold(t, angle, grid))
    r = np.empty_like(a)
    r[1:] = np.diff(a) / LOG_PERIOD
    r[:1] = r[1:2] if a.size > 1 else np.nan
    return a, ma5(r)


def hold_weights(t: F) -> F:
    """Seconds each sample of a zero-order-hold signal holds (the last: the median period)."""
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        return np.ones(t.shape)
    return np.diff(t, append=t[-1] + float(np.median(np.diff(t))))


def _std(x: F) -> float:
    x = x[np.isfinite(x)]
    return float(np.std(x, ddof=1)) if x.size > 1 else float('nan')


def study_metrics(s: RunSeries, window: tuple[float, float]) -> dict[str, float]:
    """The study's metrics over window (t0, t1) s, SI units in the keys."""
    t0, t1 = window
    span_end = max([t1] + [float(a[-1]) for a in (s.chassis_t, s.boom_t) if a.size])
    grid = np.arange(round(t0 / LOG_PERIOD) - 3, round(span_end / LOG_PERIOD) + 4) * LOG_PERIOD
    grid = grid[grid >= 0.0]
    win = (grid >= t0 - 1e-9) & (grid <= t1 + 1e-9)
    cr, crr = filtered_angle_rate(s.chassis_t, s.chassis_roll, grid)
    br, brr = filtered_angle_rate(s.boom_t, s.boom_roll, grid)
    out: dict[str, float] = {
        'std_chassis_roll_rad': _std(cr[win]),
        'std_chassis_roll_rate_rad_s': _std(crr[win]),
        'std_boom_roll_rad': _std(br[win]),
        'std_boom_roll_rate_rad_s': _std(brr[win]),
        'std_boom_angle_to_ground_rad': _std((cr + br)[win]),
        'std_boom_rate_to_ground_rad_s': _std((crr + brr)[win]),
        'max_abs_boom_angle_to_ground_rad': float(np.nanmax(np.abs((cr + br)[win])))
        if np.any(np.isfinite((cr + br)[win])) else float('nan'),
    }
    hw = (s.heights_t >= t0 - 1e-9) & (s.heights_t <= t1 + 1e-9)
    errors = []
    for name in METRIC_HEIGHTS:
        key = name.lower()
        if name in s.height_names:
            h = s.heights[hw, s.height_names.index(name)]
            ok = np.isfinite(h)
            out[f'std_{key}_height_m'] = _std(h)
            out[f'{key}_dropouts'] = float(np.count_nonzero(~ok))
            errors.append(h[ok] - s.target_height)
        else:
            out[f'std_{key}_height_m'] = float('nan')
            out[f'{key}_dropouts'] = float('nan')
    e = np.concatenate(errors) if errors else np.zeros(0)
    out['rms_height_error_m'] = float(np.sqrt(np.mean(e ** 2))) if e.size else float('nan')
    out['share_within_0_10_m'] = float(np.mean(np.abs(e) <= 0.10)) if e.size else float('nan')
    out['share_within_0_25_m'] = float(np.mean(np.abs(e) <= 0.25)) if e.size else float('nan')
    cw = (s.command_t >= t0 - 1e-9) & (s.command_t <= t1 + 1e-9)
    # Each command holds until the next: a node also publishes at once on a state change,
    # between or on its ticks, so shares are weighted by time, not by message count.
    held = hold_weights(s.command_t)[cw]
    if np.any(cw) and held.sum() > 0:
        raised = np.isin(s.mode[cw], RAISED_MODES)
        out['trigger_duty_cycle'] = float(np.sum(held * raised) / held.sum())
        out['mean_current_a'] = float(np.sum(held * s.current[cw]) / held.sum())
    else:
        out['trigger_duty_cycle'] = out['mean_current_a'] = float('nan')
    if s.truth_t is not None and s.truth_boom_angle_to_ground is not None:
        tw = (s.truth_t >= t0 - 1e-9) & (s.truth_t <= t1 + 1e-9)
        out['truth_std_boom_angle_to_ground_rad'] = _std(s.truth_boom_angle_to_ground[tw])
    return out


def settling_time(t: F, x: F, t_start: float, fraction: float = 0.1) -> float:
    """s after t_start until |x - final| stays within `fraction` of its peak deviation
    (final = the mean of the last second); NaN if it never does."""
    sel = t >= t_start
    tt, xx = t[sel], x[sel]
    if tt.size < 3:
        return float('nan')
    final = np.mean(xx[tt >= tt[-1] - 1.0])
    dev = np.abs(xx - final)
    bound = fraction * np.max(dev)
    outside = np.nonzero(dev > bound)[0]
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    return float(tt[min(last + 1, tt.size - 1)] - t_start) if last + 1 < tt.size else float('nan')


# --- the one table of metric names, units and display formats ------------------------------
# Every tool that shows a metric (bench, sim_batch, the report and the experiments) takes its
# name, unit, factor and digits from here. Keys are SI (m, rad, rad/s, A, fractions); a few
# (peak_events, trigger_events, height_dropouts, interrupted) are added by the report or the
# bench on top of study_metrics.

_DEG = 180.0 / np.pi


@dataclass(frozen=True)
class MetricSpec:
    """How one metric is shown: `name` in terminal tables (with `[unit]`), `label` in documents,
    the SI value times `factor` in `unit` with `digits` decimals."""

    key: str
    name: str
    label: str
    unit: str
    factor: float
    digits: int


METRICS: tuple[MetricSpec, ...] = (
    MetricSpec('std_r2_height_m', 'std_r2_height', 'StDev R2 height', 'mm', 1e3, 1),
    MetricSpec('std_l2_height_m', 'std_l2_height', 'StDev L2 height', 'mm', 1e3, 1),
    MetricSpec('std_boom_roll_rad', 'std_boom_roll', 'StDev boom roll', 'deg', _DEG, 3),
    MetricSpec('std_boom_roll_rate_rad_s', 'std_boom_roll_rate', 'StDev boom roll rate', 'deg/s',
               _DEG, 3),
    MetricSpec('std_chassis_roll_rad', 'std_chassis_roll', 'StDev chassis roll', 'deg', _DEG, 3),
    MetricSpec('std_chassis_roll_rate_rad_s', 'std_chassis_roll_rate', 'StDev chassis roll rate',
               'deg/s', _DEG, 3),
    MetricSpec('std_boom_angle_to_ground_rad', 'std_boom_angle_to_ground',
               'StDev boom angle to ground', 'deg', _DEG, 3),
    MetricSpec('max_abs_boom_angle_to_ground_rad', 'max_abs_boom_angle_to_ground',
               'Max abs boom angle to ground', 'deg', _DEG, 3),
    MetricSpec('rms_height_error_m', 'rms_height_error', 'RMS height error (L2, R2)', 'mm', 1e3, 1),
    MetricSpec('share_within_0_10_m', 'share_within_0_10', 'Time within +-10 cm', '%', 100.0, 1),
    MetricSpec('share_within_0_25_m', 'share_within_0_25', 'Time within +-25 cm', '%', 100.0, 1),
    MetricSpec('trigger_duty_cycle', 'trigger_duty_cycle', 'Trigger duty cycle', '%', 100.0, 1),
    MetricSpec('mean_current_a', 'mean_current', 'Mean damper current', 'A', 1.0, 3),
    MetricSpec('peak_events', 'peak_events', 'Boom peaks > 0.25 deg', 'count', 1.0, 0),
    MetricSpec('trigger_events', 'trigger_events', 'Trigger events', 'count', 1.0, 0),
    MetricSpec('r2_dropouts', 'r2_dropouts', 'R2 dropouts (excluded)', 'samples', 1.0, 0),
    MetricSpec('l2_dropouts', 'l2_dropouts', 'L2 dropouts (excluded)', 'samples', 1.0, 0),
    MetricSpec('height_dropouts', 'height_dropouts', 'All ultrasonic dropouts', 'samples', 1.0, 0),
    MetricSpec('std_boom_rate_to_ground_rad_s', 'std_boom_rate_to_ground',
               'StDev boom rate to ground', 'deg/s', _DEG, 3),
    MetricSpec('truth_std_boom_angle_to_ground_rad', 'truth_std_boom_angle_to_ground',
               'StDev boom angle to ground (model truth)', 'deg', _DEG, 3),
    MetricSpec('interrupted', 'interrupted', 'Interrupted by a signal (1: yes)', '', 1.0, 0),
)
METRIC_SPECS: dict[str, MetricSpec] = {m.key: m for m in METRICS}


def metric_spec(key: str) -> MetricSpec:
    """The spec of `key`; a key outside the table is shown as it is, 3 decimals, no unit."""
    return METRIC_SPECS.get(key) or MetricSpec(key, key, key, '', 1.0, 3)


def format_metric(key: str, value: float | None, digits: int | None = None) -> str:
    """`value` (SI, as in the metrics dict) in the display unit of `key`, without the unit;
    'n/a' for NaN, +-inf or no number."""
    if value is None or isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
        return 'n/a'
    if not np.isfinite(value):
        return 'n/a'
    spec = metric_spec(key)
    return f'{value * spec.factor:.{spec.digits if digits is None else digits}f}'
