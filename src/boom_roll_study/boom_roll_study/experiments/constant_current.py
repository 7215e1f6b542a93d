"""Experiment 4, constant current: 0..2 A on the wing raise and on medium terrain (replicates)."""
from __future__ import annotations

import math

from boom_roll_controller.params import ControllerParams
from boom_roll_sim.batch import Case
from boom_roll_study.experiments.common import (
    DEG,
    MACHINE_TEXT,
    Context,
    ci_text,
    compare,
    dropout_note,
    mean_of,
    mm,
    pct,
    r2_key,
    r2_source,
    shown,
    text,
)
from boom_roll_study.report import plots
from boom_roll_study.report.render import Document
from boom_roll_study.report.tables import fmt

ID = '4'
NAME = 'constant-current'
TITLE = 'Experiment 4: constant current'


def run(ctx: Context, doc: Document) -> None:
    currents = (0.0, 1.0) if ctx.quick else (0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0)
    tdur = 10.0 if ctx.quick else None
    for scen, dur in (('wing_raise', None), ('terrain_medium', tdur)):
        study = text(f'exp4.study.{scen}')
        key = r2_key(scen)
        groups = {f'{c:g} A': ctx.run([Case(scen, ControllerParams(style='constant', default_current=c),
                                             seed=s, duration=dur) for s in ctx.seeds()])
                  for c in currents}
        ci = ci_text(groups, key)
        base = mean_of(groups[f'{currents[0]:g} A'], key)
        rows = [[n, ci[n], pct(mean_of(g, key), base),
                 fmt('std_chassis_roll_rate_rad_s', mean_of(g, 'std_chassis_roll_rate_rad_s')),
                 fmt('std_boom_roll_rad', mean_of(g, 'std_boom_roll_rad')),
                 fmt('std_boom_roll_rate_rad_s', mean_of(g, 'std_boom_roll_rate_rad_s'))]
                for n, g in groups.items()]
        doc.heading(f'{scen}', 3)
        doc.para(f'Constant current on {MACHINE_TEXT["GPS"]}, {ctx.replicates} replicates (seeds: '
                 'sensor noise' + (', terrain profile' if scen.startswith('terrain') else '')
                 + f'), {dur or "full"}{" s" if dur else " scenario length"}. R2: {r2_source(scen)}.'
                 + dropout_note([r for g in groups.values() for r in g]) + f' Study: {study}.')
        doc.table(['current', 'StDev R2 [mm] mean +- sigma [95 % CI] letters', 'vs 0 A',
                   'StDev chassis roll rate [deg/s]', 'StDev boom roll [deg]',
                   'StDev boom roll rate [deg/s]'], rows)
        c = compare(groups, key)
        if c is not None and c.anova:
            doc.para(f'One-way ANOVA on StDev R2: F = {c.anova.f:.2f}, p = {c.anova.p:.3g}; '
                     'groups sharing a letter do not differ (Tukey HSD, alpha 0.05).')
        path, rel = ctx.png(f'exp4_{scen}.png')
        plots.bars(path, [s.name for s in c.summaries], [s.mean for s in c.summaries], shown(key),
                   errors=[0.0 if math.isnan(s.ci_half_width) else s.ci_half_width
                           for s in c.summaries], letters=c.letters, title=f'constant current: {scen}')
        doc.image(rel, f'StDev R2 per constant current, {scen}')
        top = mean_of(groups[f'{currents[-1]:g} A'], key)
        g0 = groups[f'{currents[0]:g} A']
        if scen == 'wing_raise':
            doc.para(f'0 A -> {currents[-1]:g} A changes StDev R2 by {pct(top, base)}. At 0 A: '
                     f'{mm(base)} mm against the study\'s 99 mm (MR set) / 115 mm (machine): the '
                     'model is calibrated to the machine (docs/model.md).')
        else:
            rate0 = mean_of(g0, 'std_chassis_roll_rate_rad_s') * DEG
            boom0 = mean_of(g0, 'std_boom_roll_rate_rad_s') * DEG
            boomtop = mean_of(groups[f'{currents[-1]:g} A'], 'std_boom_roll_rate_rad_s') * DEG
            doc.para(f'0 A -> {currents[-1]:g} A changes StDev R2 by {pct(top, base)}. '
                     + ('More damping makes the boom follow the chassis and the height error '
                        'grows: the model agrees with the study\'s field finding. '
                        if top > base else
                        'The model does not show the study\'s field finding that a stiffer '
                        'damper makes the height error worse here. ')
                     + f'At 0 A: {mm(base)} mm StDev R2 (study 234 mm), chassis roll rate '
                     f'{rate0:.2f} deg/s (field 0.94), boom roll rate relative to the chassis '
                     f'{boom0:.2f} deg/s (field 0.42), {boomtop:.2f} deg/s at {currents[-1]:g} A. '
                     + text('exp4.terrain_shortfall'))
    ctx.graph_case('4', Case('wing_raise', ControllerParams(style='constant', default_current=1.0), seed=0))
