"""Human-facing tables of run metrics: SI in, millimetres and degrees out."""
from __future__ import annotations

import math
from typing import Any, Iterable, Mapping, Sequence, TextIO

import sys

# Metric key suffix -> (display suffix, factor). Longest suffix first.
_UNITS = (
    ('_rad_s', 'deg/s', 180.0 / math.pi),
    ('_rad', 'deg', 180.0 / math.pi),
    ('_m', 'mm', 1000.0),
    ('_s', 's', 1.0),
    ('_share', '%', 100.0),
    ('_pct', '%', 1.0),
)


def display(key: str, value: float) -> tuple[str, str]:
    """('std_r2_height', '115.2 mm') style label and value for an SI metric."""
    if key.startswith('share_') or key.endswith('duty_cycle'):
        return key.removesuffix('_m'), _fmt(value * 100.0, '%')
    for suffix, unit, factor in _UNITS:
        if key.endswith(suffix):
            label = key[: -len(suffix)]
            return label, _fmt(value * factor, unit)
    return key, _fmt(value, '')


def _fmt(value: float, unit: str) -> str:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return str(value)
    if math.isnan(value):
        return 'n/a'
    text = f'{value:.0f}' if float(value).is_integer() and unit == '' else f'{value:.3g}'
    if abs(value) >= 100:
        text = f'{value:.1f}'
    return f'{text} {unit}'.strip()


def metrics_table(columns: Sequence[tuple[str, Mapping[str, Any]]],
                  keys: Iterable[str] | None = None, relative_to_first: bool = True) -> str:
    """A text table: one row per metric, one column per run, and % change vs the first run."""
    if not columns:
        return '(no runs)'
    all_keys = list(keys) if keys is not None else [
        k for k, v in columns[0][1].items() if isinstance(v, (int, float))
        and not isinstance(v, bool)]
    header = ['metric'] + [name for name, _ in columns]
    if relative_to_first and len(columns) > 1:
        header += [f'{name} vs {columns[0][0]}' for name, _ in columns[1:]]
    rows = [header]
    for key in all_keys:
        label = display(key, 0.0)[0]
        unit = display(key, 0.0)[1].split(' ')[-1] if ' ' in display(key, 0.0)[1] else ''
        row = [f'{label} [{unit}]' if unit else label]
        values = [metrics.get(key, math.nan) for _, metrics in columns]
        row += [display(key, float(v))[1].rsplit(' ', 1)[0] if unit else display(key, float(v))[1]
                for v in values]
        if relative_to_first and len(columns) > 1:
            base = float(values[0])
            for v in values[1:]:
                row.append(f'{(float(v) - base) / base * 100:+.0f}%'
                           if base and math.isfinite(base) and math.isfinite(float(v)) else '')
        rows.append(row)
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = ['  '.join(cell.rjust(w) if i else cell.ljust(w) for i, (cell, w) in
                       enumerate(zip(row, widths))) for row in rows]
    lines.insert(1, '  '.join('-' * w for w in widths))
    return '\n'.join(lines)


def print_runs(runs: Sequence[Any], out: TextIO = sys.stdout) -> None:
    """Print bench runs (objects with style, scenario, bag, metrics, sim/wall seconds)."""
    if not runs:
        return
    for run in runs:
        speed = run.sim_seconds / run.wall_seconds if run.wall_seconds > 0 else math.nan
        bag = f', bag {run.bag}' if run.bag else ''
        print(f'bench: style {run.style} on {run.scenario}: {run.sim_seconds:.1f} s sim in '
              f'{run.wall_seconds:.1f} s wall ({speed:.1f}x real time){bag}', file=out)
    print(file=out)
    print(metrics_table([(f'style {r.style}', r.metrics) for r in runs], keys=HEADLINE_KEYS
                        if all(k in runs[0].metrics for k in HEADLINE_KEYS) else None), file=out)


HEADLINE_KEYS = (
    'std_r2_height_m', 'std_l2_height_m', 'rms_r2_error_m', 'std_boom_roll_rad',
    'std_boom_roll_rate_rad_s', 'std_boom_angle_to_ground_rad', 'std_chassis_roll_rad',
    'std_chassis_roll_rate_rad_s', 'duty_cycle_share',
)
