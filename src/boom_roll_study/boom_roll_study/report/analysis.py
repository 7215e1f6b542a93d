"""Run metrics (the study's plus events and dropouts) and group tables over replicates."""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from boom_roll_sim.metrics import RunSeries, study_metrics
from boom_roll_study.report import events
from boom_roll_study.report.stats import GroupComparison, compare_groups
from boom_roll_study.report.tables import GROUP_METRICS, fmt, label

NAN = math.nan


def data_window(s: RunSeries) -> tuple[float, float]:
    """The span of the sensor streams (s)."""
    starts = [float(a[0]) for a in (s.chassis_t, s.boom_t, s.heights_t) if a.size]
    ends = [float(a[-1]) for a in (s.chassis_t, s.boom_t, s.heights_t) if a.size]
    return (max(0.0, min(starts)) if starts else 0.0, max(ends) if ends else 0.0)


def resolve_window(s: RunSeries, start: float | None, end: float | None) -> tuple[float, float]:
    """(start, end) s: the given bounds, else the data's span."""
    d0, d1 = data_window(s)
    t0 = d0 if start is None else float(start)
    t1 = d1 if end is None else float(end)
    return t0, t1


def run_metrics(s: RunSeries, window: tuple[float, float],
                peak_threshold: float = events.DEFAULT_PEAK_THRESHOLD_RAD) -> dict[str, float]:
    """study_metrics over `window` plus peak_events, trigger_events and height_dropouts (all
    sensors, out-of-range samples excluded from every height metric)."""
    m = study_metrics(s, window)
    m['peak_events'] = float(len(events.peak_events(s, window, peak_threshold)))
    m['trigger_events'] = float(events.trigger_events(s, window).size)
    m['height_dropouts'] = float(sum(events.height_dropouts(s, window).values()))
    return m


@dataclass(frozen=True)
class GroupTable:
    """Per metric: the comparison of the groups (summaries, ANOVA, Tukey letters)."""

    groups: tuple[str, ...]
    comparisons: dict[str, GroupComparison]


def group_table(groups: Mapping[str, Sequence[Mapping[str, float]]],
                keys: Sequence[str] = GROUP_METRICS, alpha: float = 0.05) -> GroupTable:
    """Compare the groups (name -> one metrics dict per replicate) on each metric in `keys`."""
    comps = {}
    for k in keys:
        values = {g: [float(m.get(k, NAN)) for m in runs] for g, runs in groups.items()}
        if all(all(math.isnan(v) for v in vs) for vs in values.values()):
            continue
        values = {g: vs for g, vs in values.items() if any(not math.isnan(v) for v in vs)}
        comps[k] = compare_groups(values, alpha=alpha)
    return GroupTable(tuple(groups), comps)


def group_rows(table: GroupTable) -> tuple[list[str], list[list[str]]]:
    """Header and rows: metric, per group 'mean +- sigma [CI] letters', ANOVA F and p."""
    header = ['metric'] + [f'{g}' for g in table.groups] + ['ANOVA F', 'p']
    rows = []
    for k, c in table.comparisons.items():
        by = {s.name: s for s in c.summaries}
        row = [label(k)]
        for g in table.groups:
            s = by.get(g)
            if s is None:
                row.append('n/a')
                continue
            ci = (f' [{fmt(k, s.ci_low)}, {fmt(k, s.ci_high)}]' if not math.isnan(s.ci_low)
                  else '')
            row.append(f'{fmt(k, s.mean)} +- {fmt(k, s.sigma)}{ci} {c.letters.get(g, "")}'.strip())
        row += ([f'{c.anova.f:.2f}', f'{c.anova.p:.3g}'] if c.anova else ['-', '-'])
        rows.append(row)
    return header, rows
