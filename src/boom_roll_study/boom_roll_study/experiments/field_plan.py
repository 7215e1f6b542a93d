"""`experiment field-plan`: how many field passes per arm a controller preset needs against
constant damping to show its predicted change of StDev R2 on a terrain class.

    experiment field-plan [--presets estimated,style5_field] [--terrains mild,medium,aggressive]
                          [--machine 30m,30m_terrain,30m_wing] [--baseline-current 0] [--seeds 8]
                          [--spread MM] [--passes 4] [--alpha 0.05] [--power 0.8]

For each preset and terrain the model runs `--seeds` passes of each arm (terrain
realisations and sensor noise by seed, height control on, the ultrasonic StDev R2 as the field
measures it). The predicted change is the difference of the arms' means; the pass-to-pass
spread is the pooled sample standard deviation of the arms' passes, or `--spread` (a measured
one, mm). From them: the passes per arm a two-sided two-sample t-test needs at `--alpha` to
reach `--power` (experiments.power: noncentral t), the power of `--passes` passes, and the
smallest change `--passes` passes detect.

`--machine` takes several plants (the bracket's): one table per plant, then one row per preset
and terrain over them: the range of the predicted change, the most passes any plant needs and
the least power `--passes` passes have on any. A preset named `estimated` runs with the
estimator's plant constants and chassis latency of each plant's machine file (as the generated
controller_estimated_<machine>.yaml do).
"""
from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats

from boom_roll_controller.errors import ControllerError
from boom_roll_controller.params import ControllerParams, load_params_file
from boom_roll_controller.presets import config_file as preset_file
from boom_roll_sim.batch import Case, run_batch
from boom_roll_sim.errors import SimError
from boom_roll_sim.estimator_plant import chassis_latency, estimator_plant
from boom_roll_sim.machine import load_machine
from boom_roll_study.experiments.common import MEASURED_R2
from boom_roll_study.experiments.power import PowerError, detectable_effect, passes_needed, power
from boom_roll_study.report.tables import md_table

TERRAINS = ('mild', 'medium', 'aggressive')
HEAD = ('preset', 'terrain', 'constant [mm]', 'preset [mm]', 'predicted change',
        'pass-to-pass SD [mm]', 'effect d', 'passes per arm needed (SD 95 % CI)', 'power of N',
        'smallest change N detect', 'N could show it')


@dataclass(frozen=True)
class Plan:
    """One preset against constant damping on one terrain; StDev R2 in m."""

    baseline_mean: float
    preset_mean: float
    spread: float       # pass-to-pass standard deviation of StDev R2 (m)
    spread_source: str  # 'model, k seeds' or 'measured'
    spread_df: int      # degrees of freedom of the model's spread (0: a measured one)
    passes: int         # N, the passes per arm the plan is judged for
    needed: int | None  # passes per arm for the power target; None: never
    needed_range: tuple[int | None, int | None]  # at the spread's 95 % confidence bounds
    power_at_n: float
    detectable: float   # the smallest change N passes detect (m)

    @property
    def change(self) -> float:
        return self.preset_mean - self.baseline_mean

    @property
    def effect(self) -> float:
        return abs(self.change) / self.spread

    @property
    def shows(self) -> bool:
        return abs(self.change) >= self.detectable


def pooled_sd(a: Sequence[float], b: Sequence[float]) -> float:
    """Pooled sample standard deviation (ddof 1 in each arm) of two arms."""
    if len(a) < 2 or len(b) < 2:
        raise PowerError(f'the spread needs at least 2 passes per arm (got {len(a)}, {len(b)})')
    va, vb = np.var(a, ddof=1), np.var(b, ddof=1)
    return float(math.sqrt(((len(a) - 1) * va + (len(b) - 1) * vb) / (len(a) + len(b) - 2)))


def make_plan(baseline: Sequence[float], preset: Sequence[float], spread: float | None,
              passes: int, alpha: float, target: float) -> Plan:
    """The plan from the arms' per-pass StDev R2 (m); `spread` (m) replaces the model's."""
    sd = pooled_sd(baseline, preset) if spread is None else spread
    source = f'model, {len(baseline)} seeds' if spread is None else 'measured'
    if not (math.isfinite(sd) and sd > 0):
        raise PowerError(f'pass-to-pass spread = {sd!r} m: allowed a finite value > 0')
    df = len(baseline) + len(preset) - 2 if spread is None else 0
    change = abs(float(np.mean(preset)) - float(np.mean(baseline)))
    d = change / sd
    low, high = spread_bounds(sd, df) if df else (sd, sd)
    return Plan(float(np.mean(baseline)), float(np.mean(preset)), sd, source, df, passes,
                passes_needed(d, alpha, target),
                (passes_needed(change / low, alpha, target), passes_needed(change / high, alpha, target)),
                power(d, passes, alpha), detectable_effect(passes, alpha, target) * sd)


def spread_bounds(sd: float, df: int, level: float = 0.95) -> tuple[float, float]:
    """Two-sided confidence bounds of a standard deviation estimated with `df` degrees of
    freedom (chi-square): the model's seeds give the spread only this well."""
    q = (1.0 - level) / 2.0
    return (sd * math.sqrt(df / float(stats.chi2.ppf(1.0 - q, df))),
            sd * math.sqrt(df / float(stats.chi2.ppf(q, df))))


def preset_params(name: str) -> ControllerParams:
    """A controller preset by name (controller_<name>.yaml of the controller package) or file."""
    path = Path(name) if name.endswith(('.yaml', '.yml')) else preset_file(f'controller_{name}.yaml')
    return load_params_file(path)


def for_plant(name: str, p: ControllerParams, machine: str) -> ControllerParams:
    """The preset `name` on `machine`: the estimated preset with that plant's estimator
    constants and chassis latency; any other (or a file) as it is."""
    if name != 'estimated':
        return p
    return p.replace(**estimator_plant(machine), estimator_latency=chassis_latency(machine))


def r2_per_pass(params: Sequence[ControllerParams], terrain: str, machine: str,
                seeds: int, duration: float | None = None) -> list[list[float]]:
    """StDev R2 (m, ultrasonic) of every seed, per controller, on terrain_<terrain>."""
    cases = [Case(f'terrain_{terrain}', p, seed=s, machine=machine, duration=duration)
             for p in params for s in range(seeds)]
    res = run_batch(cases)
    v = [r.metrics[MEASURED_R2] for r in res]
    return [v[i * seeds:(i + 1) * seeds] for i in range(len(params))]


def row(preset: str, terrain: str, p: Plan) -> list[str]:
    base = p.baseline_mean
    return [preset, terrain, f'{base * 1e3:.0f}', f'{p.preset_mean * 1e3:.0f}',
            f'{p.change * 1e3:+.1f} mm ({p.change / base * 100:+.1f} %)',
            f'{p.spread * 1e3:.1f} ({p.spread_source})', f'{p.effect:.2f}',
            _needed(p.needed) + ('' if not p.spread_df else
                                 f' ({_needed(p.needed_range[0])}-{_needed(p.needed_range[1])})'),
            f'{p.power_at_n * 100:.0f} %',
            f'{p.detectable * 1e3:.0f} mm ({p.detectable / base * 100:.0f} %)',
            'yes' if p.shows else 'no']


def _needed(n: int | None) -> str:
    return 'never (no change)' if n is None else str(n)


def _names(text: str, what: str, allowed: Sequence[str] | None = None) -> list[str]:
    items = [x.strip() for x in text.split(',') if x.strip()]
    if not items:
        raise PowerError(f'--{what} {text!r}: give at least one name')
    bad = [x for x in items if allowed is not None and x not in allowed]
    if bad:
        raise PowerError(f'--{what}: unknown {", ".join(bad)}; allowed {", ".join(allowed or ())}')
    return items


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='experiment field-plan', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--presets', default='estimated', help='controller presets (names or '
                    'files), comma-separated')
    ap.add_argument('--terrains', default='mild,medium,aggressive', help=', '.join(TERRAINS))
    ap.add_argument('--machine', default='30m', help='machine names or files, comma-separated '
                    '(the plants of the bracket)')
    ap.add_argument('--baseline-current', type=float, default=0.0,
                    help='the constant-damping arm, A in [0, 2]')
    ap.add_argument('--seeds', type=int, default=8, help='model passes per arm, >= 2')
    ap.add_argument('--spread', type=float, default=None,
                    help='a measured pass-to-pass StDev of StDev R2, mm > 0 (instead of the model\'s)')
    ap.add_argument('--passes', type=int, default=4, help='N, passes per arm to judge (the study: 4)')
    ap.add_argument('--duration', type=float, default=None,
                    help='s per pass, > 0 (default the scenario\'s 60 s; shorter for tests)')
    ap.add_argument('--alpha', type=float, default=0.05)
    ap.add_argument('--power', type=float, default=0.8)
    return ap


def _validate(a: argparse.Namespace) -> None:
    if not 0.0 <= a.baseline_current <= 2.0:
        raise PowerError(f'--baseline-current {a.baseline_current:g}: allowed [0, 2] A')
    if a.seeds < 2:
        raise PowerError(f'--seeds {a.seeds}: allowed an integer >= 2')
    if a.passes < 2:
        raise PowerError(f'--passes {a.passes}: allowed an integer >= 2')
    if a.spread is not None and not (math.isfinite(a.spread) and a.spread > 0):
        raise PowerError(f'--spread {a.spread:g}: allowed a value > 0 mm')
    if a.duration is not None and not (math.isfinite(a.duration) and a.duration > 0):
        raise PowerError(f'--duration {a.duration:g}: allowed a value > 0 s')
    if not 0.0 < a.alpha < 1.0:
        raise PowerError(f'--alpha {a.alpha:g}: allowed (0, 1)')
    if not a.alpha < a.power < 1.0:
        raise PowerError(f'--power {a.power:g}: allowed ({a.alpha:g}, 1)')


OVER_HEAD = ('preset', 'terrain', 'predicted change over the plants', 'most passes per arm needed',
             'least power of N', 'N could show it on every plant')


def plans(a: argparse.Namespace, machine: str, presets: dict[str, ControllerParams],
          terrains: Sequence[str]) -> list[tuple[str, str, Plan]]:
    """(preset, terrain, plan) on one plant."""
    base = ControllerParams(style='constant', default_current=a.baseline_current)
    spread = None if a.spread is None else a.spread * 1e-3
    out = []
    for t in terrains:
        ctl = [base, *(for_plant(n, p, machine) for n, p in presets.items())]
        runs = r2_per_pass(ctl, t, machine, a.seeds, a.duration)
        out += [(name, t, make_plan(runs[0], arm, spread, a.passes, a.alpha, a.power))
                for name, arm in zip(presets, runs[1:])]
    return out


def over_plants(by_plant: dict[str, list[tuple[str, str, Plan]]]) -> list[list[str]]:
    """One row per preset and terrain over every plant: what the field test must be sized for."""
    rows = []
    first = next(iter(by_plant.values()))
    for i, (name, t, _) in enumerate(first):
        ps = [v[i][2] for v in by_plant.values()]
        ch = [100 * p.change / p.baseline_mean for p in ps]
        needed = [p.needed for p in ps]
        most = 'never (no change on some plant)' if None in needed else str(max(n for n in needed if n))
        rows.append([name, t, f'{min(ch):+.1f} to {max(ch):+.1f} %', most,
                     f'{100 * min(p.power_at_n for p in ps):.0f} %',
                     'yes' if all(p.shows for p in ps) else 'no'])
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    try:
        _validate(a)
        terrains = _names(a.terrains, 'terrains', TERRAINS)
        presets = {n: preset_params(n) for n in _names(a.presets, 'presets')}
        machines = _names(a.machine, 'machine')
        for m in machines:
            load_machine(m)
        by_plant = {m: plans(a, m, presets, terrains) for m in machines}
    except (PowerError, SimError, ControllerError) as e:
        print(f'experiment field-plan: {e}', file=sys.stderr)
        return 2
    for m, rows in by_plant.items():
        print(f'machine {m}, constant {a.baseline_current:g} A, N = {a.passes} passes per arm, '
              f'two-sided t-test alpha {a.alpha:g}, power {a.power:g}')
        print(md_table(list(HEAD), [row(n, t, p) for n, t, p in rows]) + '\n')
    if len(by_plant) > 1:
        print(f'over the {len(by_plant)} plants ({", ".join(by_plant)}), N = {a.passes}')
        print(md_table(list(OVER_HEAD), over_plants(by_plant)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
