"""The study's outputs: markdown report, points CSV, Pareto PNG, preset comments."""
from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

from boom_roll_study.tuning.cache import model_version
from boom_roll_study.tuning.design import DIM_NAMES, RATE_DIM, USED_DIMS
from boom_roll_study.tuning.errors import TuningError
from boom_roll_study.tuning.pareto import plot_front
from boom_roll_study.tuning.study import BASELINE_NAME, StudyResult
from boom_roll_study.tuning.suites import ItemScore, Scores, aggregate

REPORT_FILE = 'tuning_report.md'
PLOT_FILE = 'pareto.png'
POINTS_FILE = 'points.csv'


def _height(s: ItemScore, base: bool = False) -> str:
    v = s.height_base if base else s.height
    if s.item.height_metric.endswith('_rad'):
        return f'{math.degrees(v):.3f} deg'
    return f'{v * 1e3:.1f} mm'


def _height_ratio(s: ItemScore) -> float:
    return s.height_ratio


def setting_cells(values: Mapping[str, float], style: str) -> list[str]:
    """Table cells of a setting in human units; '-' for a dim its style does not read."""
    cells = {RATE_DIM: f'{values[RATE_DIM]:.1f}', 'hold_time': f'{values["hold_time"]:.3f}',
             'ramp_time': f'{values["ramp_time"]:.3f}',
             'chassis_rate_deadband': f'{math.degrees(values["chassis_rate_deadband"]):.2f}',
             'severity_gate': f'{math.degrees(values["severity_gate"]):.2f}'}
    return [style] + [cells[n] if n in USED_DIMS[style] else '-' for n in DIM_NAMES]


SETTING_HEAD = ['style', 'rate kN*s/m', 'hold s', 'ramp s', 'dead band deg/s', 'gate deg/s']


def _table(head: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    out = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    out += ['| ' + ' | '.join(r) + ' |' for r in rows]
    return out


def _values(r: StudyResult, i: int) -> dict[str, float]:
    return dict(zip(DIM_NAMES, r.points[i].setting.values))


def comparison_table(named: Mapping[str, Scores]) -> list[str]:
    """Per-item height metric and chassis roll change, one column per named setting, with the
    constant-damping value first and the two means last."""
    names = [n for n in named if n != BASELINE_NAME]
    first = named[names[0]]
    head = ['item', 'constant 0 A'] + names
    rows = []
    for k, base in enumerate(first.items):
        row = [base.item.label, _height(base, base=True) +
               f' / {math.degrees(base.chassis_base):.3f} deg']
        for n in names:
            s = named[n].items[k]
            row.append(f'{_height(s)} ({s.height_ratio:.2f}x) / {s.chassis_increase * 100:+.1f} %')
        rows.append(row)
    families = list(dict.fromkeys(i.item.family for i in first.items))
    for fam in families:
        idx = [k for k, i in enumerate(first.items) if i.item.family == fam]
        rows.append([f'*{fam}: height ratio ({len(idx)} items, geometric mean)*', '1.00'] +
                    [f'*{aggregate([named[n].items[k] for k in idx], _height_ratio):.3f}*'
                     for n in names])
    rows.append(['**height ratio (family-weighted geometric mean)**', '1.00'] +
                [f'**{named[n].height_ratio:.3f}**' for n in names])
    rows.append(['**chassis roll increase (same, no wing raise)**', '0 %'] +
                [f'**{named[n].chassis_increase * 100:+.2f} %**' for n in names])
    return _table(head, rows)


def preset_comments(r: StudyResult, command: str) -> tuple[list[str], list[str]]:
    """Header and footer comment lines of the tuned preset: provenance and achieved scores."""
    b = r.best
    lim = r.config.max_chassis_increase * 100
    header = [
        f'Tuned by `{command}`',
        f'(model version {model_version()}, suite {r.suite.name}, machine {r.suite.machine}, '
        f'seed {r.config.seed}). Regenerate with the same command; see docs/tuning.md.',
        f'{b.setting.label()}.',
        f'Tuning suite: StDev R2 {b.scores.height_ratio:.3f} x constant 0 A (family-weighted '
        f'geometric mean of per-scenario ratios), chassis roll '
        f'{b.scores.chassis_increase * 100:+.2f} % (limit {lim:g} %).',
    ]
    footer = ['Scores on the tuning suite (height metric, ratio to constant 0 A; chassis roll '
              'StDev change):']
    for s in b.scores.items:
        footer.append(f'  {s.item.label:<28} {_height(s):>11} ({s.height_ratio:.2f}x of '
                      f'{_height(s, base=True)}), chassis {s.chassis_increase * 100:+.1f} %')
    footer.append('Held-out check (height ratio / chassis roll change): ' + '; '.join(
        f'{n.split(" (")[0]} {s.height_ratio:.3f} / {s.chassis_increase * 100:+.2f} %'
        for n, s in r.heldout.items() if n != BASELINE_NAME) + '.')
    return header, footer


def write_outputs(r: StudyResult, out: str | Path, command: str,
                  wall_s: float) -> dict[str, Path]:
    """Write the report, the points CSV and the Pareto PNG into `out`; returns their paths."""
    d = Path(out)
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise TuningError(f'{d}: cannot create the output directory: {e.strerror}') from None
    pts = [[p.scores.height_ratio, p.scores.chassis_increase] for p in r.points]
    refs = {n: (s.height_ratio, s.chassis_increase) for n, s in r.references.items()}
    b = r.best
    lim = r.config.max_chassis_increase
    plot_front(d / PLOT_FILE, pts, r.front, [p.origin for p in r.points], refs,
               (b.scores.height_ratio, b.scores.chassis_increase), lim,
               f'{r.suite.name} suite, {r.config.samples} samples, seed {r.config.seed}')
    with (d / POINTS_FILE).open('w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['index', 'origin'] + SETTING_HEAD + ['triggered_current_A', 'height_ratio',
                                                         'chassis_increase', 'objective',
                                                         'on_front'])
        front = set(r.front)
        for i, p in enumerate(r.points):
            w.writerow([i, p.origin] + setting_cells(_values(r, i), p.setting.style) +
                       [p.params.triggered_current, f'{p.scores.height_ratio:.5f}',
                        f'{p.scores.chassis_increase:.5f}', f'{p.scores.scalarised(lim):.5f}',
                        int(i in front)])
    lines = [f'# Tuning report: {r.suite.name} suite', '',
             f'Command: `{command}`  ', f'Model version {model_version()}, machine '
             f'{r.suite.machine}, seed {r.config.seed}, {r.config.samples} Latin hypercube '
             f'samples, styles {", ".join(r.config.styles)}, chassis limit {lim * 100:g} %.  ',
             f'Cases simulated this run: {r.evaluated}, taken from the cache: {r.reused}; '
             f'wall time {wall_s:.0f} s.', '',
             'Objectives (family-weighted geometric means over the tuning items of per-item '
             'ratios to constant 0 A; families: all sinusoids, ramp, wing raise, each terrain '
             'class): height = StDev R2 (ramp: StDev boom angle to ground); chassis = StDev '
             'chassis roll (increase in %; wing raise left out).', '',
             '## Chosen setting', '', f'{b.setting.label()} ({b.origin}); triggered_current '
             f'{b.params.triggered_current:.3f} A. Height ratio {b.scores.height_ratio:.3f}, '
             f'chassis {b.scores.chassis_increase * 100:+.2f} %.', '',
             '## Tuning suite: chosen vs the study\'s settings', '']
    lines += comparison_table(dict(r.references, tuned=b.scores))
    lines += ['', '## Held-out check (scenarios and seeds not used while tuning)', '']
    lines += comparison_table(r.heldout)
    lines += ['', f'## Pareto front ({len(r.front)} of {len(r.points)} settings)', '',
              f'![Pareto front]({PLOT_FILE})', '']
    lines += _table(['#'] + SETTING_HEAD + ['height ratio', 'chassis %', 'origin'],
                    [[str(i)] + setting_cells(_values(r, i), r.points[i].setting.style) +
                     [f'{r.points[i].scores.height_ratio:.3f}',
                      f'{r.points[i].scores.chassis_increase * 100:+.2f}', r.points[i].origin]
                     for i in r.front])
    lines += ['', f'## Local optimiser (Nelder-Mead, style {r.optimiser_style} fixed)', '']
    lines += _table(['start', 'objective at start', 'best objective', 'evaluations', 'message'],
                    [[str(k), f'{s.history[0][1]:.4f}' if s.history else '-', f'{s.fun:.4f}',
                      str(s.nfev or len(s.history)), s.message] for k, s in enumerate(r.starts)])
    lines += ['', 'Objective = height ratio + 10 x (chassis increase - limit, if above).', '']
    (d / REPORT_FILE).write_text('\n'.join(lines))
    return {'report': d / REPORT_FILE, 'plot': d / PLOT_FILE, 'points': d / POINTS_FILE}
