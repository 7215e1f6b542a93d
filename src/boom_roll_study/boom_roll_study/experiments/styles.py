"""Experiment 2, trigger styles: constant vs styles 2-6 on the 3.5 deg / 4 s sinusoid, GPS and IMU."""
from __future__ import annotations

from boom_roll_sim.batch import Case
from boom_roll_study.experiments import verdicts
from boom_roll_study.experiments.common import (
    CONSTANT,
    CONSTANT_2A,
    STUDY_STYLES,
    STYLE5_SIM,
    Context,
    change,
    chassis_style,
    ci_text,
    compare,
    mean_of,
    pct,
    r2_key,
    r2_source,
    text,
)
from boom_roll_study.report import plots
from boom_roll_study.report.render import Document
from boom_roll_study.report.tables import fmt

ID = '2'
NAME = 'styles'
TITLE = 'Experiment 2: trigger styles'


def run(ctx: Context, doc: Document) -> None:
    dur = 10.0 if ctx.quick else None
    scen = 'sine_3.5deg_4s'
    key = r2_key(scen)
    settings = {'constant 0 A': CONSTANT, 'constant 2 A': CONSTANT_2A,
                **{f'style {s}': chassis_style(s) for s in STUDY_STYLES},
                'style 5 ramp 0.1 s': chassis_style('5', 0.5, 0.1)}
    study = {'constant 0 A': 'baseline', 'style 5': 'about -50 %, best of 2-6',
             'constant 2 A': '-', 'style 5 ramp 0.1 s': '-'}
    groups = {(m, n): ctx.run([Case(scen, p, seed=s, duration=dur, machine=mach)
                               for s in ctx.seeds()])
              for m, mach in ctx.machines.items() for n, p in settings.items()}
    doc.para(f'`{scen}` ({dur or 30:g} s), chassis trigger 123 kN*s/m (2.0 A) over the default '
             f'0 A, hold 0.5 s, ramp 0.5 s, no dead band, ma5 filter; {ctx.replicates} sensor-noise '
             'seeds per cell (the sine is deterministic). '
             + ('Both sensor set-ups side by side: ' if len(ctx.machines) > 1 else 'Machine: ')
             + ' and '.join(ctx.machine_text.values()) + f'. StDev R2: {r2_source(scen)} '
             '(about a quarter of the ultrasonic samples are out of range at 0 A); letters: '
             'Tukey HSD within each machine.')
    cuts: dict[str, dict[str, float]] = {}
    cells: dict[str, dict[str, str]] = {}
    for m in ctx.machines:
        g = {n: groups[(m, n)] for n in settings}
        base = mean_of(g['constant 0 A'], key)
        ci = ci_text(g, key)
        cuts[m] = {n: change(mean_of(rs, key), base) for n, rs in g.items()}
        cells[m] = {n: f'{ci[n]} ({pct(mean_of(rs, key), base)}, '
                       f'{fmt("trigger_duty_cycle", mean_of(rs, "trigger_duty_cycle"))} %)'
                    for n, rs in g.items()}
    rows = [[n] + [cells[m][n] for m in ctx.machines] + [study.get(n, 'worse than 5')]
            for n in settings]
    doc.table(['setting'] + [f'{ctx.machine_text[m]}: exact StDev R2 [mm] mean +- sigma [CI] letters '
                             '(vs 0 A, duty)' for m in ctx.machines] + ['study (simulation)'], rows)
    styles = [f'style {s}' for s in STUDY_STYLES]
    lines = []
    for m in ctx.machines:
        c = compare({n: groups[(m, n)] for n in settings}, key)
        same = [n for n in settings if n != 'style 5' and c is not None
                and set(c.letters.get(n, '')) & set(c.letters.get('style 5', ''))]
        best = min(styles, key=lambda n: mean_of(groups[(m, n)], key))
        c5 = cuts[m]['style 5'] * 100
        duty5 = mean_of(groups[(m, 'style 5')], 'trigger_duty_cycle') * 100
        c2a = cuts[m]['constant 2 A'] * 100
        ok = c5 <= -40 and best == 'style 5'
        lines.append(f'{ctx.machine_text[m]}: style 5 {c5:+.0f} % (study about -50 %), duty {duty5:.0f} %, '
                     f'constant 2 A {c2a:+.0f} %; best of styles 2-6: {best}. '
                     + ('Agrees with the study on the order (best by the mean, and a cut of at least '
                        '40 % against the study\'s about 50 %).' if ok else
                        'Does not agree with the study' + (' on the best style' if c5 <= -40 else '')
                        + '.')
                     + (f' Tukey HSD does not separate style 5 from {", ".join(same)} (shared '
                        'letter).' if same else ' Tukey HSD separates style 5 from every other row.'))
    for m in ctx.machines:
        duty = {n: mean_of(groups[(m, n)], 'trigger_duty_cycle') for n in settings}
        r2 = {n: mean_of(groups[(m, n)], key) for n in settings}
        lines.append(verdicts.stiff_damper(f'{m}: style 5', duty['style 5'], r2['style 5'],
                                           r2['constant 2 A']))
        lines.append(verdicts.ramp_release(
            f'{m}, style 5', (cuts[m]['style 5 ramp 0.1 s'], duty['style 5 ramp 0.1 s']),
            (cuts[m]['style 5'], duty['style 5'])))
    doc.para(' '.join(lines))
    doc.para(text('exp2.why'))
    path, rel = ctx.png('exp2_styles.png')
    names = list(settings)
    vals = {m: [mean_of(groups[(m, n)], key) * 1e3 for n in names] for m in ctx.machines}
    plots.lines(path, list(range(len(names))), {ctx.machine_text[m]: vals[m] for m in ctx.machines},
                'setting: ' + ', '.join(f'{i}={n.replace("constant ", "c")}' for i, n in enumerate(names)),
                'exact StDev R2 [mm]', f'{scen}: GPS vs IMU')
    doc.image(rel, 'exact StDev R2 per trigger style, GPS and IMU')
    ctx.graph_case('2', Case(scen, STYLE5_SIM, seed=0, duration=dur, machine=ctx.role('IMU')))
