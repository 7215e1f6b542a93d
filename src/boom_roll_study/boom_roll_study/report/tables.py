"""The report's metrics in human units (names, units and formats: boom_roll_sim.metrics), and
plain-text / Markdown / HTML tables."""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from boom_roll_sim.metrics import METRIC_SPECS as SPECS
from boom_roll_sim.metrics import MetricSpec, format_metric

# The report's rows, in this order; names, units and formats: boom_roll_sim.metrics.METRICS.
REPORT_KEYS = ('std_r2_height_m', 'std_l2_height_m', 'std_boom_roll_rad',
               'std_boom_roll_rate_rad_s', 'std_chassis_roll_rad', 'std_chassis_roll_rate_rad_s',
               'std_boom_angle_to_ground_rad', 'max_abs_boom_angle_to_ground_rad',
               'rms_height_error_m', 'share_within_0_10_m', 'share_within_0_25_m',
               'trigger_duty_cycle', 'mean_current_a', 'peak_events', 'trigger_events',
               'r2_dropouts', 'l2_dropouts', 'height_dropouts')
METRICS: tuple[MetricSpec, ...] = tuple(SPECS[k] for k in REPORT_KEYS)
# The metrics compared between groups (the study's table columns and the height metrics).
GROUP_METRICS = ('std_r2_height_m', 'std_l2_height_m', 'std_boom_roll_rad',
                 'std_boom_roll_rate_rad_s', 'std_chassis_roll_rate_rad_s',
                 'std_boom_angle_to_ground_rad', 'rms_height_error_m', 'share_within_0_10_m',
                 'share_within_0_25_m', 'trigger_duty_cycle')


def fmt(key: str, value: float, digits: int | None = None) -> str:
    """`value` (SI, as in the metrics dict) in the display unit of `key`, without the unit."""
    return format_metric(key, value, digits)


def label(key: str, peak_threshold_deg: float | None = None) -> str:
    """The row name of `key` with its unit; the peak count names the threshold it was counted
    with (`peak_threshold_deg`, default the metric's own 0.25 deg)."""
    spec = SPECS.get(key)
    if spec is None:
        return key
    text = spec.label
    if key == 'peak_events' and peak_threshold_deg is not None:
        text = f'Boom peaks > {peak_threshold_deg:g} deg'
    return f'{text} [{spec.unit}]' if spec.unit else text


def text_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A fixed-width table; first column left-aligned, the rest right-aligned."""
    cells = [list(header)] + [list(r) for r in rows]
    widths = [max(len(str(r[i])) for r in cells) for i in range(len(header))]
    lines = ['  '.join(str(c).ljust(w) if i == 0 else str(c).rjust(w)
                       for i, (c, w) in enumerate(zip(r, widths, strict=False))) for r in cells]
    lines.insert(1, '  '.join('-' * w for w in widths))
    return '\n'.join(lines)


def md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A GitHub Markdown table (first column left, numbers right)."""
    out = ['| ' + ' | '.join(header) + ' |',
           '| ' + ' | '.join(['---'] + ['---:'] * (len(header) - 1)) + ' |']
    out += ['| ' + ' | '.join(str(c) for c in r) + ' |' for r in rows]
    return '\n'.join(out)


def html_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    from html import escape

    head = ''.join(f'<th>{escape(str(h))}</th>' for h in header)
    body = ''.join('<tr>' + ''.join(f'<td>{escape(str(c))}</td>' for c in r) + '</tr>'
                   for r in rows)
    return f'<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def metric_rows(runs: Sequence[tuple[str, Mapping[str, float]]],
                keys: Sequence[str] = tuple(m.key for m in METRICS),
                peak_threshold_deg: float | None = None) -> list[list[str]]:
    """One row per metric, one column per run, in display units."""
    return [[label(k, peak_threshold_deg)] + [fmt(k, m.get(k, math.nan)) for _, m in runs]
            for k in keys]
