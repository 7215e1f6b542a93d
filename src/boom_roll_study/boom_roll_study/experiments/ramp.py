"""Experiment 5, ramp: constant vs style 5 (field) over the ramp, overshoot events."""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from boom_roll_sim.batch import Case, RunResult
from boom_roll_study.experiments import verdicts
from boom_roll_study.experiments.common import (
    CONSTANT,
    DEG,
    EXACT_R2,
    STYLE5_FIELD,
    Context,
    change,
    mm,
    pct,
    text,
)
from boom_roll_study.report import plots
from boom_roll_study.report.events import peak_events
from boom_roll_study.report.render import Document
from boom_roll_study.report.tables import fmt

ID = '5'
NAME = 'ramp'
TITLE = 'Experiment 5: ramp overshoot events'


def _ramp_events_table(doc: Document, res: dict[str, RunResult]) -> None:
    ev = {n: peak_events(r.series, r.window) for n, r in res.items()}
    names = list(res)
    n_ev = max(len(v) for v in ev.values())

    def cell(e: Any) -> str:
        return (f'{e.boom_angle_to_ground * DEG:+.2f} at {e.t:.1f} s (chassis '
                f'{e.chassis_roll * DEG:+.2f})' if e else '-')

    rows = []
    for i in range(n_ev):
        c = ev[names[0]][i] if i < len(ev[names[0]]) else None
        s = ev[names[1]][i] if i < len(ev[names[1]]) else None
        peak = abs(c.boom_angle_to_ground) if c else math.nan
        ch = f'{(abs(s.boom_angle_to_ground) - peak) / peak * 100:+.0f} %' if c and s else 'n/a'
        rows.append([str(i + 1), cell(c), cell(s), ch])
    doc.table(['event', names[0], names[1], 'change of abs peak'], rows)


def _last_excursion(r: RunResult, threshold_deg: float = 0.25) -> float:
    """Time (s) of the last filtered boom angle to ground beyond the threshold."""
    ev = peak_events(r.series, r.window, threshold=math.radians(threshold_deg))
    return ev[-1].t if ev else math.nan


def _later_peaks_change(const: RunResult, style5: RunResult) -> float:
    """Mean relative change of the abs peak of the events after the constant run's largest,
    paired in time order (NaN when there are none)."""
    a = peak_events(const.series, const.window)
    b = peak_events(style5.series, style5.window)
    if not a:
        return math.nan
    top = max(range(len(a)), key=lambda i: abs(a[i].boom_angle_to_ground))
    ch = [(abs(b[i].boom_angle_to_ground) - abs(a[i].boom_angle_to_ground))
          / abs(a[i].boom_angle_to_ground) for i in range(top + 1, min(len(a), len(b)))]
    return float(np.mean(ch)) if ch else math.nan


def run(ctx: Context, doc: Document) -> None:
    settings = {'constant': CONSTANT, 'style 5 (field)': STYLE5_FIELD}
    res = {(m, n): ctx.run([Case('ramp', p, seed=0, machine=mach)])[0]
           for m, mach in ctx.machines.items() for n, p in settings.items()}
    doc.para(text('exp5.intro').replace('on both machines', f'on {ctx.on_machines()}'))
    for m in ctx.machines:
        doc.heading(ctx.machine_text[m], 3)
        _ramp_events_table(doc, {n: res[(m, n)] for n in settings})
    mrows = [[ctx.machine_text[m], n,
              fmt('max_abs_boom_angle_to_ground_rad', r.metrics['max_abs_boom_angle_to_ground_rad']),
              fmt('std_boom_angle_to_ground_rad', r.metrics['std_boom_angle_to_ground_rad']),
              fmt('std_boom_angle_to_ground_rad',
                  r.metrics.get('truth_std_boom_angle_to_ground_rad', math.nan)),
              f'{np.nanmax(np.abs(r.series.chassis_roll)) * DEG:.2f}', mm(r.metrics[EXACT_R2]),
              f'{_last_excursion(r):.1f}', fmt('trigger_duty_cycle', r.metrics['trigger_duty_cycle'])]
             for (m, n), r in res.items()]
    doc.table(['machine', 'setting', 'max abs boom angle to ground [deg]',
               'StDev boom angle to ground [deg]', 'same, exact [deg]', 'max abs chassis roll [deg]',
               'exact StDev R2 [mm]', 'last excursion > 0.25 deg [s]', 'duty [%]'], mrows)
    c = {m: res[(m, 'constant')].metrics['std_boom_angle_to_ground_rad'] for m in ctx.machines}
    s5 = {m: res[(m, 'style 5 (field)')].metrics['std_boom_angle_to_ground_rad'] for m in ctx.machines}
    last = {m: (_last_excursion(res[(m, 'constant')]), _last_excursion(res[(m, 'style 5 (field)')]))
            for m in ctx.machines}
    std_change = {m: change(s5[m], c[m]) for m in ctx.machines}
    later = {m: _later_peaks_change(res[(m, 'constant')], res[(m, 'style 5 (field)')])
             for m in ctx.machines}
    doc.para(verdicts.ramp_reading(last, std_change, later)
             + ' Largest excursion: '
             + ', '.join(f'{m} {pct(res[(m, "style 5 (field)")].metrics[k], res[(m, "constant")].metrics[k])}'
                         for m in ctx.machines for k in ('max_abs_boom_angle_to_ground_rad',))
             + '. Study: about 8 deg chassis roll (here '
             f'{np.nanmax(np.abs(res[("GPS", "constant")].series.chassis_roll)) * DEG:.1f} deg) and '
             'about 6 s of boom oscillation after the ramp (here: the last excursion column). '
             + text('exp5.no_percentages'))
    for m in ctx.machines:
        path, rel = ctx.png(f'exp5_ramp_{m.lower()}.png')
        r = res[(m, 'style 5 (field)')]
        plots.run_timeseries(path, r.series, r.window, title=f'ramp, style 5 (field), {m}')
        doc.image(rel, f'ramp time series, style 5, {m}')
    path, rel = ctx.png('exp5_ramp_constant.png')
    r = res[('GPS', 'constant')]
    plots.run_timeseries(path, r.series, r.window, title='ramp, constant 0 A')
    doc.image(rel, 'ramp time series, constant')
    ctx.graph_case('5', Case('ramp', STYLE5_FIELD, seed=0, machine=ctx.role('IMU')))
