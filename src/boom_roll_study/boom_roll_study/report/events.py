"""Events in a run: boom overshoot peaks (extremes of the filtered boom angle to ground) and
trigger events (rising edges of a raised damping mode). Pure numpy, on the study's filters."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from boom_roll_sim.metrics import LOG_PERIOD, RAISED_MODES, RunSeries, filtered_angle_rate

DEFAULT_PEAK_THRESHOLD_RAD = math.radians(0.25)  # the model doc's "boom oscillating" bound


@dataclass(frozen=True)
class PeakEvent:
    """One excursion of the boom angle to ground beyond the threshold: its extreme."""

    t: float  # s
    boom_angle_to_ground: float  # rad, filtered (MA5 of chassis roll + boom roll)
    chassis_roll: float  # rad, filtered, at the same instant


def filtered_angles(s: RunSeries, window: tuple[float, float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, chassis roll, boom angle to ground) on the 10 Hz grid inside `window`, with the
    study's filters (the same streams study_metrics uses)."""
    t0, t1 = window
    end = max([t1] + [float(a[-1]) for a in (s.chassis_t, s.boom_t) if a.size])
    grid = np.arange(round(t0 / LOG_PERIOD) - 3, round(end / LOG_PERIOD) + 4) * LOG_PERIOD
    grid = grid[grid >= min(0.0, t0)]
    cr, _ = filtered_angle_rate(s.chassis_t, s.chassis_roll, grid)
    br, _ = filtered_angle_rate(s.boom_t, s.boom_roll, grid)
    win = (grid >= t0 - 1e-9) & (grid <= t1 + 1e-9)
    return grid[win], cr[win], (cr + br)[win]


def peak_events(s: RunSeries, window: tuple[float, float],
                threshold: float = DEFAULT_PEAK_THRESHOLD_RAD) -> list[PeakEvent]:
    """One event per excursion of |boom angle to ground| above `threshold` (rad) with one sign;
    the event is the excursion's extreme. In time order."""
    t, cr, a = filtered_angles(s, window)
    events: list[PeakEvent] = []
    sign = np.where(np.isfinite(a) & (np.abs(a) > threshold), np.sign(a), 0.0)
    i, n = 0, a.size
    while i < n:
        if sign[i] == 0:
            i += 1
            continue
        j = i
        while j + 1 < n and sign[j + 1] == sign[i]:
            j += 1
        k = i + int(np.argmax(np.abs(a[i:j + 1])))
        events.append(PeakEvent(float(t[k]), float(a[k]), float(cr[k])))
        i = j + 1
    return events


def trigger_events(s: RunSeries, window: tuple[float, float]) -> np.ndarray:
    """Times (s) the damping rate was raised (mode default/fail-safe -> triggered, hold or
    ramp) inside `window`."""
    if s.command_t.size == 0:
        return np.zeros(0)
    raised = np.isin(s.mode, RAISED_MODES)
    edges = np.nonzero(raised[1:] & ~raised[:-1])[0] + 1
    if raised[0]:
        edges = np.concatenate([[0], edges])
    t = s.command_t[edges]
    return t[(t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)]


def height_dropouts(s: RunSeries, window: tuple[float, float]) -> dict[str, int]:
    """Out-of-range (NaN) samples per ultrasonic sensor inside `window`."""
    w = (s.heights_t >= window[0] - 1e-9) & (s.heights_t <= window[1] + 1e-9)
    h = s.heights[w]
    return {name: int(np.count_nonzero(~np.isfinite(h[:, j])))
            for j, name in enumerate(s.height_names)}
