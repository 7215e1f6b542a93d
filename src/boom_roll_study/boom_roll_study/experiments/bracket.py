"""`experiment bracket`: every controller preset judged on the plants of the bracket and their
perturbed ensembles, on every machine; one table per machine, family x plant.

    experiment bracket [--plants 30m,30m_terrain,30m_wing] [--machines 30m,30m_imu,36m]
                       [--ensemble 1] [--seeds 1] [--currents 1,2] [--sines short|full] [--presets ...]
                       [--variant 'name=value,...']
                       [--save FILE | --load FILE] [--workers N]

Controllers: constant 0 A, constant at each `--currents` value (the best of them and 0 A, per
family and plant, is the "best constant"), style 5 field, tuned (the IMU's on an IMU machine),
skyhook and estimated: controller_estimated.yaml with the estimator's plant constants and
chassis latency generated from the nominal plant's machine file (boom_roll_sim.estimator_plant,
the generator of the shipped per-machine presets); its ensemble members keep the nominal
plant's constants (the preset does not know the perturbation). `--variant` adds the estimated
preset with changes, beside it.

Families: the sine grid (every amplitude x period, or `--sines short`: 1 deg / 2 s, 2 deg / 3 s,
3.5 deg / 4 s), the ramp, the stationary wing raise, mild, medium and aggressive terrain
(`--seeds` terrain seeds each). Metric: StDev R2 as the field measures it (the ultrasonic,
out-of-range samples excluded); on the ramp, where the ultrasonics leave their range, StDev of
the boom's angle to ground after it (t >= 3 s, the plant's truth). StDev chassis roll beside.
A family's value on a plant is the mean over its scenarios and seeds; mean and worst are over
the nominal plant and its ensemble members, of each member's change against the same member's
constant 0 A (or best constant). The defaults (3 machines x 3 plants x 2 members x 7 controllers
x 8 runs) took 11.5 min with two workers on the shared 2-core machine.

Targets checked for the estimated preset (and each variant): StDev R2 below constant 0 A
(worst change < 0; 'tie' up to +0.5 %), no more than 2 % above the best constant (worst), chassis
roll no more than +10 % (worst).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from boom_roll_controller.errors import ControllerError
from boom_roll_controller.params import ControllerParams, load_params_file, parse_assignments
from boom_roll_controller.presets import config_file as preset_file
from boom_roll_sim.batch import Case, RunResult
from boom_roll_sim.errors import SimError
from boom_roll_sim.estimator_plant import chassis_latency, estimator_plant, wing_trigger
from boom_roll_sim.machine import load_machine
from boom_roll_sim.sweep import run_cases
from boom_roll_study.experiments.bracket_plants import PlantFile, bracket_plants
from boom_roll_study.experiments.bracket_table import Results, tables
from boom_roll_study.experiments.common import MEASURED_R2
from boom_roll_study.experiments.power import PowerError

SINES_FULL = tuple(f'sine_{a}deg_{p}s' for a in (1, 2, 3.5) for p in (2, 3, 4, 5))
SINES_SHORT = ('sine_1deg_2s', 'sine_2deg_3s', 'sine_3.5deg_4s')
TERRAINS = ('mild', 'medium', 'aggressive')
RAMP_SETTLE = 3.0  # s: the ramp's metric window starts after the wheels leave it


def families(sines: str) -> dict[str, tuple[str, ...]]:
    grid = SINES_FULL if sines == 'full' else SINES_SHORT
    return {'sine': grid, 'ramp': ('ramp',), 'wing': ('wing_raise',),
            **{t: (f'terrain_{t}',) for t in TERRAINS}}


def _preset(name: str) -> ControllerParams:
    return load_params_file(preset_file(f'controller_{name}.yaml'))


def estimated_for(nominal: str, variant: str = '') -> ControllerParams:
    """The estimated preset with the estimator constants, latency and wing trigger of machine
    file `nominal`, and the changes `variant` ('name=value,...')."""
    p = _preset('estimated').replace(**estimator_plant(nominal), **wing_trigger(nominal),
                                     estimator_latency=chassis_latency(nominal))
    return p.replace(**parse_assignments(variant.split(','))) if variant else p


PRESETS = ('style 5 field', 'tuned', 'skyhook', 'estimated')


def controllers(pf: PlantFile, currents: Sequence[float], variants: Sequence[str],
                presets: Sequence[str] = PRESETS) -> dict[str, ControllerParams]:
    """The constants (always: they make the baseline and the best constant), `presets` and
    the estimated preset's variants, for plant `pf`."""
    imu = load_machine(pf.path).imu_enabled
    out = {'constant 0 A': ControllerParams(style='constant', default_current=0.0)}
    out.update({f'constant {c:g} A': ControllerParams(style='constant', default_current=c)
                for c in currents})
    made = {'style 5 field': lambda: _preset('style5_field'),
            'tuned': lambda: _preset('tuned_imu' if imu else 'tuned'),
            'skyhook': lambda: _preset('skyhook'), 'estimated': lambda: estimated_for(pf.nominal)}
    out.update({name: made[name]() for name in presets})
    out.update({f'estimated {v}': estimated_for(pf.nominal, v) for v in variants})
    return out


def ramp_angle(res: RunResult) -> float:
    """rad, StDev of the exact boom angle to ground after the ramp (t >= RAMP_SETTLE)."""
    s = res.series
    if s.truth_t is None or s.truth_boom_angle_to_ground is None:
        return math.nan  # run without the truth
    w = s.truth_t >= RAMP_SETTLE
    return float(np.std(s.truth_boom_angle_to_ground[w], ddof=1))


Key = tuple[str, str, str, str, str]  # machine, plant, member, controller, family


def run(plants: Sequence[PlantFile], fams: dict[str, tuple[str, ...]], seeds: int,
        currents: Sequence[float], variants: Sequence[str], workers: int | None,
        presets: Sequence[str] = PRESETS) -> Results:
    """Every plant x controller x family; the family means (m, rad) per key."""
    keyed: list[tuple[Key, Case]] = []
    for pf in plants:
        for cname, p in controllers(pf, currents, variants, presets).items():
            for fam, scens in fams.items():
                for sc in scens:
                    for seed in range(seeds if fam in TERRAINS else 1):
                        keyed.append(((pf.machine, pf.plant, pf.member, cname, fam),
                                      Case(scenario=sc, controller=p, seed=seed, machine=pf.path)))
    values: dict[Key, list[tuple[float, float, float]]] = {}
    for truth in (True, False):  # only the ramp needs the truth series
        part = [(k, c) for k, c in keyed if (c.scenario == 'ramp') == truth]
        res = run_cases([c for _, c in part], workers=workers, truth=truth, series=truth)
        for (key, _), r in zip(part, res, strict=True):
            m = r.metrics
            r2 = ramp_angle(r) if truth else m[MEASURED_R2]
            values.setdefault(key, []).append((r2, m['std_chassis_roll_rad'], m['mean_current_a']))
    return Results({k: tuple(float(x) for x in np.mean(v, axis=0)) for k, v in values.items()})


class BracketError(ValueError):
    """A bad option or table file (the message names it)."""


def _floats(text: str, what: str, low: float, high: float) -> list[float]:
    try:
        vals = [float(x) for x in text.split(',') if x.strip()]
    except ValueError as e:
        raise BracketError(f'--{what} {text!r}: {e}') from None
    bad = [v for v in vals if not (math.isfinite(v) and low < v <= high)]
    if bad or not vals:
        raise BracketError(f'--{what} {text!r}: allowed comma-separated values in ({low:g}, {high:g}]')
    return vals


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='experiment bracket', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--plants', default='30m,30m_terrain,30m_wing',
                    help='plants of the bracket: 30 m machine names or files, comma-separated')
    ap.add_argument('--machines', default='30m,30m_imu,36m', help='shipped machines')
    ap.add_argument('--ensemble', type=int, default=1, help='perturbed members per plant, >= 0')
    ap.add_argument('--seeds', type=int, default=1, help='terrain seeds per family, >= 1')
    ap.add_argument('--currents', default='1,2', help='constant currents besides 0 A, A')
    ap.add_argument('--sines', choices=('short', 'full'), default='short')
    ap.add_argument('--presets', default=','.join(PRESETS),
                    help=f'the presets besides the constants, of {", ".join(PRESETS)}')
    ap.add_argument('--variant', action='append', default=[],
                    help="the estimated preset with changes 'name=value,...' (repeatable)")
    ap.add_argument('--workers', type=int, default=None)
    ap.add_argument('--save', type=Path, default=None, help='write the raw results (JSON)')
    ap.add_argument('--load', type=Path, default=None, help='tables from a --save file')
    return ap


def _results(a: argparse.Namespace) -> Results:
    if a.load:
        try:
            raw = json.loads(a.load.read_text(encoding='utf-8'))
            return Results({tuple(k.split('|')): tuple(v) for k, v in raw.items()})
        except (OSError, ValueError, AttributeError) as e:
            raise BracketError(f'--load {a.load}: not a file written by --save ({e})') from e
    if a.ensemble < 0 or a.seeds < 1:
        raise BracketError(f'--ensemble {a.ensemble} / --seeds {a.seeds}: allowed >= 0 / >= 1')
    currents = _floats(a.currents, 'currents', 0.0, 2.0)
    machines = [m for m in a.machines.split(',') if m]
    plants = [p for p in a.plants.split(',') if p]
    for m in (*machines, *plants):
        load_machine(m)
    presets = [p for p in a.presets.split(',') if p]
    if set(presets) - set(PRESETS):
        raise BracketError(f'--presets {a.presets!r}: allowed {", ".join(PRESETS)}')
    for v in a.variant:
        estimated_for(plants[0], v)  # a bad change is refused before anything runs
    with tempfile.TemporaryDirectory(prefix='boom_roll_bracket_') as tmp:
        pfs = bracket_plants(Path(tmp), machines, plants, a.ensemble)
        return run(pfs, families(a.sines), a.seeds, currents, a.variant, a.workers, presets)


def main(argv: Sequence[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    started = time.monotonic()
    try:
        res = _results(a)
        if a.save:
            a.save.write_text(json.dumps({'|'.join(k): v for k, v in res.values.items()}),
                              encoding='utf-8')
    except (BracketError, PowerError, SimError, ControllerError) as e:
        print(f'experiment bracket: {e}', file=sys.stderr)
        return 2
    except OSError as e:
        print(f'experiment bracket: --save {a.save}: {e.strerror}', file=sys.stderr)
        return 2
    print(tables(res))
    if not a.load:
        print(f'\n{len(res.values)} plant x controller x family values, '
              f'{time.monotonic() - started:.0f} s wall')
    return 0


if __name__ == '__main__':
    sys.exit(main())
