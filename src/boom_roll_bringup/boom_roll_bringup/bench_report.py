"""Human-facing tables of bench runs: SI in, the units of boom_roll_sim.metrics out."""
from __future__ import annotations

import math
import sys
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, TextIO

from boom_roll_sim.metrics import format_metric, metric_spec


def display(key: str) -> str:
    """A metric's row label: 'std_r2_height_m' -> 'std_r2_height [mm]' (boom_roll_sim.metrics)."""
    spec = metric_spec(key)
    return f'{spec.name} [{spec.unit}]' if spec.unit else spec.name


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
        values = [float(metrics.get(key, math.nan)) for _, metrics in columns]
        row = [display(key)] + [format_metric(key, v) for v in values]
        base = values[0]
        row += [f'{(v - base) / base * 100:+.0f}%' if base and math.isfinite(base)
                and math.isfinite(v) else '' for v in values[1:]]
        rows.append(row)
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = ['  '.join(cell.rjust(w) if i else cell.ljust(w)
                       for i, (cell, w) in enumerate(zip(row, widths, strict=True))) for row in rows]
    lines.insert(1, '  '.join('-' * w for w in widths))
    return '\n'.join(lines)


def print_runs(runs: Sequence[Any], out: TextIO | None = None) -> None:
    """Print bench runs (bench.BenchResult): where and how fast each ran, its fail-safe share and
    reasons, how much of it the bag holds; then the metrics side by side."""
    if not runs:
        return
    out = sys.stdout if out is None else out
    for run in runs:
        speed = run.sim_seconds / run.wall_seconds if run.wall_seconds > 0 else math.nan
        where = '' if run.domain is None else (
            f', ROS domain {run.domain} ' + ('(reserved)' if run.domain_reserved else '(ROS_DOMAIN_ID)'))
        print(f'bench: style {run.style} on {run.scenario}: {run.sim_seconds:.1f} s sim in '
              f'{run.wall_seconds:.1f} s wall ({speed:.1f}x real time){where}', file=out)
        if run.failsafe is not None:
            print(f'  {run.failsafe.summary()}', file=out)
        if run.bag is not None:
            print(f'  {run.recording_summary()}', file=out)
    print(file=out)
    print(metrics_table([(f'style {r.style}', r.metrics) for r in runs]), file=out)
