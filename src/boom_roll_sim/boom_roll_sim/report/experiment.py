"""`experiment NAME`: the study's simulation experiments on the batch simulator, written as
sections of docs/results.md (with PNGs under docs/results/), the study's figures beside ours.

  1 wing-trigger      triggered rate 0..175 kN*s/m during the wing raise -> StDev R2
  2 styles            constant vs styles 2-6 on the 3.5 deg / 4 s sinusoid
  3 timing            style 5 (hold, ramp) over amplitudes x periods
  4 constant-current  0..2 A constant on the wing raise and on medium terrain (replicates)
  5 ramp              constant vs style 5 (field) over the ramp: overshoot events
  6 skyhook           skyhook vs style 5 vs constant across the scenarios above
  all                 every experiment; docs/results.md is rebuilt from the sections

Each run writes docs/results/exp<N>.md and rebuilds docs/results.md from the sections there,
so one experiment can be re-run alone. --quick runs a reduced grid (for tests).
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional, Sequence

import numpy as np

from boom_roll_controller.damper import RATE_MAX_NS_M, RATE_MIN_NS_M
from boom_roll_controller.errors import ControllerError
from boom_roll_controller.params import ControllerParams
from boom_roll_sim.errors import SimError
from boom_roll_sim.batch import Case, RunResult, run_batch

from . import plots
from .analysis import group_table
from .errors import ReportError
from .events import peak_events
from .render import Document
from .tables import fmt, md_table

DEG = 180.0 / math.pi
NAMES = {'1': 'wing-trigger', '2': 'styles', '3': 'timing', '4': 'constant-current',
         '5': 'ramp', '6': 'skyhook'}
ALIASES = {v: k for k, v in NAMES.items()}


def experiment_id(name: str) -> list[str]:
    """'3' or 'timing' -> ['3']; 'all' -> every id."""
    if name == 'all':
        return list(NAMES)
    if name in NAMES:
        return [name]
    if name in ALIASES:
        return [ALIASES[name]]
    raise ReportError(f'unknown experiment {name!r}; known: all, '
                      + ', '.join(f'{k} ({v})' for k, v in NAMES.items()))


def source_docs_dir() -> Path:
    """The source tree's docs/ (next to src/), else ./docs."""
    for parent in Path(__file__).resolve().parents:
        if (parent / 'docs').is_dir() and (parent / 'src').is_dir():
            return parent / 'docs'
    return Path.cwd() / 'docs'


# --- controller settings of the study ------------------------------------------------------

CONSTANT = ControllerParams(style='constant', default_current=0.0)
STYLE5_SIM = ControllerParams(style='5', triggered_current=2.0, hold_time=0.5, ramp_time=0.5)
STYLE5_FIELD = ControllerParams(style='5', triggered_current=2.0, hold_time=0.5, ramp_time=0.1,
                                chassis_rate_deadband=math.radians(0.5))
SKYHOOK = ControllerParams(style='skyhook', skyhook_mode='continuous', skyhook_gain=60e3,
                           default_current=0.0, triggered_current=2.0)


def chassis_style(style: str, hold: float = 0.5, ramp: float = 0.5) -> ControllerParams:
    return ControllerParams(style=style, triggered_current=2.0, hold_time=hold, ramp_time=ramp)


def wing_rate(rate_kNs_m: float) -> tuple[ControllerParams, float]:
    """Wing trigger at `rate_kNs_m`, limited to what the MR damper table can give
    (5-123 kN*s/m); returns the params and the rate applied (kN*s/m)."""
    applied = min(max(rate_kNs_m, RATE_MIN_NS_M / 1e3), RATE_MAX_NS_M / 1e3)
    return ControllerParams(style='wing', wing_triggered_rate_kNs_m=applied), applied


# --- running ----------------------------------------------------------------------------

@dataclass
class Context:
    quick: bool
    replicates: int
    results_dir: Path
    progress: bool = True
    with_graph: bool = False
    cache: dict[Case, RunResult] = field(default_factory=dict)
    graph_rows: list[list[str]] = field(default_factory=list)

    def run(self, cases: Sequence[Case]) -> list[RunResult]:
        """run_batch on the cases not run before in this process (experiments share cases)."""
        todo = list(dict.fromkeys(c for c in cases if c not in self.cache))
        if todo:
            for c, r in zip(todo, run_batch(todo, progress=self.progress)):
                self.cache[c] = r
        return [self.cache[c] for c in cases]

    def seeds(self) -> range:
        return range(self.replicates)

    def png(self, name: str) -> tuple[Path, str]:
        """(file path, path relative to docs/) of a figure."""
        self.results_dir.mkdir(parents=True, exist_ok=True)
        return self.results_dir / name, f'{self.results_dir.name}/{name}'


def mean_of(results: Sequence[RunResult], key: str) -> float:
    v = np.array([r.metrics[key] for r in results], dtype=float)
    return float(np.nanmean(v)) if np.any(np.isfinite(v)) else math.nan


def pct(new: float, base: float) -> str:
    return f'{(new - base) / base * 100:+.0f} %' if base and math.isfinite(base) and math.isfinite(new) else 'n/a'


def mm(v: float) -> str:
    return fmt('std_r2_height_m', v)


def letters_for(groups: dict[str, list[RunResult]], key: str) -> dict[str, str]:
    t = group_table({g: [r.metrics for r in rs] for g, rs in groups.items()}, (key,))
    c = t.comparisons.get(key)
    return c.letters if c else {g: '' for g in groups}


def ci_text(groups: dict[str, list[RunResult]], key: str) -> dict[str, str]:
    t = group_table({g: [r.metrics for r in rs] for g, rs in groups.items()}, (key,))
    c = t.comparisons.get(key)
    out = {}
    if c:
        for s in c.summaries:
            out[s.name] = (f'{fmt(key, s.mean)} +- {fmt(key, s.sigma)} '
                           f'[{fmt(key, s.ci_low)}, {fmt(key, s.ci_high)}] {c.letters[s.name]}'
                           if s.n > 1 else fmt(key, s.mean))
    return out


# --- the experiments ----------------------------------------------------------------------

def exp1(ctx: Context, doc: Document) -> None:
    rates = (0.0, 25.0, 88.0) if ctx.quick else (0.0, 5.0, 8.0, 12.0, 16.0, 25.0, 44.0, 88.0, 175.0)
    groups: dict[str, list[RunResult]] = {}
    applied: dict[str, float] = {}
    for r in rates:
        p, a = wing_rate(r)
        name = f'{r:g}'
        applied[name] = a
        groups[name] = ctx.run([Case('wing_raise', p, seed=s) for s in ctx.seeds()])
    key = 'std_r2_height_m'
    base = mean_of(groups[f'{rates[0]:g}'], key)
    ci = ci_text(groups, key)
    rows = [[n, f'{applied[n]:g}', ci[n], pct(mean_of(g, key), base),
             fmt('trigger_duty_cycle', mean_of(g, 'trigger_duty_cycle'))]
            for n, g in groups.items()]
    doc.para('Wing trigger alone (hold 0.5 s, ramp 0.5 s, default 0 A = 5 kN*s/m) during the '
             f'stationary wing raise (`wing_raise`, 6 s), {ctx.replicates} seeds per rate. The MR '
             'damper table spans 5-123 kN*s/m: a requested 0 runs at the passive 5 kN*s/m and '
             '175 at the 123 kN*s/m ceiling (the simulator takes currents, and has no ideal-'
             'damper rate override), so the last row is NOT the study\'s 175 kN*s/m point.')
    doc.table(['requested rate [kN*s/m]', 'applied [kN*s/m]', 'StDev R2 [mm] mean +- sigma '
               '[95 % CI] letters', 'vs first', 'duty [%]'], rows)
    names = list(groups)
    top = mean_of(groups[names[-1]], key)
    at88 = mean_of(groups['88'], key) if '88' in groups else math.nan
    cut_top = (base - top) / base * 100
    cut88 = (base - at88) / base * 100
    share88 = cut88 / cut_top * 100 if cut_top > 0 else math.nan
    verdict = ('agrees' if cut_top > 50 else 'comes close to (about half, not more)'
               if cut_top > 40 else 'does not agree')
    doc.table(['', 'study (simulation)', 'this project'], [
        ['StDev R2 cut, first -> highest rate', '> 50 % (0 -> 175 kN*s/m)',
         f'{cut_top:.0f} % (0 -> {applied[names[-1]]:g} kN*s/m)'],
        ['share of that cut reached by 88 kN*s/m', 'most', f'{share88:.0f} %'],
        ['StDev R2 at 0 A', '108 mm (model), 115 mm (machine)', mm(base)]])
    doc.para(f'The cut {verdict} with the study\'s "more than half"'
             + (' even though the table caps the rate at 123 kN*s/m' if cut_top > 50 else
                '; the 123 kN*s/m cap of the damper table stops short of the study\'s 175') + '. '
             + ('Diminishing returns above 88 kN*s/m are reproduced.' if share88 > 75 else
                'The gain above 88 kN*s/m is not yet small here: the calibrated boom (docs/model.md) '
                'still profits from damping beyond it.'))
    path, rel = ctx.png('exp1_wing_trigger.png')
    plots.lines(path, [applied[n] for n in names], {'StDev R2': [mean_of(groups[n], key) * 1e3
                                                                 for n in names]},
                'applied wing triggered rate [kN*s/m]', 'StDev R2 [mm]', 'Wing trigger: wing raise')
    doc.image(rel, 'StDev R2 vs wing triggered rate')
    ctx.graph_case('1', Case('wing_raise', wing_rate(88.0)[0], seed=0))


def exp2(ctx: Context, doc: Document) -> None:
    dur = 10.0 if ctx.quick else None
    settings = {'constant': CONSTANT, **{f'style {s}': chassis_style(s) for s in '23456'}}
    groups = {n: ctx.run([Case('sine_3.5deg_4s', p, seed=s, duration=dur) for s in ctx.seeds()])
              for n, p in settings.items()}
    key = 'std_r2_height_m'
    base = mean_of(groups['constant'], key)
    ci = ci_text(groups, key)
    rows = [[n, ci[n], pct(mean_of(g, key), base), fmt('trigger_duty_cycle', mean_of(g, 'trigger_duty_cycle')),
             fmt('std_boom_angle_to_ground_rad', mean_of(g, 'std_boom_angle_to_ground_rad')),
             fmt('std_chassis_roll_rate_rad_s', mean_of(g, 'std_chassis_roll_rate_rad_s')),
             '-50 % (best)' if n == 'style 5' else ('baseline' if n == 'constant' else 'worse than 5')]
            for n, g in groups.items()]
    doc.para(f'`sine_3.5deg_4s` ({dur or 30:g} s), triggered 123 kN*s/m (2.0 A), hold 0.5 s, '
             f'ramp 0.5 s, no dead band; {ctx.replicates} sensor-noise seeds each.')
    doc.table(['setting', 'StDev R2 [mm] mean +- sigma [95 % CI] letters', 'vs constant',
               'duty [%]', 'StDev boom angle to ground [deg]', 'StDev chassis roll rate [deg/s]',
               'study'], rows)
    best = min((n for n in groups if n != 'constant'), key=lambda n: mean_of(groups[n], key))
    cut5 = (base - mean_of(groups['style 5'], key)) / base * 100
    doc.para(f'Style 5 changes StDev R2 by {-cut5:+.0f} % (study: about -50 %), and the best chassis '
             f'style here is {best} (study: style 5). '
             + ('This agrees with the study.' if cut5 >= 40 and best == 'style 5' else
                'This does not agree with the study. Why (docs/model.md): the calibrated boom mode '
                'sits near the 0.25 Hz forcing and the 3.5 deg chassis roll drives the boom into '
                'the +-2.5 deg stops every cycle, so a trigger that fires most of the time acts as '
                'a stiff damper; look at the duty column.'))
    path, rel = ctx.png('exp2_styles.png')
    c = group_table({g: [r.metrics for r in rs] for g, rs in groups.items()}, (key,)).comparisons[key]
    plots.bars(path, [s.name for s in c.summaries], [s.mean for s in c.summaries], key,
               errors=[0.0 if math.isnan(s.ci_half_width) else s.ci_half_width for s in c.summaries],
               letters=c.letters, title='sine 3.5 deg / 4 s')
    doc.image(rel, 'StDev R2 per trigger style')
    ctx.graph_case('2', Case('sine_3.5deg_4s', STYLE5_SIM, seed=0, duration=dur))


def exp3(ctx: Context, doc: Document) -> None:
    amps, periods = ((3.5,), (4.0,)) if ctx.quick else ((1.0, 2.0, 3.5), (2.0, 3.0, 4.0, 5.0))
    dur = 10.0 if ctx.quick else None
    settings = {'constant': CONSTANT, 'hold 0.5 ramp 0.5': chassis_style('5', 0.5, 0.5),
                'hold 0.5 ramp 0.1': chassis_style('5', 0.5, 0.1),
                'hold 0.1 ramp 0.1': chassis_style('5', 0.1, 0.1)}
    scen = [f'sine_{a:g}deg_{p:g}s' for a in amps for p in periods]
    res = {(s, n): ctx.run([Case(s, prm, seed=0, duration=dur)])[0]
           for s in scen for n, prm in settings.items()}
    key = 'std_r2_height_m'
    rows = []
    for s in scen:
        base = res[(s, 'constant')].metrics[key]
        rows.append([s] + [mm(res[(s, n)].metrics[key]) + ('' if n == 'constant' else
                                                           f' ({pct(res[(s, n)].metrics[key], base)})')
                           for n in settings])
    doc.para(f'Style 5, 123 kN*s/m triggered, three (hold, ramp) timings against constant 0 A, '
             f'over amplitude x period ({dur or 30:g} s runs, seed 0). Cells: StDev R2 [mm] (change '
             'vs constant). The study gives this table for its model; DOMAIN.md keeps only its '
             'conclusion (style 5 best, about -50 % at 3.5 deg / 4 s), so no per-cell study figure '
             'is quoted here.')
    doc.table(['scenario'] + list(settings), rows)
    cuts = {n: float(np.mean([(res[(s, 'constant')].metrics[key] - res[(s, n)].metrics[key])
                              / res[(s, 'constant')].metrics[key] * 100 for s in scen]))
            for n in settings if n != 'constant'}
    best = max(cuts, key=cuts.get)  # type: ignore[arg-type]
    doc.para('Mean change of StDev R2 vs constant over the grid: '
             + ', '.join(f'{n} {-v:+.0f} %' for n, v in cuts.items())
             + f'; best timing: {best}.')
    path, rel = ctx.png('exp3_timing.png')
    plots.lines(path, list(range(len(scen))),
                {n: [res[(s, n)].metrics[key] * 1e3 for s in scen] for n in settings},
                'case: ' + ', '.join(f'{i}={s[5:]}' for i, s in enumerate(scen))[:120],
                'StDev R2 [mm]', 'Style 5 timing over amplitude x period')
    doc.image(rel, 'StDev R2 per timing and sinusoid')
    ctx.graph_case('3', Case(scen[-1], chassis_style('5', 0.5, 0.1), seed=0, duration=dur))


def exp4(ctx: Context, doc: Document) -> None:
    currents = (0.0, 1.0) if ctx.quick else (0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0)
    tdur = 10.0 if ctx.quick else None
    key = 'std_r2_height_m'
    for scen, dur, study in (('wing_raise', None, 'StDev R2 at 0 A: 99 mm MR set vs 107 mm '
                              'production dampers (no significant difference)'),
                             ('terrain_medium', tdur, 'StDev R2 at 0 A: 234 mm MR set vs 233 mm '
                              'production; in the field a stiffer damper made height error worse; '
                              'medium terrain severity (StDev chassis roll rate) about 0.94 deg/s')):
        groups = {f'{c:g} A': ctx.run([Case(scen, ControllerParams(style='constant', default_current=c),
                                             seed=s, duration=dur) for s in ctx.seeds()])
                  for c in currents}
        ci = ci_text(groups, key)
        base = mean_of(groups[f'{currents[0]:g} A'], key)
        rows = [[n, ci[n], pct(mean_of(g, key), base),
                 fmt('std_chassis_roll_rate_rad_s', mean_of(g, 'std_chassis_roll_rate_rad_s')),
                 fmt('std_boom_roll_rad', mean_of(g, 'std_boom_roll_rad'))] for n, g in groups.items()]
        doc.heading(f'{scen}', 3)
        doc.para(f'Constant current, {ctx.replicates} replicates (seeds: sensor noise'
                 + (', terrain profile' if scen.startswith('terrain') else '') + f'), {dur or "full"}'
                 f'{" s" if dur else " scenario length"}. Study: {study}.')
        doc.table(['current', 'StDev R2 [mm] mean +- sigma [95 % CI] letters', 'vs 0 A',
                   'StDev chassis roll rate [deg/s]', 'StDev boom roll [deg]'], rows)
        t = group_table({g: [r.metrics for r in rs] for g, rs in groups.items()}, (key,))
        c = t.comparisons[key]
        if c.anova:
            doc.para(f'One-way ANOVA on StDev R2: F = {c.anova.f:.2f}, p = {c.anova.p:.3g}; '
                     'groups sharing a letter do not differ (Tukey HSD, alpha 0.05).')
        path, rel = ctx.png(f'exp4_{scen}.png')
        plots.bars(path, [s.name for s in c.summaries], [s.mean for s in c.summaries], key,
                   errors=[0.0 if math.isnan(s.ci_half_width) else s.ci_half_width
                           for s in c.summaries], letters=c.letters, title=f'constant current: {scen}')
        doc.image(rel, f'StDev R2 per constant current, {scen}')
        top = mean_of(groups[f'{currents[-1]:g} A'], key)
        doc.para(f'0 A -> {currents[-1]:g} A changes StDev R2 by {pct(top, base)}.'
                 + (' On terrain more damping makes the boom follow the chassis: the study found '
                    'it made the height error worse in the field; ' +
                    ('the model agrees.' if top > base else 'the model does not show that here '
                     '(the simulated medium terrain may not excite enough chassis roll, see '
                     'docs/model.md: gd0 values are first estimates).')
                    if scen.startswith('terrain') else ''))
    ctx.graph_case('4', Case('wing_raise', ControllerParams(style='constant', default_current=1.0), seed=0))


def exp5(ctx: Context, doc: Document) -> None:
    settings = {'constant': CONSTANT, 'style 5 (field)': STYLE5_FIELD}
    res = {n: ctx.run([Case('ramp', p, seed=0)])[0] for n, p in settings.items()}
    ev = {n: peak_events(r.series, r.window) for n, r in res.items()}
    n_ev = max(len(v) for v in ev.values())
    rows = []
    for i in range(n_ev):
        c = ev['constant'][i] if i < len(ev['constant']) else None
        s = ev['style 5 (field)'][i] if i < len(ev['style 5 (field)']) else None

        def cell(e: Any) -> str:
            return (f'{e.boom_angle_to_ground * DEG:+.2f} at {e.t:.1f} s (chassis '
                    f'{e.chassis_roll * DEG:+.2f})' if e else '-')

        change = (f'{(abs(s.boom_angle_to_ground) - abs(c.boom_angle_to_ground)) / abs(c.boom_angle_to_ground) * 100:+.0f} %'
                  if c and s else 'n/a')
        rows.append([str(i + 1), cell(c), cell(s), change])
    doc.para('`ramp` (0.45 m, 10 deg, one side at 16 km/h; the ground under the boom is level, so '
             'the metric is the boom angle to ground, as in the study). Style 5 field version: '
             '123 kN*s/m, hold 0.5 s, ramp 0.1 s, dead band 0.5 deg/s. Events: each excursion of '
             'the filtered boom angle to ground beyond 0.25 deg, its extreme [deg], with the '
             'chassis roll at that instant; paired in time order.')
    doc.table(['event', 'constant', 'style 5 (field)', 'change of abs peak'], rows)
    mrows = [[n, fmt('max_abs_boom_angle_to_ground_rad', r.metrics['max_abs_boom_angle_to_ground_rad']),
              fmt('std_boom_angle_to_ground_rad', r.metrics['std_boom_angle_to_ground_rad']),
              f'{np.nanmax(np.abs(r.series.chassis_roll)) * DEG:.2f}',
              fmt('trigger_duty_cycle', r.metrics['trigger_duty_cycle'])] for n, r in res.items()]
    doc.table(['setting', 'max abs boom angle to ground [deg]', 'StDev boom angle to ground [deg]',
               'max abs chassis roll [deg]', 'duty [%]'], mrows)
    doc.para('Study: about 8 deg chassis roll and about 6 s of boom oscillation after the ramp; '
             'DOMAIN.md does not keep the study\'s per-event percentages, so none are quoted.')
    path, rel = ctx.png('exp5_ramp.png')
    plots.run_timeseries(path, res['style 5 (field)'].series, res['style 5 (field)'].window,
                         title='ramp, style 5 (field)')
    doc.image(rel, 'ramp time series, style 5')
    path, rel = ctx.png('exp5_ramp_constant.png')
    plots.run_timeseries(path, res['constant'].series, res['constant'].window, title='ramp, constant')
    doc.image(rel, 'ramp time series, constant')
    ctx.graph_case('5', Case('ramp', STYLE5_FIELD, seed=0))


def exp6(ctx: Context, doc: Document) -> None:
    dur = 10.0 if ctx.quick else None
    scen: list[tuple[str, Optional[float], int]] = [('wing_raise', None, ctx.replicates),
                                                   ('sine_3.5deg_4s', dur, 1), ('ramp', None, 1)]
    if not ctx.quick:
        scen += [(f'sine_{a:g}deg_{p:g}s', None, 1) for a in (1.0, 2.0) for p in (2.0, 4.0)]
        scen += [('step_5deg', None, 1), ('release_5deg', None, 1),
                  ('terrain_medium', None, ctx.replicates)]
    settings = {'constant': CONSTANT, 'style 5': STYLE5_SIM, 'skyhook': SKYHOOK}
    rows = []
    for s, d, n in scen:
        res = {k: ctx.run([Case(s, p, seed=i, duration=d) for i in range(n)]) for k, p in settings.items()}
        base_r2 = mean_of(res['constant'], 'std_r2_height_m')
        base_ag = mean_of(res['constant'], 'std_boom_angle_to_ground_rad')
        row = [s]
        for k in settings:
            r2 = mean_of(res[k], 'std_r2_height_m')
            ag = mean_of(res[k], 'std_boom_angle_to_ground_rad')
            row.append(f'{mm(r2)} / {fmt("std_boom_angle_to_ground_rad", ag)}'
                       + ('' if k == 'constant' else f' ({pct(r2, base_r2)} / {pct(ag, base_ag)})'))
        row.append(fmt('trigger_duty_cycle', mean_of(res['style 5'], 'trigger_duty_cycle')))
        rows.append(row)
    doc.para('Cells: StDev R2 [mm] / StDev boom angle to ground [deg] (change vs constant). '
             'Style 5: 123 kN*s/m, hold 0.5 s, ramp 0.5 s. Skyhook: continuous clipped, gain '
             '60 kN*s/m between 5 and 123 kN*s/m (config/controller_skyhook.yaml). Replicated '
             f'scenarios use {ctx.replicates} seeds (mean shown). The study did not test skyhook: '
             'there is no study figure for this table.')
    doc.table(['scenario'] + list(settings) + ['style 5 duty [%]'], rows)
    ctx.graph_case('6', Case('sine_3.5deg_4s', SKYHOOK, seed=0, duration=dur))


RUNNERS: dict[str, Callable[[Context, Document], None]] = {
    '1': exp1, '2': exp2, '3': exp3, '4': exp4, '5': exp5, '6': exp6}
TITLES = {'1': 'Experiment 1: wing trigger rate', '2': 'Experiment 2: trigger styles',
          '3': 'Experiment 3: style 5 timing', '4': 'Experiment 4: constant current',
          '5': 'Experiment 5: ramp overshoot events', '6': 'Experiment 6: skyhook vs style 5 vs constant'}


# --- node graph check ---------------------------------------------------------------------

GRAPH_KEYS = ('std_r2_height_m', 'std_boom_roll_rad', 'std_boom_roll_rate_rad_s', 'trigger_duty_cycle')


def _graph_case(self: Context, exp: str, case: Case) -> None:
    """With --with-graph: run `case` through the bench's node graph and keep batch vs graph."""
    if not self.with_graph:
        return
    from boom_roll_sim.bench_graph import run_bench

    from .settings import as_overrides

    batch = self.run([case])[0]
    opts = argparse.Namespace(params=None, overrides=as_overrides(case.controller),
                              scenario=case.scenario, seed=case.seed, machine=case.machine,
                              duration=case.duration, through_can=False, realtime=False,
                              storage='mcap')
    started = time.monotonic()
    graph = run_bench(style=case.controller.style, opts=opts, bag=None)
    wall = time.monotonic() - started
    for k in GRAPH_KEYS:
        b, g = batch.metrics.get(k, math.nan), graph.metrics.get(k, math.nan)
        self.graph_rows.append([exp, case.scenario, case.controller.style, k, fmt(k, b), fmt(k, g),
                                pct(g, b) if b else 'n/a', f'{wall:.1f}'])


Context.graph_case = _graph_case  # type: ignore[attr-defined]


# --- documents ----------------------------------------------------------------------------

HEADER = """# Results: the study's simulation experiments

Generated by `experiment` (boom_roll_sim.report.experiment) on the batch simulator
(`boom_roll_sim.batch.run_batch`, the controller core in lock-step with the 30 m machine model);
every number below comes from the command named in its section, and re-running it regenerates
this file from the sections in docs/results/. The study's figures (../shared/DOMAIN.md, the
thesis) are given beside ours where DOMAIN.md has them; where it does not, the section says so.
Where we disagree, the section says why as far as we know it (docs/model.md). The numbers
are those of the model at the time of the run; the model is still being calibrated.
`experiment all --with-graph` adds a section comparing one case per experiment run through
the full node graph (the bench) with the batch result; it is absent when not run.
"""


def assemble(docs_dir: Path) -> Path:
    """docs/results.md from the header and every docs/results/exp<N>.md present."""
    parts = [HEADER]
    for k in [*NAMES, 'graph']:
        f = docs_dir / 'results' / f'exp{k}.md'
        if f.is_file():
            parts.append(f.read_text(encoding='utf-8'))
    out = docs_dir / 'results.md'
    out.write_text('\n'.join(p.rstrip() + '\n' for p in parts), encoding='utf-8')
    return out


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='experiment', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('name', help='1..6, a name (wing-trigger, styles, timing, constant-current, '
                    'ramp, skyhook) or all')
    ap.add_argument('--quick', action='store_true', help='reduced grid and short runs (tests)')
    ap.add_argument('--replicates', type=int, help='seeds per replicated condition (default 5, '
                    '--quick 2)')
    ap.add_argument('--docs', type=Path, help='docs directory to write results.md and results/ '
                    'into (default: the source tree\'s docs/)')
    ap.add_argument('--with-graph', action='store_true', help='also run one case per experiment '
                    'through the full node graph (bench) and print batch vs graph metrics')
    ap.add_argument('--no-progress', action='store_true', help='no progress bar')
    return ap


def main(args: Optional[Sequence[str]] = None) -> int:
    ap = build_parser()
    argv = list(sys.argv[1:] if args is None else args)
    opts = ap.parse_args(argv)
    try:
        ids = experiment_id(opts.name)
        reps = opts.replicates or (2 if opts.quick else 5)
        if reps < 2:
            raise ReportError(f'--replicates {reps}: at least 2 are needed for the group statistics')
        docs = opts.docs or source_docs_dir()
        ctx = Context(quick=opts.quick, replicates=reps, results_dir=docs / 'results',
                      progress=not opts.no_progress, with_graph=opts.with_graph)
        ctx.results_dir.mkdir(parents=True, exist_ok=True)
        command = 'experiment ' + ' '.join(a for a in argv if not a.startswith('--docs')
                                           and a != str(opts.docs))
        total = time.monotonic()
        for k in ids:
            started = time.monotonic()
            doc = Document(TITLES[k])
            RUNNERS[k](ctx, doc)
            wall = time.monotonic() - started
            text = doc.markdown().replace(f'# {TITLES[k]}', f'## {TITLES[k]}', 1)
            text = text.replace('\n## ', '\n### ').replace('\n### ' + TITLES[k], '\n## ' + TITLES[k])
            text += (f'\nProduced by `{command}`{" (quick grid)" if opts.quick else ""}; '
                     f'{wall:.1f} s wall for this section.\n')
            (ctx.results_dir / f'exp{k}.md').write_text(text, encoding='utf-8')
            print(f'experiment {k} ({NAMES[k]}): {wall:.1f} s wall')
        if ctx.graph_rows:
            header = ['exp', 'scenario', 'style', 'metric', 'batch', 'graph', 'graph vs batch',
                      'graph wall [s]']
            table = md_table(header, ctx.graph_rows)
            print(table)
            (ctx.results_dir / 'expgraph.md').write_text(
                '## Batch simulator vs the full node graph\n\nOne case per experiment run '
                'again through the bench (`boom_roll_sim.bench_graph.run_bench`: sim node, '
                'controller node, lock-step on sim time) with the same parameters and seed. '
                'Metric units as in the tables above (mm, deg, %).\n\n' + table
                + f'\n\nProduced by `{command}`.\n', encoding='utf-8')
        out = assemble(docs)
        print(f'experiment: {len(ctx.cache)} batch cases, {time.monotonic() - total:.1f} s wall; '
              f'wrote {out}')
    except (ReportError, SimError, ControllerError) as e:
        print(f'experiment: {e}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
