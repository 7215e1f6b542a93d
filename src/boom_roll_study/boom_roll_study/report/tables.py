"""The report's metrics in human units (mm, deg, %), and plain-text / Markdown tables."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

DEG = 180.0 / math.pi


@dataclass(frozen=True)
class MetricSpec:
    """One reported metric: its key in the metrics dict (SI), label, display unit, factor."""

    key: str
    label: str
    unit: str
    factor: float
    digits: int = 1


METRICS: tuple[MetricSpec, ...] = (
    MetricSpec('std_r2_height_m', 'StDev R2 height', 'mm', 1e3, 1),
    MetricSpec('std_l2_height_m', 'StDev L2 height', 'mm', 1e3, 1),
    MetricSpec('std_boom_roll_rad', 'StDev boom roll', 'deg', DEG, 3),
    MetricSpec('std_boom_roll_rate_rad_s', 'StDev boom roll rate', 'deg/s', DEG, 3),
    MetricSpec('std_chassis_roll_rad', 'StDev chassis roll', 'deg', DEG, 3),
    MetricSpec('std_chassis_roll_rate_rad_s', 'StDev chassis roll rate', 'deg/s', DEG, 3),
    MetricSpec('std_boom_angle_to_ground_rad', 'StDev boom angle to ground', 'deg', DEG, 3),
    MetricSpec('max_abs_boom_angle_to_ground_rad', 'Max abs boom angle to ground', 'deg', DEG, 3),
    MetricSpec('rms_height_error_m', 'RMS height error (L2, R2)', 'mm', 1e3, 1),
    MetricSpec('share_within_0_10_m', 'Time within +-10 cm', '%', 100.0, 1),
    MetricSpec('share_within_0_25_m', 'Time within +-25 cm', '%', 100.0, 1),
    MetricSpec('trigger_duty_cycle', 'Trigger duty cycle', '%', 100.0, 1),
    MetricSpec('mean_current_a', 'Mean damper current', 'A', 1.0, 3),
    MetricSpec('peak_events', 'Boom peaks > 0.25 deg', 'count', 1.0, 0),
    MetricSpec('trigger_events', 'Trigger events', 'count', 1.0, 0),
    MetricSpec('r2_dropouts', 'R2 dropouts (excluded)', 'samples', 1.0, 0),
    MetricSpec('l2_dropouts', 'L2 dropouts (excluded)', 'samples', 1.0, 0),
    MetricSpec('height_dropouts', 'All ultrasonic dropouts', 'samples', 1.0, 0),
)
SPECS = {m.key: m for m in METRICS}
# The metrics compared between groups (the study's table columns and the height metrics).
GROUP_METRICS = ('std_r2_height_m', 'std_l2_height_m', 'std_boom_roll_rad',
                 'std_boom_roll_rate_rad_s', 'std_chassis_roll_rate_rad_s',
                 'std_boom_angle_to_ground_rad', 'rms_height_error_m', 'share_within_0_10_m',
                 'share_within_0_25_m', 'trigger_duty_cycle')


def fmt(key: str, value: float, digits: int | None = None) -> str:
    """`value` (SI, as in the metrics dict) in the display unit of `key`, without the unit."""
    spec = SPECS.get(key, MetricSpec(key, key, '', 1.0, 3))
    if value is None or not isinstance(value, (int, float)) or math.isnan(value):
        return 'n/a'
    d = spec.digits if digits is None else digits
    return f'{value * spec.factor:.{d}f}'


def label(key: str) -> str:
    spec = SPECS.get(key)
    return f'{spec.label} [{spec.unit}]' if spec else key


def text_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A fixed-width table; first column left-aligned, the rest right-aligned."""
    cells = [list(header)] + [list(r) for r in rows]
    widths = [max(len(str(r[i])) for r in cells) for i in range(len(header))]
    lines = ['  '.join(str(c).ljust(w) if i == 0 else str(c).rjust(w)
                       for i, (c, w) in enumerate(zip(r, widths))) for r in cells]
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
                keys: Sequence[str] = tuple(m.key for m in METRICS)) -> list[list[str]]:
    """One row per metric, one column per run, in display units."""
    return [[label(k)] + [fmt(k, m.get(k, math.nan)) for _, m in runs] for k in keys]
