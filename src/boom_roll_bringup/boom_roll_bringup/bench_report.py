"""Human-facing tables of run metrics: SI in, millimetres and degrees out."""
from __future__ import annotations

import math
import sys
from typing import Any, Iterable, Mapping, Sequence, TextIO

# Metric key suffix -> (display suffix, factor). Longest suffix first.
_UNITS = (
    ('_rad_s', 'deg/s', 180.0 / math.pi),
    ('_rad', 'deg', 180.0 / math.pi),
    ('_m', 'mm', 1000.0),
    ('_s', 's', 1.0),
    ('_share', '%', 100.0),
    ('_pct', '%', 1.0),
)


def display(key: str) -> tuple[str, str, float]:
    """(label, unit, factor) to show an SI metric: 'std_r2_height_m' -> ('std_r2_height', 'mm', 1e3)."""
    if key.startswith('share_') or key.endswith('duty_cycle'):
        return key.removesuffix('_m'), '%', 100.0
    for suffix, unit, factor in _UNITS:
        if key.endswith(suffix):
            return key[: -len(suffix)], unit, factor
    return key, '', 1.0


def _fmt(value: float) -> str:
    if math.isnan(value):
        return 'n/a'
    if abs(value) >= 100 or float(value).is_integer():
        return f'{value:.1f}' if abs(value) >= 100 else f'{value:.0f}'
    return f'{value:.3g}'


def metrics_table(columns: Sequence[tuple[str, Mapping[str, Any]]],
                  keys: Iterable[str] | None = None) -> str:
    """A text table: one row per metric, one column per run, then % change vs the first run."""
    if not columns:
        return '(no runs)'
    if keys is None:
        keys = [k for k, v in columns[0][1].items()
                if isinstance(v, (int, float)) and not isinstance(v, bool)]
    base_name = columns[0][0]
    header = ['metric'] + [name for name, _ in columns]
    header += [f'{name} vs {base_name}' for name, _ in columns[1:]]
    rows = [header]
    for key in keys:
        label, unit, factor = display(key)
        values = [float(metrics.get(key, math.nan)) for _, metrics in columns]
        row = [f'{label} [{unit}]' if unit else label]
        row += [_fmt(v * factor) for v in values]
        base = values[0]
        row += [f'{(v - base) / base * 100:+.0f}%' if base and math.isfinite(base)
                and math.isfinite(v) else '' for v in values[1:]]
        rows.append(row)
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = ['  '.join(cell.rjust(w) if i else cell.ljust(w)
                       for i, (cell, w) in enumerate(zip(row, widths))) for row in rows]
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
    print(metrics_table([(f'style {r.style}', r.metrics) for r in runs]), file=out)
