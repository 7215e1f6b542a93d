"""Experiment 4, constant current: 0..2 A on the wing raise and on mild, medium and aggressive
terrain (replicates)."""
from __future__ import annotations

import math

import numpy as np
from scipy import stats

from boom_roll_controller.params import ControllerParams
from boom_roll_sim.batch import Case
from boom_roll_study.experiments import verdicts
from boom_roll_study.experiments.common import (
    DEG,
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


# The study's machine: wing raise StDev R2 [mm] per constant MR current (15 raises each).
FIELD_WING_R2_MM = {0.0: 107.0, 0.25: 72.0, 0.5: 65.0, 0.75: 58.0, 1.0: 58.0, 1.5: 60.0,
                    2.0: 63.0}
# The study's field: StDev boom roll rate relative to the chassis [deg/s] (height control off).
FIELD_BOOM_RATE = {'terrain_mild': 0.15, 'terrain_medium': 0.42}
TERRAINS = ('terrain_mild', 'terrain_medium', 'terrain_aggressive')
SUMMARY_CURRENTS = (0.0, 0.5, 1.0, 2.0)
WING_CURRENTS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0)
TERRAIN_CURRENTS = (0.0, 0.25, 0.5, 1.0, 2.0)


def _paired(soft: list, stiff: list, key: str) -> tuple[bool, str]:
    """Paired t-test of StDev R2 over the seeds (a seed is the same terrain profile and noise
    at every current): (p < 0.05, its description)."""
    a = np.array([r.metrics[key] for r in soft], dtype=float)
    b = np.array([r.metrics[key] for r in stiff], dtype=float)
    n = int(min(a.size, b.size))
    if n < 2 or not np.all(np.isfinite(a[:n])) or not np.all(np.isfinite(b[:n])):
        return False, ''
    d = b[:n] - a[:n]
    p = float(stats.ttest_rel(b[:n], a[:n]).pvalue) if np.any(d != d[0]) else (
        0.0 if d[0] != 0 else 1.0)
    return p < 0.05, (f'paired t-test over {n} seeds, p = {p:.2g}; higher at 2 A on '
                      f'{int(np.sum(d > 0))} of {n}')


def run(ctx: Context, doc: Document) -> None:
    currents = (0.0, 1.0, 2.0) if ctx.quick else WING_CURRENTS
    tcurrents = (0.0, 1.0, 2.0) if ctx.quick else TERRAIN_CURRENTS
    tdur = 10.0 if ctx.quick else None
    terrains = ('terrain_medium',) if ctx.quick else TERRAINS
    summary: dict[str, dict[float, float]] = {}
    words: dict[str, str] = {}
    boom_lines: list[str] = []
    for scen, dur, cur in (('wing_raise', None, currents),
                           *((t, tdur, tcurrents) for t in terrains)):
        study = text(f'exp4.study.{scen}')
        key = r2_key(scen)
        groups = {f'{c:g} A': ctx.run([Case(scen, ControllerParams(style='constant', default_current=c),
                                             seed=s, duration=dur, machine=ctx.machine)
                                        for s in ctx.seeds()])
                  for c in cur}
        ci = ci_text(groups, key)
        base = mean_of(groups[f'{cur[0]:g} A'], key)
        rows = [[n, ci[n], pct(mean_of(g, key), base),
                 fmt('std_chassis_roll_rate_rad_s', mean_of(g, 'std_chassis_roll_rate_rad_s')),
                 fmt('std_boom_roll_rad', mean_of(g, 'std_boom_roll_rad')),
                 fmt('std_boom_roll_rate_rad_s', mean_of(g, 'std_boom_roll_rate_rad_s'))]
                for n, g in groups.items()]
        doc.heading(f'{scen}', 3)
        doc.para(f'Constant current on {ctx.machine_text["GPS"]}, {ctx.replicates} replicates (seeds: '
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
        top = mean_of(groups[f'{cur[-1]:g} A'], key)
        means = {x: mean_of(groups[f'{x:g} A'], key) for x in cur}
        if scen == 'wing_raise':
            para = (f'0 A -> {cur[-1]:g} A changes StDev R2 by {pct(top, base)}. At 0 A: '
                    f'{mm(base)} mm against the study\'s 107 mm (MR set at 0 A) / 115 mm (machine, '
                    'the calibration target, docs/model.md).')
            if all(x in means for x in FIELD_WING_R2_MM):
                para += ' ' + verdicts.wing_current_shape(means, FIELD_WING_R2_MM)
            doc.para(para)
            continue
        summary[scen] = means
        g0 = groups[f'{cur[0]:g} A']
        sep, test = _paired(groups[f'{cur[0]:g} A'], groups[f'{cur[-1]:g} A'], key)
        words[scen] = verdicts.stiffer_word(base, top, sep)
        line = verdicts.stiffer(scen, base, top, sep, test=test)
        boom0 = mean_of(g0, 'std_boom_roll_rate_rad_s') * DEG
        boomtop = mean_of(groups[f'{cur[-1]:g} A'], 'std_boom_roll_rate_rad_s') * DEG
        rate0 = mean_of(g0, 'std_chassis_roll_rate_rad_s') * DEG
        para = (line + f' At 0 A: {mm(base)} mm StDev R2, chassis roll rate {rate0:.2f} deg/s, '
                f'boom roll rate relative to the chassis {boom0:.2f} deg/s ({boomtop:.2f} deg/s at '
                f'{cur[-1]:g} A).')
        if scen in FIELD_BOOM_RATE:
            b = verdicts.boom_rate_vs_field(scen, boom0, FIELD_BOOM_RATE[scen])
            boom_lines.append(b)
            para += ' ' + b
        doc.para(para)
    if summary:
        shown_c = [x for x in SUMMARY_CURRENTS if all(x in v for v in summary.values())]
        doc.heading('Terrain summary: does stiffer damping help?', 3)
        doc.table(['terrain'] + [f'{x:g} A [mm]' for x in shown_c] + ['0 -> 2 A', 'verdict'],
                  [[t] + [mm(v[x]) for x in shown_c]
                   + [pct(v[max(v)], v[0.0]), words[t]] for t, v in summary.items()])
        doc.para(verdicts.terrain_tally(words) + ' ' + text('exp4.terrain_method'))
    ctx.graph_case('4', Case('wing_raise', ControllerParams(style='constant', default_current=1.0),
                             seed=0, machine=ctx.machine))
