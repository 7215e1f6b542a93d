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
import os
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Optional, Sequence

import numpy as np

from boom_roll_common.damper import RATE_MAX_NS_M, RATE_MIN_NS_M
from boom_roll_controller.errors import ControllerError
from boom_roll_controller.params import ControllerParams
from boom_roll_sim.errors import SimError
from boom_roll_sim.batch import Case, RunResult, run_batch

from boom_roll_study.report import plots
from boom_roll_study.report.analysis import group_table
from boom_roll_study.report.errors import ReportError
from boom_roll_study.report.events import peak_events
from boom_roll_study.report.render import Document
from boom_roll_study.report.tables import fmt, md_table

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


# --- machines and height metrics ----------------------------------------------------------

# The test machine as built (10 Hz GPS roll, 0.1 s old, rate differenced) and the study's
# recommended upgrade (100 Hz IMU, 0.01 s, measured rate): docs/model.md, Sensors.
MACHINES = {'GPS': '30m', 'IMU': '30m_imu'}
MACHINE_TEXT = {'GPS': 'GPS (`30m`, 10 Hz)', 'IMU': 'IMU (`30m_imu`, 100 Hz)'}

EXACT_R2 = 'exact_std_r2_height_m'
MEASURED_R2 = 'std_r2_height_m'
# Scenarios whose motion takes R2 out of the ultrasonic range at 0 A (about a quarter of the
# sine samples, 5-12 % on the step, the release and the ramp): the StDev of the in-range samples
# would hide the error, so R2 is the model's exact height there, as the study's 2D model
# measured it and as tests/sim/test_closed_loop_findings.py does. Elsewhere (wing raise,
# terrain: no dropouts, and the study's figures there are the machine's and the field's) R2 is
# the ultrasonic reading, out-of-range samples excluded and counted.
EXACT_PREFIXES = ('sine_', 'step_', 'release_', 'ramp')


def uses_exact_r2(scenario: str) -> bool:
    return scenario.startswith(EXACT_PREFIXES)


def r2_key(scenario: str) -> str:
    """The metrics key of StDev R2 this project reports for `scenario`."""
    return EXACT_R2 if uses_exact_r2(scenario) else MEASURED_R2


def r2_source(scenario: str) -> str:
    return ('exact (model truth, 100 Hz)' if uses_exact_r2(scenario)
            else 'measured (ultrasonic 20 Hz, out-of-range excluded)')


def exact_std_r2(result: RunResult) -> float:
    """Sample StDev (m) of the exact R2 height over the result's window; the same selection
    as tests/sim/test_closed_loop_findings.py. NaN without truth."""
    s = result.series
    if s.truth_t is None or s.truth_heights is None or 'R2' not in s.height_names:
        return math.nan
    t0, t1 = result.window
    w = (s.truth_t >= t0) & (s.truth_t <= t1)
    h = s.truth_heights[w, s.height_names.index('R2')]
    return float(np.std(h, ddof=1)) if h.size > 1 else math.nan


def with_exact_r2(result: RunResult) -> RunResult:
    return replace(result, metrics={**result.metrics, EXACT_R2: exact_std_r2(result)})


# --- controller settings of the study ------------------------------------------------------

CONSTANT = ControllerParams(style='constant', default_current=0.0)
CONSTANT_2A = ControllerParams(style='constant', default_current=2.0)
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
        """run_batch on the cases not run before in this process (experiments share cases);
        the exact heights are recorded only for the scenarios whose R2 is reported exact."""
        todo = list(dict.fromkeys(c for c in cases if c not in self.cache))
        for truth in (True, False):
            part = [c for c in todo if uses_exact_r2(c.scenario) == truth]
            if part:
                for c, r in zip(part, run_batch(part, progress=self.progress, truth=truth)):
                    self.cache[c] = with_exact_r2(r)
        return [self.cache[c] for c in cases]

    def seeds(self) -> range:
        return range(self.replicates)

    def png(self, name: str) -> tuple[Path, str]:
        """(file path, path relative to docs/) of a figure."""
        self.results_dir.mkdir(parents=True, exist_ok=True)
        return self.results_dir / name, f'{self.results_dir.name}/{name}'

    def graph_case(self, exp: str, case: Case) -> None:
        """With --with-graph: run `case` through the bench's node graph and keep batch vs graph."""
        if self.with_graph:
            self.graph_rows.extend(graph_rows(exp, self.run([case])[0]))


def mean_of(results: Sequence[RunResult], key: str) -> float:
    v = np.array([r.metrics.get(key, math.nan) for r in results], dtype=float)
    return float(np.nanmean(v)) if np.any(np.isfinite(v)) else math.nan


def change(new: float, base: float) -> float:
    """Relative change (fraction); NaN when undefined."""
    return (new - base) / base if base and math.isfinite(base) and math.isfinite(new) else math.nan


def pct(new: float, base: float) -> str:
    c = change(new, base)
    return 'n/a' if math.isnan(c) else f'{c * 100:+.0f} %'


def mm(v: float) -> str:
    return fmt(MEASURED_R2, v)


def _shown(key: str) -> str:
    # the exact R2 is shown in the units of the measured one
    return MEASURED_R2 if key == EXACT_R2 else key


def compare(groups: dict[str, list[RunResult]], key: str) -> Any:
    t = group_table({g: [r.metrics for r in rs] for g, rs in groups.items()}, (key,))
    return t.comparisons.get(key)


def ci_text(groups: dict[str, list[RunResult]], key: str) -> dict[str, str]:
    c = compare(groups, key)
    out = {g: 'n/a' for g in groups}
    if c:
        k = _shown(key)
        for s in c.summaries:
            out[s.name] = (f'{fmt(k, s.mean)} +- {fmt(k, s.sigma)} '
                           f'[{fmt(k, s.ci_low)}, {fmt(k, s.ci_high)}] {c.letters[s.name]}'
                           if s.n > 1 else fmt(k, s.mean))
    return out


def dropout_note(results: Sequence[RunResult]) -> str:
    """How many of the runs whose R2 is the measured one lost R2 samples out of range."""
    measured = [r for r in results if not uses_exact_r2(r.case.scenario)]
    lost = [r for r in measured if r.metrics.get('r2_dropouts', 0.0) > 0]
    if not measured:
        return ''
    if not lost:
        return f' No R2 dropouts in the {len(measured)} runs with measured R2.'
    return (f' R2 out of range in {len(lost)} of the {len(measured)} runs with measured R2 '
            f'(up to {max(r.metrics["r2_dropouts"] for r in lost):.0f} samples, excluded).')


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
    key = r2_key('wing_raise')
    base = mean_of(groups[f'{rates[0]:g}'], key)
    ci = ci_text(groups, key)
    rows = [[n, f'{applied[n]:g}', ci[n], pct(mean_of(g, key), base),
             fmt('trigger_duty_cycle', mean_of(g, 'trigger_duty_cycle'))]
            for n, g in groups.items()]
    doc.para('Wing trigger alone (hold 0.5 s, ramp 0.5 s, default 0 A = 5 kN*s/m) during the '
             f'stationary wing raise (`wing_raise`, 6 s), machine {MACHINE_TEXT["GPS"]} (the '
             f'chassis sensor plays no part in a wing trigger), {ctx.replicates} sensor-noise seeds '
             f'per rate. R2: {r2_source("wing_raise")}.'
             + dropout_note([r for g in groups.values() for r in g]) + ' The MR damper table spans '
             '5-123 kN*s/m: a requested 0 runs at the passive 5 kN*s/m and 175 at the 123 kN*s/m '
             'maximum of the MR set at 2.0 A (the simulator takes currents and has no ideal-damper '
             'override), so the last row is NOT the study\'s 175 kN*s/m point.')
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
    if cut_top > 50:
        verdict = ('Agrees: the cut is more than half even though the 123 kN*s/m maximum of the '
                   'MR set stops short of the study\'s 175 kN*s/m.')
    elif cut_top > 45:
        verdict = (f'About half ({cut_top:.0f} %), not more than half: close to the study, and '
                   'the highest rate here is the MR set\'s 123 kN*s/m maximum, not the study\'s '
                   '175 kN*s/m ideal damper, which would cut further.')
    else:
        verdict = (f'Does not agree: {cut_top:.0f} % against the study\'s more than half (at the '
                   '123 kN*s/m maximum instead of 175 kN*s/m).')
    verdict += (f' Diminishing returns above 88 kN*s/m are reproduced ({share88:.0f} % of the '
                'cut is reached there).' if share88 > 75 else
                f' The gain above 88 kN*s/m is not small here ({share88:.0f} % of the cut is '
                'reached at 88): the calibrated boom still profits from damping beyond it.')
    doc.para(verdict + f' At 0 A the model gives {mm(base)} mm against the machine\'s 115 mm '
             '(the calibration target, docs/model.md).')
    path, rel = ctx.png('exp1_wing_trigger.png')
    plots.lines(path, [applied[n] for n in names], {'StDev R2': [mean_of(groups[n], key) * 1e3
                                                                 for n in names]},
                'applied wing triggered rate [kN*s/m]', 'StDev R2 [mm]', 'Wing trigger: wing raise')
    doc.image(rel, 'StDev R2 vs wing triggered rate')
    ctx.graph_case('1', Case('wing_raise', wing_rate(88.0)[0], seed=0))


def exp2(ctx: Context, doc: Document) -> None:
    dur = 10.0 if ctx.quick else None
    scen = 'sine_3.5deg_4s'
    key = r2_key(scen)
    settings = {'constant 0 A': CONSTANT, 'constant 2 A': CONSTANT_2A,
                **{f'style {s}': chassis_style(s) for s in '23456'},
                'style 5 ramp 0.1 s': chassis_style('5', 0.5, 0.1)}
    study = {'constant 0 A': 'baseline', 'style 5': 'about -50 %, best of 2-6',
             'constant 2 A': '-', 'style 5 ramp 0.1 s': '-'}
    groups = {(m, n): ctx.run([Case(scen, p, seed=s, duration=dur, machine=mach)
                               for s in ctx.seeds()])
              for m, mach in MACHINES.items() for n, p in settings.items()}
    doc.para(f'`{scen}` ({dur or 30:g} s), chassis trigger 123 kN*s/m (2.0 A) over the default '
             f'0 A, hold 0.5 s, ramp 0.5 s, no dead band, ma5 filter; {ctx.replicates} sensor-noise '
             'seeds per cell (the sine is deterministic). Both sensor set-ups side by side: '
             f'{MACHINE_TEXT["GPS"]} and {MACHINE_TEXT["IMU"]}. StDev R2: {r2_source(scen)} '
             '(about a quarter of the ultrasonic samples are out of range at 0 A); letters: '
             'Tukey HSD within each machine.')
    cuts: dict[str, dict[str, float]] = {}
    cells: dict[str, dict[str, str]] = {}
    for m in MACHINES:
        g = {n: groups[(m, n)] for n in settings}
        base = mean_of(g['constant 0 A'], key)
        ci = ci_text(g, key)
        cuts[m] = {n: change(mean_of(rs, key), base) for n, rs in g.items()}
        cells[m] = {n: f'{ci[n]} ({pct(mean_of(rs, key), base)}, '
                       f'{fmt("trigger_duty_cycle", mean_of(rs, "trigger_duty_cycle"))} %)'
                    for n, rs in g.items()}
    rows = [[n] + [cells[m][n] for m in MACHINES] + [study.get(n, 'worse than 5')]
            for n in settings]
    doc.table(['setting'] + [f'{MACHINE_TEXT[m]}: exact StDev R2 [mm] mean +- sigma [CI] letters '
                             '(vs 0 A, duty)' for m in MACHINES] + ['study (simulation)'], rows)
    styles = [f'style {s}' for s in '23456']
    lines = []
    for m in MACHINES:
        c = compare({n: groups[(m, n)] for n in settings}, key)
        same = [n for n in settings if n != 'style 5' and c is not None
                and set(c.letters.get(n, '')) & set(c.letters.get('style 5', ''))]
        best = min(styles, key=lambda n: mean_of(groups[(m, n)], key))
        c5 = cuts[m]['style 5'] * 100
        duty5 = mean_of(groups[(m, 'style 5')], 'trigger_duty_cycle') * 100
        c2a = cuts[m]['constant 2 A'] * 100
        ok = c5 <= -40 and best == 'style 5'
        lines.append(f'{MACHINE_TEXT[m]}: style 5 {c5:+.0f} % (study about -50 %), duty {duty5:.0f} %, '
                     f'constant 2 A {c2a:+.0f} %; best of styles 2-6: {best}. '
                     + ('Agrees with the study on the order (best by the mean, and a cut of at least '
                        '40 % against the study\'s about 50 %).' if ok else
                        'Does not agree with the study' + (' on the best style' if c5 <= -40 else '')
                        + '.')
                     + (f' Tukey HSD does not separate style 5 from {", ".join(same)} (shared '
                        'letter).' if same else ' Tukey HSD separates style 5 from every other row.'))
    fast = {m: (cuts[m]['style 5 ramp 0.1 s'] * 100,
                mean_of(groups[(m, 'style 5 ramp 0.1 s')], 'trigger_duty_cycle') * 100) for m in MACHINES}
    lines.append('With the field\'s ramp 0.1 s (last row): '
                 + ', '.join(f'{m} {fast[m][0]:+.0f} % at {fast[m][1]:.0f} % duty' for m in MACHINES)
                 + '.')
    doc.para(' '.join(lines))
    doc.para('Why they differ (docs/model.md, sine investigation): on the GPS machine the chassis '
             'roll rate reaches the controller through a 10 Hz, 0.1 s old GPS angle differenced '
             'through MA5 (0.58 s lag, measured there by cross-correlation) while the boom\'s '
             'relative rate comes from the 100 Hz pot (0.04 s), so "boom rate to ground exceeds '
             'chassis rate" holds nearly all the time: style 5 fires almost continuously and is '
             'a stiff damper (compare it with constant 2 A and style 4). With the IMU both rates '
             'have about the same lag and the event is the study\'s own; with hold 0.5 + ramp 0.5 s '
             '(a quarter period) the damper still stays raised most of the time, so style 5 is '
             'only a little better than the stiff damper, while with the 0.1 s ramp it brakes the '
             'overshoot and lets go (lower duty, larger cut): the study\'s mechanism, and the '
             'reason the study recommends an IMU. The study\'s -50 % was measured on its model\'s states; '
             'here the +-2.5 deg stops are hit every cycle at 0 A (the overshoot style 5 '
             'catches), so the 0 A baseline is large and a stiff damper already cuts a lot.')
    path, rel = ctx.png('exp2_styles.png')
    names = list(settings)
    vals = {m: [mean_of(groups[(m, n)], key) * 1e3 for n in names] for m in MACHINES}
    plots.lines(path, list(range(len(names))), {MACHINE_TEXT[m]: vals[m] for m in MACHINES},
                'setting: ' + ', '.join(f'{i}={n.replace("constant ", "c")}' for i, n in enumerate(names)),
                'exact StDev R2 [mm]', f'{scen}: GPS vs IMU')
    doc.image(rel, 'exact StDev R2 per trigger style, GPS and IMU')
    ctx.graph_case('2', Case(scen, STYLE5_SIM, seed=0, duration=dur, machine=MACHINES['IMU']))


def exp3(ctx: Context, doc: Document) -> None:
    amps, periods = ((3.5,), (4.0,)) if ctx.quick else ((1.0, 2.0, 3.5), (2.0, 3.0, 4.0, 5.0))
    dur = 10.0 if ctx.quick else None
    settings = {'constant': CONSTANT, 'hold 0.5 ramp 0.5': chassis_style('5', 0.5, 0.5),
                'hold 0.5 ramp 0.1': chassis_style('5', 0.5, 0.1),
                'hold 0.1 ramp 0.1': chassis_style('5', 0.1, 0.1)}
    scen = [f'sine_{a:g}deg_{p:g}s' for a in amps for p in periods]
    key = r2_key(scen[0])
    cases = {(m, s, n): Case(s, prm, seed=0, duration=dur, machine=mach)
             for m, mach in MACHINES.items() for s in scen for n, prm in settings.items()}
    res = dict(zip(cases, ctx.run(list(cases.values()))))
    doc.para(f'Style 5, 123 kN*s/m triggered over 0 A, three (hold, ramp) timings against '
             f'constant 0 A, over amplitude x period ({dur or 30:g} s runs, seed 0), on both '
             f'machines. Cells: StDev R2 [mm], {r2_source(scen[0])} (change vs constant, trigger '
             'duty). The study gives this table for its model; DOMAIN.md keeps only its '
             'conclusion (style 5 best, about -50 % at 3.5 deg / 4 s with hold 0.5 / ramp 0.5), so '
             'no per-cell study figure is quoted here.')
    summary = []
    for m in MACHINES:
        rows = []
        for s in scen:
            base = res[(m, s, 'constant')].metrics[key]
            rows.append([s] + [mm(res[(m, s, n)].metrics[key]) + (
                '' if n == 'constant' else
                f' ({pct(res[(m, s, n)].metrics[key], base)}, '
                f'{fmt("trigger_duty_cycle", res[(m, s, n)].metrics["trigger_duty_cycle"])} %)')
                for n in settings])
        doc.heading(MACHINE_TEXT[m], 3)
        doc.table(['scenario'] + list(settings), rows)
        cuts = {n: float(np.mean([change(res[(m, s, n)].metrics[key],
                                         res[(m, s, 'constant')].metrics[key]) * 100 for s in scen]))
                for n in settings if n != 'constant'}
        better = {n: sum(res[(m, s, n)].metrics[key] < res[(m, s, 'constant')].metrics[key]
                         for s in scen) for n in cuts}
        best = min(cuts, key=cuts.get)  # type: ignore[arg-type]
        doc.para('Mean change vs constant over the grid: '
                 + ', '.join(f'{n} {v:+.0f} % (lower in {better[n]} of {len(scen)})'
                             for n, v in cuts.items()) + f'; lowest mean change: {best}.')
        summary.append((m, cuts, better))
        path, rel = ctx.png(f'exp3_timing_{m.lower()}.png')
        plots.lines(path, list(range(len(scen))),
                    {n: [res[(m, s, n)].metrics[key] * 1e3 for s in scen] for n in settings},
                    'case: ' + ', '.join(f'{i}={s[5:]}' for i, s in enumerate(scen))[:120],
                    'exact StDev R2 [mm]', f'Style 5 timing, {MACHINE_TEXT[m]}')
        doc.image(rel, f'StDev R2 per timing and sinusoid, {m}')
    worse = {m: [s for s in scen if res[(m, s, 'hold 0.5 ramp 0.1')].metrics[key]
                 > res[(m, s, 'constant')].metrics[key]] for m in MACHINES}
    duty = {m: [res[(m, s, n)].metrics['trigger_duty_cycle'] * 100 for s in scen
                for n in settings if n != 'constant'] for m in MACHINES}
    doc.para('Reading: style 5 with hold 0.5 / ramp 0.1 raises the error against constant 0 A on '
             + '; '.join(f'{m}: {", ".join(x[5:] for x in worse[m]) or "none"}' for m in MACHINES)
             + ' (the small or fast sines, where added damping couples the boom to the chassis), '
             'and lowers it on the rest (large roll, long periods). Trigger duty over the grid: '
             + ', '.join(f'{m} {min(duty[m]):.0f}-{max(duty[m]):.0f} %' for m in MACHINES)
             + '. On the GPS machine the trigger fires nearly all the time whatever the timing, so '
             'the timings hardly differ (a stiff damper); with the IMU it releases, and the timing '
             'matters. The study reports style 5 as best at 3.5 deg / 4 s; where it pays off here '
             'matches the study\'s field conclusion that variable damping pays off only in large '
             'chassis roll events.')
    ctx.graph_case('3', Case(scen[-1], chassis_style('5', 0.5, 0.1), seed=0, duration=dur,
                             machine=MACHINES['GPS']))


def exp4(ctx: Context, doc: Document) -> None:
    currents = (0.0, 1.0) if ctx.quick else (0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0)
    tdur = 10.0 if ctx.quick else None
    for scen, dur, study in (('wing_raise', None, 'StDev R2 at 0 A: 99 mm MR set vs 107 mm '
                              'production dampers (no significant difference); the real machine '
                              '115 mm (mean of 15 raises)'),
                             ('terrain_medium', tdur, 'StDev R2 at 0 A: 234 mm MR set vs 233 mm '
                              'production; in the field a stiffer damper made height error worse; '
                              'medium terrain severity (StDev chassis roll rate) 0.94 deg/s, boom '
                              'roll rate 0.42 deg/s')):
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
        plots.bars(path, [s.name for s in c.summaries], [s.mean for s in c.summaries], _shown(key),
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
                     'The boom rate is the known shortfall of the terrain model (docs/model.md, '
                     'Terrain severity): with the chassis at the field\'s severity the model\'s '
                     'boom is isolated above its 0.136 Hz mode and rolls relative to the chassis '
                     '2-3x as much as the field boom, and the production height control, which '
                     'moves the wings and so rolls the boom, adds error in this model. Damping '
                     'removes that excess relative motion here, which is the likely reason the '
                     'model gains from damping where the field lost (an explanation, not a test: '
                     'the field boom already followed the chassis about half-way, leaving less to '
                     'gain and the coupling to dominate). Terrain results for the boom\'s own '
                     'motion are pessimistic until that shortfall is resolved.')
    ctx.graph_case('4', Case('wing_raise', ControllerParams(style='constant', default_current=1.0), seed=0))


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
        ch = (f'{(abs(s.boom_angle_to_ground) - abs(c.boom_angle_to_ground)) / abs(c.boom_angle_to_ground) * 100:+.0f} %'
              if c and s else 'n/a')
        rows.append([str(i + 1), cell(c), cell(s), ch])
    doc.table(['event', names[0], names[1], 'change of abs peak'], rows)


def _last_excursion(r: RunResult, threshold_deg: float = 0.25) -> float:
    """Time (s) of the last filtered boom angle to ground beyond the threshold."""
    ev = peak_events(r.series, r.window, threshold=math.radians(threshold_deg))
    return ev[-1].t if ev else math.nan


def exp5(ctx: Context, doc: Document) -> None:
    settings = {'constant': CONSTANT, 'style 5 (field)': STYLE5_FIELD}
    res = {(m, n): ctx.run([Case('ramp', p, seed=0, machine=mach)])[0]
           for m, mach in MACHINES.items() for n, p in settings.items()}
    doc.para('`ramp` (0.45 m, 10 deg, one side at 16 km/h; the ground under the boom is level, so '
             'the metric is the boom angle to ground, as in the study). Style 5 field version: '
             '123 kN*s/m, hold 0.5 s, ramp 0.1 s, dead band 0.5 deg/s, against constant 0 A, on '
             'both machines. Events: each excursion of the filtered boom angle to ground (the '
             'study\'s filters on the machine\'s chassis roll + pot) beyond 0.25 deg, its extreme '
             '[deg], with the filtered chassis roll at that instant; paired in time order. The '
             'ultrasonics go out of range here, so the StDev R2 column is the exact height.')
    for m in MACHINES:
        doc.heading(MACHINE_TEXT[m], 3)
        _ramp_events_table(doc, {n: res[(m, n)] for n in settings})
    mrows = [[MACHINE_TEXT[m], n,
              fmt('max_abs_boom_angle_to_ground_rad', r.metrics['max_abs_boom_angle_to_ground_rad']),
              fmt('std_boom_angle_to_ground_rad', r.metrics['std_boom_angle_to_ground_rad']),
              fmt('std_boom_angle_to_ground_rad', r.metrics.get('truth_std_boom_angle_to_ground_rad', math.nan)),
              f'{np.nanmax(np.abs(r.series.chassis_roll)) * DEG:.2f}', mm(r.metrics[EXACT_R2]),
              f'{_last_excursion(r):.1f}', fmt('trigger_duty_cycle', r.metrics['trigger_duty_cycle'])]
             for (m, n), r in res.items()]
    doc.table(['machine', 'setting', 'max abs boom angle to ground [deg]',
               'StDev boom angle to ground [deg]', 'same, exact [deg]', 'max abs chassis roll [deg]',
               'exact StDev R2 [mm]', 'last excursion > 0.25 deg [s]', 'duty [%]'], mrows)
    c = {m: res[(m, 'constant')].metrics['std_boom_angle_to_ground_rad'] for m in MACHINES}
    s5 = {m: res[(m, 'style 5 (field)')].metrics['std_boom_angle_to_ground_rad'] for m in MACHINES}
    last = {m: (_last_excursion(res[(m, 'constant')]), _last_excursion(res[(m, 'style 5 (field)')]))
            for m in MACHINES}
    doc.para('Style 5 (field) vs constant: last excursion beyond 0.25 deg at '
             + ', '.join(f'{m} {b:.1f} s vs {a:.1f} s' for m, (a, b) in last.items())
             + ' (times from the start of the run), StDev boom angle to ground '
             + ', '.join(f'{m} {pct(s5[m], c[m])}' for m in MACHINES)
             + ', largest excursion '
             + ', '.join(f'{m} {pct(res[(m, "style 5 (field)")].metrics[k], res[(m, "constant")].metrics[k])}'
                         for m in MACHINES for k in ('max_abs_boom_angle_to_ground_rad',))
             + '. It ends the oscillation after the ramp sooner and cuts the later peaks most '
             '(event table), while the whole-run StDev, which the large excursion on the ramp '
             f'dominates, hardly moves. Study: about 8 deg chassis roll (here '
             f'{np.nanmax(np.abs(res[("GPS", "constant")].series.chassis_roll)) * DEG:.1f} deg) and '
             'about 6 s of boom oscillation after the ramp (here: the last excursion column). DOMAIN.md does not keep the study\'s per-event '
             'percentages, so none are quoted.')
    for m in MACHINES:
        path, rel = ctx.png(f'exp5_ramp_{m.lower()}.png')
        r = res[(m, 'style 5 (field)')]
        plots.run_timeseries(path, r.series, r.window, title=f'ramp, style 5 (field), {m}')
        doc.image(rel, f'ramp time series, style 5, {m}')
    path, rel = ctx.png('exp5_ramp_constant.png')
    r = res[('GPS', 'constant')]
    plots.run_timeseries(path, r.series, r.window, title='ramp, constant 0 A')
    doc.image(rel, 'ramp time series, constant')
    ctx.graph_case('5', Case('ramp', STYLE5_FIELD, seed=0, machine=MACHINES['IMU']))


def exp6(ctx: Context, doc: Document) -> None:
    dur = 10.0 if ctx.quick else None
    scen: list[tuple[str, Optional[float], int]] = [('wing_raise', None, ctx.replicates),
                                                   ('sine_3.5deg_4s', dur, 1), ('ramp', None, 1)]
    if not ctx.quick:
        scen += [(f'sine_{a:g}deg_{p:g}s', None, 1) for a in (1.0, 2.0) for p in (2.0, 4.0)]
        scen += [('step_5deg', None, 1), ('release_5deg', None, 1),
                 ('terrain_medium', None, ctx.replicates)]
    settings = {'constant': CONSTANT, 'style 5': STYLE5_SIM, 'skyhook': SKYHOOK}
    cases = {(s, m, k, i): Case(s, p, seed=i, duration=d, machine=mach)
             for s, d, n in scen for m, mach in MACHINES.items()
             for k, p in settings.items() for i in range(n)}
    out = dict(zip(cases, ctx.run(list(cases.values()))))
    rows = []
    for s, d, n in scen:
        key = r2_key(s)
        for m in MACHINES:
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
    doc.para('Cells: StDev R2 [mm] / StDev boom angle to ground [deg] (change vs constant 0 A). '
             'R2 column: exact (model truth) where the ultrasonics go out of range (sines, step, '
             'release, ramp), else measured (out-of-range excluded).'
             + dropout_note(list(out.values())) + ' Style 5: 123 kN*s/m, hold 0.5 s, ramp 0.5 s. '
             'Skyhook: continuous clipped, gain 60 kN*s/m between 5 and 123 kN*s/m '
             f'(config/controller_skyhook.yaml). Replicated scenarios use {ctx.replicates} seeds '
             '(mean shown). The study did not test skyhook: there is no study figure for this '
             'table.')
    doc.table(['scenario', 'machine', 'R2', *settings, 'style 5 duty [%]'], rows)
    duty = {m: [mean_of([out[(s, m, 'style 5', i)] for i in range(n)], 'trigger_duty_cycle') * 100
                for s, _, n in scen] for m in MACHINES}
    doc.para('Style 5 duty (hold 0.5 / ramp 0.5, no dead band) over these scenarios: '
             + ', '.join(f'{m} {min(duty[m]):.0f}-{max(duty[m]):.0f} %' for m in MACHINES)
             + ': with this long hold and ramp and no dead band it is close to a stiff damper on '
             'both machines: it lowers the error where stiff damping does (wing raise, the '
             'large sines, terrain) and raises it on the small fast sines. Skyhook uses the controller\'s own '
             'estimate of the boom\'s absolute rate: on the GPS machine that estimate carries the '
             'GPS chain\'s lag, so the GPS rows are the law distorted by the lag (docs/model.md: '
             'the continuous law on exact signals gives about -21 % on the 3.5 deg / 4 s sine, as '
             'the IMU run here does); the IMU rows are the law as designed.')
    ctx.graph_case('6', Case('sine_3.5deg_4s', SKYHOOK, seed=0, duration=dur, machine=MACHINES['GPS']))


RUNNERS: dict[str, Callable[[Context, Document], None]] = {
    '1': exp1, '2': exp2, '3': exp3, '4': exp4, '5': exp5, '6': exp6}
TITLES = {'1': 'Experiment 1: wing trigger rate', '2': 'Experiment 2: trigger styles',
          '3': 'Experiment 3: style 5 timing', '4': 'Experiment 4: constant current',
          '5': 'Experiment 5: ramp overshoot events', '6': 'Experiment 6: skyhook vs style 5 vs constant'}


# --- node graph check ---------------------------------------------------------------------

GRAPH_KEYS = ('std_r2_height_m', 'std_boom_roll_rad', 'std_boom_roll_rate_rad_s',
              'std_chassis_roll_rate_rad_s', 'trigger_duty_cycle', 'mean_current_a')


def graph_rows(exp: str, batch: RunResult) -> list[list[str]]:
    """Run the batch result's case through the bench's node graph (sim node + controller node,
    lock-step on sim time) and compare the measured metrics: rows of the batch vs graph table.
    The graph records no exact heights, so the compared R2 is the measured one."""
    from boom_roll_bringup.bench import BenchConfig, run_bench

    case = batch.case
    config = BenchConfig(scenario=case.scenario, style=case.controller.style,
                         params=case.controller, seed=case.seed, machine=case.machine,
                         duration=case.duration)
    started = time.monotonic()
    graph = run_bench(config)
    wall = time.monotonic() - started
    rows = []
    for k in GRAPH_KEYS:
        b, g = batch.metrics.get(k, math.nan), graph.metrics.get(k, math.nan)
        rel = abs(g - b) / abs(b) if b else abs(g - b)
        rows.append([exp, case.scenario, case.machine, case.controller.style, k, fmt(k, b),
                     fmt(k, g), f'{rel:.1e}', f'{wall:.1f}'])
    nb, ng = batch.series.command_t.size, graph.series.command_t.size
    rows.append([exp, case.scenario, case.machine, case.controller.style, 'damper commands',
                 str(nb), str(ng), f'{abs(ng - nb) / nb:.1e}' if nb else 'n/a', f'{wall:.1f}'])
    return rows


def graph_summary(rows: Sequence[Sequence[str]]) -> str:
    """What the batch vs graph rows show, in words, from the rows themselves."""
    metric_rows = [r for r in rows if r[4] != 'damper commands']
    off = [r for r in metric_rows if float(r[7]) > 1e-9]
    cases = len({tuple(r[:4]) for r in rows})
    if not off:
        return f'All {len(metric_rows)} metrics of the {cases} cases agree to 1e-9.'
    keys = sorted({r[4] for r in off})
    extra = [r for r in rows if r[4] == 'damper commands' and r[5] != r[6]]
    return (f'{len(metric_rows) - len(off)} of {len(metric_rows)} metrics of the {cases} cases '
            f'agree to 1e-9; {", ".join(keys)} in {len(off)} case(s) by up to '
            f'{max(float(r[7]) for r in off):.1e} relative. '
            + (f'In {len(extra)} case(s) the graph\'s command stream has more messages than the '
               'batch (the controller node also publishes at once on a state change, see '
               'metrics.study_metrics); the trigger duty is time-weighted over that stream, the '
               'likely source of its small differences, while the applied current '
               '(mean_current_a) and the plant response (R2, boom and chassis roll) agree.' if extra else ''))


# --- documents ----------------------------------------------------------------------------

HEADER = """# Results: the study's simulation experiments

Generated by `experiment` (boom_roll_study.experiments) on the batch simulator
(`boom_roll_sim.batch.run_batch`: the controller core in lock-step with the 30 m machine model).
Every number of ours below comes from the command named at the end of its section; re-running
it regenerates this file from the sections in docs/results/. The study's figures
(../shared/DOMAIN.md, the thesis) are given beside ours where DOMAIN.md has them; where it does
not, the section says so. Figures quoted from docs/model.md (the model's own investigations)
are marked as such. Where we disagree, the section says why as far as we know it.

Two sensor set-ups, side by side where the chassis trigger depends on them (experiments 2, 3,
5, 6): **GPS** = machine `30m`, the test machine as built (chassis roll from a 10 Hz GPS, 0.1 s
old, rate differenced through the study's MA5 filters); **IMU** = machine `30m_imu`, the
study's recommended upgrade (100 Hz IMU, 0.01 s, measured roll rate). Experiments 1 and 4
(wing trigger, constant current: no chassis signal used) run on `30m`.

StDev R2 is the model's **exact** R2 height (100 Hz truth, as the study's model measured it and
as tests/sim/test_closed_loop_findings.py does) on the sines, the step, the release and the ramp, where
the ultrasonic goes out of range for part of the samples at 0 A and the in-range StDev would
hide the error; elsewhere (wing raise, terrain) it is the **measured**
ultrasonic R2 (20 Hz, out-of-range samples excluded and counted). Each table says which.
`experiment all --with-graph` adds a last section: one case per experiment run again through
the full node graph (the bench), batch vs graph.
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
            header = ['exp', 'scenario', 'machine', 'style', 'metric', 'batch', 'graph',
                      'abs rel. difference', 'graph wall [s]']
            table = md_table(header, ctx.graph_rows)
            print(table)
            (ctx.results_dir / 'expgraph.md').write_text(
                '## Batch simulator vs the full node graph\n\nOne case per experiment run '
                'again through the bench (`boom_roll_bringup.bench.run_bench`: sim node, '
                'controller node, lock-step on sim time) with the same parameters, machine and '
                'seed. Measured metrics (the graph records no exact heights): R2 is the '
                'ultrasonic one, out-of-range excluded. Units: mm, deg, deg/s, %, A.\n\n' + table
                + '\n\n' + graph_summary(ctx.graph_rows)
                + f'\n\nProduced by `{command}`.\n', encoding='utf-8')
        elif opts.name == 'all':
            # a graph section from an earlier run would not be this run's
            (ctx.results_dir / 'expgraph.md').unlink(missing_ok=True)
        out = assemble(docs)
        print(f'experiment: {len(ctx.cache)} batch cases, {time.monotonic() - total:.1f} s wall '
              f'({os.cpu_count()} cores); wrote {out}')
    except (ReportError, SimError, ControllerError) as e:
        print(f'experiment: {e}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
