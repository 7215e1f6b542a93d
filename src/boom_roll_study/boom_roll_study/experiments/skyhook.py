"""Experiment 6, skyhook: skyhook vs style 5 vs constant across the scenarios of 1-5."""
from __future__ import annotations

from boom_roll_sim.batch import Case
from boom_roll_study.experiments import verdicts
from boom_roll_study.experiments.common import (
    CONSTANT,
    SKYHOOK,
    STYLE5_SIM,
    Context,
    change,
    dropout_note,
    mean_of,
    mm,
    pct,
    r2_key,
    text,
    uses_exact_r2,
)
from boom_roll_study.report.render import Document
from boom_roll_study.report.tables import fmt

ID = '6'
NAME = 'skyhook'
TITLE = 'Experiment 6: skyhook vs style 5 vs constant'


def run(ctx: Context, doc: Document) -> None:
    dur = 10.0 if ctx.quick else None
    scen: list[tuple[str, float | None, int]] = [('wing_raise', None, ctx.replicates),
                                                   ('sine_3.5deg_4s', dur, 1), ('ramp', None, 1)]
    if not ctx.quick:
        scen += [(f'sine_{a:g}deg_{p:g}s', None, 1) for a in (1.0, 2.0) for p in (2.0, 4.0)]
        scen += [('step_5deg', None, 1), ('release_5deg', None, 1),
                 ('terrain_medium', None, ctx.replicates)]
    settings = {'constant': CONSTANT, 'style 5': STYLE5_SIM, 'skyhook': SKYHOOK}
    cases = {(s, m, k, i): Case(s, p, seed=i, duration=d, machine=mach)
             for s, d, n in scen for m, mach in ctx.machines.items()
             for k, p in settings.items() for i in range(n)}
    out = dict(zip(cases, ctx.run(list(cases.values())), strict=True))
    rows = []
    for s, _, n in scen:
        key = r2_key(s)
        for m in ctx.machines:
            res = {k: [out[(s, m, k, i)] for i in range(n)] for k in settings}
            base_r2 = mean_of(res['constant'], key)
            base_ag = mean_of(res['constant'], 'std_boom_angle_to_ground_rad')
            row = [s, m, 'exact' if uses_exact_r2(s) else 'measured']
            for k in settings:
                r2 = mean_of(res[k], key)
                ag = mean_of(res[k], 'std_boom_angle_to_ground_rad')
                row.append(f'{mm(r2)} / {fmt("std_boom_angle_to_ground_rad", ag)}'
                           + ('' if k == 'constant' else f' ({pct(r2, base_r2)} / {pct(ag, base_ag)})'))
            row.append(fmt('trigger_duty_cycle', mean_of(res['style 5'], 'trigger_duty_cycle')))
            rows.append(row)
    doc.para(text('exp6.cells')
             + dropout_note(list(out.values())) + ' Style 5: 123 kN*s/m, hold 0.5 s, ramp 0.5 s. '
             'Skyhook: continuous clipped, gain 60 kN*s/m between 5 and 123 kN*s/m '
             f'(config/controller_skyhook.yaml). Replicated scenarios use {ctx.replicates} seeds '
             '(mean shown). ' + text('exp6.no_study'))
    doc.table(['scenario', 'machine', 'R2', *settings, 'style 5 duty [%]'], rows)
    duty = {m: [mean_of([out[(s, m, 'style 5', i)] for i in range(n)], 'trigger_duty_cycle') * 100
                for s, _, n in scen] for m in ctx.machines}
    means = {(s, m, k): mean_of([out[(s, m, k, i)] for i in range(n)], r2_key(s))
             for s, _, n in scen for m in ctx.machines for k in settings}
    lines = []
    for m in ctx.machines:
        lines.append(f'{m}: style 5 (hold 0.5 / ramp 0.5, no dead band) fires '
                     f'{min(duty[m]):.0f}-{max(duty[m]):.0f} % of the time over these scenarios.')
        for k in ('style 5', 'skyhook'):
            lines.append(verdicts.raised_lowered(
                m, [s for s, _, _ in scen if means[(s, m, k)] > means[(s, m, 'constant')]],
                [s for s, _, _ in scen if means[(s, m, k)] <= means[(s, m, 'constant')]], k))
    sine = 'sine_3.5deg_4s'
    if {'GPS', 'IMU'} <= set(ctx.machines):  # the sensor lag's effect needs both sensors
        lines.append(verdicts.skyhook_lag(
            change(means[(sine, 'GPS', 'skyhook')], means[(sine, 'GPS', 'constant')]),
            change(means[(sine, 'IMU', 'skyhook')], means[(sine, 'IMU', 'constant')])))
        lines.append(text('exp6.skyhook_lag'))
    doc.para(' '.join(lines))
    ctx.graph_case('6', Case('sine_3.5deg_4s', SKYHOOK, seed=0, duration=dur, machine=ctx.role('GPS')))
