"""Experiment 3, timing: style 5 (hold, ramp) over amplitudes x periods, GPS and IMU."""
from __future__ import annotations

import numpy as np

from boom_roll_sim.batch import Case
from boom_roll_study.experiments import verdicts
from boom_roll_study.experiments.common import (
    CONSTANT,
    Context,
    change,
    chassis_style,
    mm,
    pct,
    r2_key,
    r2_source,
    text,
)
from boom_roll_study.report import plots
from boom_roll_study.report.render import Document
from boom_roll_study.report.tables import fmt

ID = '3'
NAME = 'timing'
TITLE = 'Experiment 3: style 5 timing'


def run(ctx: Context, doc: Document) -> None:
    amps, periods = ((3.5,), (4.0,)) if ctx.quick else ((1.0, 2.0, 3.5), (2.0, 3.0, 4.0, 5.0))
    dur = 10.0 if ctx.quick else None
    settings = {'constant': CONSTANT, 'hold 0.5 ramp 0.5': chassis_style('5', 0.5, 0.5),
                'hold 0.5 ramp 0.1': chassis_style('5', 0.5, 0.1),
                'hold 0.1 ramp 0.1': chassis_style('5', 0.1, 0.1)}
    scen = [f'sine_{a:g}deg_{p:g}s' for a in amps for p in periods]
    key = r2_key(scen[0])
    cases = {(m, s, n): Case(s, prm, seed=0, duration=dur, machine=mach)
             for m, mach in ctx.machines.items() for s in scen for n, prm in settings.items()}
    res = dict(zip(cases, ctx.run(list(cases.values())), strict=True))
    doc.para(f'Style 5, 123 kN*s/m triggered over 0 A, three (hold, ramp) timings against '
             f'constant 0 A, over amplitude x period ({dur or 30:g} s runs, seed 0), on '
             f'{ctx.on_machines()}. Cells: StDev R2 [mm], {r2_source(scen[0])} (change vs constant, trigger '
             'duty). ' + text('exp3.study'))
    for m in ctx.machines:
        rows = []
        for s in scen:
            base = res[(m, s, 'constant')].metrics[key]
            rows.append([s] + [mm(res[(m, s, n)].metrics[key]) + (
                '' if n == 'constant' else
                f' ({pct(res[(m, s, n)].metrics[key], base)}, '
                f'{fmt("trigger_duty_cycle", res[(m, s, n)].metrics["trigger_duty_cycle"])} %)')
                for n in settings])
        doc.heading(ctx.machine_text[m], 3)
        doc.table(['scenario'] + list(settings), rows)
        cuts = {n: float(np.mean([change(res[(m, s, n)].metrics[key],
                                         res[(m, s, 'constant')].metrics[key]) * 100 for s in scen]))
                for n in settings if n != 'constant'}
        better = {n: sum(res[(m, s, n)].metrics[key] < res[(m, s, 'constant')].metrics[key]
                         for s in scen) for n in cuts}
        duty_m = [res[(m, s, n)].metrics['trigger_duty_cycle'] for s in scen for n in cuts]
        doc.para('Mean change vs constant over the grid: '
                 + ', '.join(f'{n} {v:+.0f} % (lower in {better[n]} of {len(scen)})'
                             for n, v in cuts.items()) + '. '
                 + verdicts.timings(m, cuts, (min(duty_m), max(duty_m))))
        path, rel = ctx.png(f'exp3_timing_{m.lower()}.png')
        plots.lines(path, list(range(len(scen))),
                    {n: [res[(m, s, n)].metrics[key] * 1e3 for s in scen] for n in settings},
                    'case: ' + ', '.join(f'{i}={s[5:]}' for i, s in enumerate(scen))[:120],
                    'exact StDev R2 [mm]', f'Style 5 timing, {ctx.machine_text[m]}')
        doc.image(rel, f'StDev R2 per timing and sinusoid, {m}')
    fast = 'hold 0.5 ramp 0.1'
    doc.para('Reading: ' + ' '.join(
        verdicts.raised_lowered(m, [x[5:] for x in scen if res[(m, x, fast)].metrics[key]
                                    > res[(m, x, 'constant')].metrics[key]],
                                [x[5:] for x in scen if res[(m, x, fast)].metrics[key]
                                 <= res[(m, x, 'constant')].metrics[key]],
                                f'style 5 with {fast}')
        for m in ctx.machines) + ' ' + text('exp3.gps_vs_imu'))
    ctx.graph_case('3', Case(scen[-1], chassis_style('5', 0.5, 0.1), seed=0, duration=dur,
                             machine=ctx.role('GPS')))
