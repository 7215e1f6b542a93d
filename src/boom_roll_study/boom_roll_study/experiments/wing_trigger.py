"""Experiment 1, wing trigger: triggered rate 0..175 kN*s/m during the wing raise -> StDev R2."""
from __future__ import annotations

import math

from boom_roll_sim.batch import Case, RunResult
from boom_roll_study.experiments import verdicts
from boom_roll_study.experiments.common import (
    Context,
    ci_text,
    dropout_note,
    mean_of,
    mm,
    pct,
    r2_key,
    r2_source,
    text,
    wing_rate,
)
from boom_roll_study.report import plots
from boom_roll_study.report.render import Document
from boom_roll_study.report.tables import fmt

ID = '1'
NAME = 'wing-trigger'
TITLE = 'Experiment 1: wing trigger rate'


def run(ctx: Context, doc: Document) -> None:
    rates = (0.0, 25.0, 88.0) if ctx.quick else (0.0, 5.0, 8.0, 12.0, 16.0, 25.0, 44.0, 88.0, 175.0)
    groups: dict[str, list[RunResult]] = {}
    applied: dict[str, float] = {}
    for r in rates:
        p, a = wing_rate(r)
        name = f'{r:g}'
        applied[name] = a
        groups[name] = ctx.run([Case('wing_raise', p, seed=s, machine=ctx.machine) for s in ctx.seeds()])
    key = r2_key('wing_raise')
    base = mean_of(groups[f'{rates[0]:g}'], key)
    ci = ci_text(groups, key)
    rows = [[n, f'{applied[n]:g}', ci[n], pct(mean_of(g, key), base),
             fmt('trigger_duty_cycle', mean_of(g, 'trigger_duty_cycle'))]
            for n, g in groups.items()]
    doc.para('Wing trigger alone (hold 0.5 s, ramp 0.5 s, default 0 A = 5 kN*s/m) during the '
             f'stationary wing raise (`wing_raise`, 6 s), machine {ctx.machine_text["GPS"]} (the '
             f'chassis sensor plays no part in a wing trigger), {ctx.replicates} sensor-noise seeds '
             f'per rate. R2: {r2_source("wing_raise")}.'
             + dropout_note([r for g in groups.values() for r in g]) + ' ' + text('exp1.mr_table'))
    doc.table(['requested rate [kN*s/m]', 'applied [kN*s/m]', 'StDev R2 [mm] mean +- sigma '
               '[95 % CI] letters', 'vs first', 'duty [%]'], rows)
    names = list(groups)
    top = mean_of(groups[names[-1]], key)
    at88 = mean_of(groups['88'], key) if '88' in groups else math.nan
    cut_top = (base - top) / base * 100
    cut88 = (base - at88) / base * 100
    share88 = cut88 / cut_top * 100 if cut_top > 0 else math.nan
    doc.table(['', 'study (simulation)', 'this project'], [
        ['StDev R2 cut, first -> highest rate', '> 50 % (0 -> 175 kN*s/m)',
         f'{cut_top:.0f} % (5 -> {applied[names[-1]]:g} kN*s/m)'],
        ['share of that cut reached by 88 kN*s/m', 'most', f'{share88:.0f} %'],
        ['StDev R2 at 0 A', '108 mm (model), 115 mm (machine, mean of 15)', mm(base)]])
    verdict = verdicts.wing_trigger(cut_top, share88)
    doc.para(verdict + f' At 0 A the model gives {mm(base)} mm against the machine\'s 115 mm '
             '(the calibration target, docs/model.md).')
    path, rel = ctx.png('exp1_wing_trigger.png')
    plots.lines(path, [applied[n] for n in names], {'StDev R2': [mean_of(groups[n], key) * 1e3
                                                                 for n in names]},
                'applied wing triggered rate [kN*s/m]', 'StDev R2 [mm]', 'Wing trigger: wing raise')
    doc.image(rel, 'StDev R2 vs wing triggered rate')
    ctx.graph_case('1', Case('wing_raise', wing_rate(88.0)[0], seed=0, machine=ctx.machine))
