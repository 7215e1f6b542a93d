"""The lag-compensating estimator and the 'estimated' semi-active law, judged against
constant 0 A / 2 A, style 5 (field preset) and skyhook on the GPS and IMU machines, over the
default plant and an ensemble of perturbed plants (docs/controller2.md).

    python -m boom_roll_study.experiments.estimated accuracy [--models kinematic,pendulum] [--markdown]
    python -m boom_roll_study.experiments.estimated bench [--ensemble 20] [--seeds 2] [--quick]
    python -m boom_roll_study.experiments.estimated cost             # per-tick p50/p99 vs style 5
    python -m boom_roll_study.experiments.estimated sweep 'estimated_mode_cutoff=1.0' ... [--plants 5]

Runs from its own main (run_cases on all cores); writes nothing but the PNG given by --png.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from boom_roll_controller.core import Controller
from boom_roll_controller.errors import ControllerError
from boom_roll_controller.params import ControllerParams, load_params_file
from boom_roll_controller.presets import config_file as preset_file
from boom_roll_sim.batch import Case, RunResult
from boom_roll_sim.errors import SimError
from boom_roll_sim.machine import load_machine
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.simulation import Simulation
from boom_roll_sim.sweep import run_cases
from boom_roll_study.experiments.bracket_plants import PERTURB as PERTURB
from boom_roll_study.experiments.bracket_plants import perturbation, write_variant

SINES = tuple(f'sine_{a}deg_{p}s' for a in (1, 2, 3.5) for p in (2, 3, 4, 5))
TERRAINS = ('terrain_mild', 'terrain_medium', 'terrain_aggressive')
FAMILIES = {'sine': SINES, 'ramp': ('ramp',), **{t[len('terrain_'):]: (t,) for t in TERRAINS}}

def preset(name: str) -> Path:
    # The controller's presets live with the controller package, not with the sim's machines.
    return preset_file(f'controller_{name}.yaml')


# the ensemble runs these; the default plant runs every candidate
ENSEMBLE_CONTROLLERS = ('constant 0 A', 'estimated (preset)', 'est gate, kinematic estimator',
                        'est mode LP2, ungated, kinematic')
# the preset's gate on the kinematic estimator (no plant model)
KINEMATIC_GATE = dict(estimator_model='kinematic')
# the mode term low-passed at 0.6 Hz, always on (no terrain gate)
UNGATED_LOWPASS_MODE = dict(KINEMATIC_GATE, estimated_mode_filter='lowpass', estimated_terrain_ratio=0.0)
# the end-stop term alone (no mode term)
END_STOP_ONLY = dict(UNGATED_LOWPASS_MODE, skyhook_gain=60e3, estimated_mode_gain=0.0)


def candidates(quick: bool = False) -> dict[str, ControllerParams]:
    """Baselines and the new style's candidates."""
    base = ControllerParams(style='estimated', control_rate=50.0)
    out = {
        'constant 0 A': ControllerParams(style='constant', default_current=0.0),
        'constant 2 A': ControllerParams(style='constant', default_current=2.0),
        'style 5 field': load_params_file(preset('style5_field')),
        'skyhook': load_params_file(preset('skyhook')),
        'estimated (preset)': load_params_file(preset('estimated')),
        'est end-stop term only': load_params_file(preset('estimated')).replace(**END_STOP_ONLY),
        'est gate, kinematic estimator': load_params_file(preset('estimated')).replace(
            **KINEMATIC_GATE),
        'est mode LP2, ungated, kinematic': load_params_file(preset('estimated')).replace(
            **UNGATED_LOWPASS_MODE),
        'est mode band-pass, ungated': load_params_file(preset('estimated')).replace(
            estimated_mode_filter='bandpass', estimated_terrain_ratio=0.0),
        'est mode band-pass + gate': load_params_file(preset('estimated')).replace(
            estimated_mode_filter='bandpass'),
        'est mode + end-stop': load_params_file(preset('estimated')).replace(skyhook_gain=60e3),
        'est end-stop, gate 2.0 deg': load_params_file(preset('estimated')).replace(
            **END_STOP_ONLY, estimated_gate_angle=math.radians(2.0)),
        'est end-stop, no gate': load_params_file(preset('estimated')).replace(
            **END_STOP_ONLY, estimated_gate_angle=0.0),
    }
    if not quick:
        out.update({
            'est onoff': base.replace(skyhook_mode='onoff'),
            'est cont 200k': base.replace(skyhook_mode='continuous', skyhook_gain=200e3),
            'est onoff angle 2': base.replace(skyhook_mode='onoff', estimated_angle_gain=2.0),
            'est onoff chassis-track': base.replace(skyhook_mode='onoff', estimator_track='chassis'),
        })
    return out


def machine_file(tmp: Path, base: str, i: int, rng: np.random.Generator) -> str:
    """A variant of `base` with PERTURB values drawn uniformly within their spread."""
    # the sim's loader: a variant's `extends` resolved as every tool does
    return write_variant(tmp, f'{base}_ens{i}', base, perturbation(load_machine(base), i, rng))


def estimator_latency(machine: str) -> float:
    """The age of the chassis roll the estimator is told for `machine` (a name or a file):
    its GPS latency, or the IMU's 0.01 s where the machine rolls on an IMU."""
    m = load_machine(machine)
    return 0.01 if m.imu_enabled else m.gps_latency


def _r2(res: RunResult) -> float:
    s = res.series
    t0, t1 = res.window
    w = (s.truth_t >= t0) & (s.truth_t <= t1)
    h = s.truth_heights[w, s.height_names.index('R2')]
    return float(np.std(h, ddof=1))


def _ramp_angle(res: RunResult) -> float:
    """StDev of the exact boom angle to ground after the ramp (t > 3 s, to the end)."""
    s = res.series
    w = s.truth_t >= 3.0
    return float(np.std(s.truth_boom_angle_to_ground[w], ddof=1))


def metrics(res: RunResult) -> dict[str, float]:
    m = res.metrics
    s = res.series
    t0, t1 = res.window
    w = (s.command_t >= t0) & (s.command_t <= t1)
    out = {'r2': _r2(res), 'rms_l2_r2': m.get('rms_height_error_m', math.nan),
           'chassis_roll': m.get('std_chassis_roll_rad', math.nan),
           'chassis_rate': m.get('std_chassis_roll_rate_rad_s', math.nan),
           'duty': float(np.mean(s.current[w] > 1e-3)), 'mean_current': float(np.mean(s.current[w]))}
    if res.case.scenario == 'ramp':
        out['ramp_angle'] = _ramp_angle(res)
    return out


@dataclass
class Table:
    rows: dict[tuple[str, str, str, str], dict[str, float]]  # (machine, plant, ctl, family)


def bench(machines: Sequence[str], n_ens: int, seeds: int, quick: bool, workers: int | None) -> Table:
    cands = candidates(quick)
    rng = np.random.default_rng(15)
    tmp = Path(tempfile.mkdtemp(prefix='boom_roll_ens_'))
    cases: list[tuple[tuple[str, str, str, str], Case]] = []
    for mach in machines:
        plants = [('default', mach)] + [(f'ens{i}', machine_file(tmp, mach, i, rng))
                                        for i in range(n_ens)]
        for pname, mfile in plants:
            for cname, p in cands.items():
                if pname != 'default' and cname not in ENSEMBLE_CONTROLLERS:
                    continue
                if cname.startswith('estimated') or cname.startswith('est '):
                    p = p.replace(estimator_latency=estimator_latency(mfile))
                for fam, scens in FAMILIES.items():
                    for sc in scens:
                        for seed in (range(seeds) if fam not in ('sine', 'ramp') else range(1)):
                            cases.append(((mach, pname, cname, fam, sc),
                                          Case(scenario=sc, controller=p, seed=seed, machine=mfile)))
    results = run_cases([c for _, c in cases], workers=workers, truth=True)
    acc: dict[tuple[str, str, str, str], list[dict[str, float]]] = {}
    for (key, _), r in zip(cases, results):
        m = metrics(r)
        acc.setdefault(key[:4], []).append(m)
        if key[3] == 'sine':  # each sine case too (fam = the scenario name)
            acc.setdefault(key[:3] + (key[4],), []).append(m)
    rows = {k: {m: float(np.mean([d[m] for d in v if m in d])) for m in v[0]} for k, v in acc.items()}
    return Table(rows)


def _chassis(t: Table, mach: str, plant: str, ctl: str, key: str) -> float:
    """StDev of the chassis roll (or its rate), mean over the families; NaN if not run."""
    rows = [t.rows.get((mach, plant, ctl, f)) for f in FAMILIES]
    return math.nan if None in rows else float(np.mean([r[key] for r in rows if r is not None]))


def summarise(t: Table) -> str:
    lines = []
    machs = sorted({k[0] for k in t.rows})
    ctls = list(dict.fromkeys(k[2] for k in t.rows))
    fams = list(FAMILIES)
    for mach in machs:
        plants = sorted({k[1] for k in t.rows if k[0] == mach})
        lines.append(f'\n### machine {mach}: StDev R2 exact (m; ramp: StDev boom angle to ground '
                     'after the ramp, deg) on the default plant (change vs constant 0 A) / over the '
                     f'{len(plants)} plants (default + ensemble): mean change / worst change; '
                     'chassis roll and rate: StDev, mean over the families, the same way')
        lines.append('| controller | ' + ' | '.join(fams)
                     + ' | chassis roll (deg) | chassis rate (deg/s) | duty | mean A |')
        lines.append('|' + ' --- |' * (len(fams) + 5))
        for c in ctls:
            cells = []
            for f in fams:
                key = 'ramp_angle' if f == 'ramp' else 'r2'
                val = t.rows[(mach, 'default', c, f)][key]
                ch = [t.rows[(mach, p, c, f)][key] / t.rows[(mach, p, 'constant 0 A', f)][key] - 1
                      for p in plants if (mach, p, c, f) in t.rows]
                scale = 180 / math.pi if f == 'ramp' else 1.0
                base0 = t.rows[(mach, 'default', 'constant 0 A', f)][key]
                ens = (f' / {100 * np.mean(ch):+.0f} % / {100 * max(ch):+.0f} %' if len(ch) > 1
                       else '')
                cells.append(f'{val * scale:.3f} ({100 * (val / base0 - 1):+.0f} %){ens}')
            d = [t.rows[(mach, 'default', c, f)] for f in fams]
            chassis = []
            for key in ('chassis_roll', 'chassis_rate'):
                by_plant = {p: _chassis(t, mach, p, c, key) / _chassis(t, mach, p, 'constant 0 A', key) - 1
                            for p in plants}
                ch = [v for v in by_plant.values() if not math.isnan(v)]
                ens = (f' / {100 * np.mean(ch):+.1f} % / {100 * max(ch):+.1f} %' if len(ch) > 1
                       else '')
                val = _chassis(t, mach, 'default', c, key) * 180 / math.pi
                chassis.append(f'{val:.3f} ({100 * by_plant["default"]:+.1f} %){ens}')
            lines.append(f'| {c} | ' + ' | '.join(cells) + f' | {chassis[0]} | {chassis[1]} | '
                         f'{np.mean([x["duty"] for x in d]):.2f} | {np.mean([x["mean_current"] for x in d]):.2f} |')
    for mach in machs:
        if not all('rms_l2_r2' in t.rows[(mach, 'default', c, f)] for c in ctls for f in fams):
            continue  # a table saved before the column existed
        lines.append(f'\n### machine {mach}: RMS height error at L2 and R2 as the ultrasonic '
                     'sensors read it (m), default plant (change vs constant 0 A)')
        lines.append('| controller | ' + ' | '.join(fams) + ' |')
        lines.append('|' + ' --- |' * (len(fams) + 1))
        for c in ctls:
            cells = []
            for f in fams:
                val = t.rows[(mach, 'default', c, f)]['rms_l2_r2']
                base0 = t.rows[(mach, 'default', 'constant 0 A', f)]['rms_l2_r2']
                cells.append(f'{val:.3f} ({100 * (val / base0 - 1):+.0f} %)')
            lines.append(f'| {c} | ' + ' | '.join(cells) + ' |')
    for mach in machs:
        plants = sorted({k[1] for k in t.rows if k[0] == mach})
        lines.append(f'\n### machine {mach}: each sine, StDev R2 exact (m), default plant; '
                     'worst change vs constant 0 A over the plants in brackets')
        lines.append('| controller | ' + ' | '.join(s[len('sine_'):] for s in SINES) + ' |')
        lines.append('|' + ' --- |' * (len(SINES) + 1))
        for c in ctls:
            cells = []
            for sc in SINES:
                ch = [t.rows[(mach, p, c, sc)]['r2'] / t.rows[(mach, p, 'constant 0 A', sc)]['r2'] - 1
                      for p in plants if (mach, p, c, sc) in t.rows]
                cells.append(f"{t.rows[(mach, 'default', c, sc)]['r2']:.3f}"
                             + (f' ({100 * max(ch):+.0f} %)' if len(ch) > 1 else ''))
            lines.append(f'| {c} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def pareto(t: Table, png: Path) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len({k[0] for k in t.rows}), figsize=(12, 5), squeeze=False)
    for ax, mach in zip(axes[0], sorted({k[0] for k in t.rows})):
        for c in dict.fromkeys(k[2] for k in t.rows):
            fams = list(FAMILIES)
            r2 = np.mean([t.rows[(mach, 'default', c, f)]['r2'] for f in fams if f != 'ramp'])
            cr = np.mean([t.rows[(mach, 'default', c, f)]['chassis_roll'] for f in fams]) * 180 / math.pi
            est = c.startswith('est')
            ax.scatter(cr, r2, marker='o' if est else 's', s=50)
            ax.annotate(c, (cr, r2), fontsize=7, xytext=(3, 3), textcoords='offset points')
        ax.set_xlabel('StDev chassis roll, mean over families (deg)')
        ax.set_ylabel('StDev R2 exact, mean over sine and terrain families (m)')
        ax.set_title(f'machine {mach}, default plant')
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(png, dpi=110)


# ---------------------------------------------------------------------- estimator accuracy
def accuracy(machine: str, scenario: str, params: ControllerParams, duration: float = 30.0,
             t0: float = 10.0) -> dict[str, dict[str, float]]:
    """Closed loop with the 'estimated' style; each estimate against the plant's truth at the
    tick: RMS error, StDev of the truth, and the lag (s) that minimises the RMS error. The
    core's ma5 chassis rate and boom rate to ground are given beside (same run)."""
    m = load_machine(machine)
    s = load_scenario(scenario, m)
    sim = Simulation(m, [s, s], seed=[0, 0], n_cases=2)
    ctl = Controller([params, params])
    per = ctl.control_period
    cur = np.zeros(2)
    rec: dict[str, list[float]] = {k: [] for k in ('ec', 'er', 'ea', 'ew', 'fc', 'fw',
                                                    'tc', 'tr', 'ta', 'tw')}
    for k in range(1, round(duration / per) + 1):
        t = k * per
        for smp in sim.advance(t, cur):
            ctl.on_sample(smp)
        out = ctl.step(t)
        cur = out.current
        tr = sim.truth()
        for key, v in (('ec', out.est_chassis_roll), ('er', out.est_chassis_rate),
                       ('ea', out.est_boom_angle_to_ground), ('ew', out.est_boom_rate_to_ground),
                       ('fc', out.chassis_rate_filtered), ('fw', out.boom_rate_to_ground_filtered),
                       ('tc', tr.chassis_roll), ('tr', tr.chassis_roll_rate),
                       ('ta', tr.boom_angle_to_ground), ('tw', tr.boom_rate_to_ground)):
            rec[key].append(float(np.asarray(v)[0]))
    a = {k: np.array(v)[round(t0 / per):] for k, v in rec.items()}
    out_d = {}
    for name, e, tru in (('chassis roll', 'ec', 'tc'), ('chassis rate', 'er', 'tr'),
                         ('boom angle to ground', 'ea', 'ta'), ('boom rate to ground', 'ew', 'tw'),
                         ('ma5 chassis rate', 'fc', 'tr'), ('ma5 boom rate to ground', 'fw', 'tw')):
        out_d[name] = {'rms': float(np.sqrt(np.nanmean((a[e] - a[tru]) ** 2))),
                       'std_truth': float(np.std(a[tru])), 'lag': best_lag(a[e], a[tru], per)}
    return out_d


def best_lag(est: np.ndarray, true: np.ndarray, per: float, max_lag: float = 1.2) -> float:
    """The delay (s, a multiple of the tick) of `est` against `true` with the least RMS error."""
    best = (0, math.inf)
    for L in range(-5, round(max_lag / per)):
        a = est[L:] if L >= 0 else est[:L]
        b = true[:len(true) - L] if L >= 0 else true[-L:]
        e = float(np.sqrt(np.nanmean((a - b) ** 2)))
        if e < best[1]:
            best = (L, e)
    return best[0] * per


# ---------------------------------------------------------------------- quick sweep
def sweep(specs: Sequence[str], seeds: int, workers: int | None, plants: int = 0) -> str:
    """GPS machine: constant 0 A, the preset and the preset with each spec's changes
    (`name=value,name=value`); one line per candidate, family changes vs 0 A on the default
    plant; with `plants` > 0 also the mean / worst change over the default and that many of
    bench's perturbed plants (estimator_latency set to each plant's, as bench)."""
    from boom_roll_controller.params import parse_assignments
    base = load_params_file(preset('estimated'))
    cands = {'constant 0 A': ControllerParams(style='constant', default_current=0.0),
             'preset': base}
    for spec in specs:
        cands[spec] = base.replace(**parse_assignments(spec.split(',')))
    rng = np.random.default_rng(15)  # the ensemble members of `bench`
    tmp = Path(tempfile.mkdtemp(prefix='boom_roll_ens_'))
    plist: list[tuple[str, str | None]] = [('default', None)] + [
        (f'ens{i}', machine_file(tmp, '30m', i, rng)) for i in range(plants)]
    keys, cases = [], []
    for pn, mfile in plist:
        lat = estimator_latency(mfile) if mfile else None
        for cn, p in cands.items():
            if lat is not None and p.style == 'estimated':
                p = p.replace(estimator_latency=lat)
            for fam, scens in FAMILIES.items():
                for sc in scens:
                    for seed in (range(seeds) if fam not in ('sine', 'ramp') else range(1)):
                        keys.append((pn, cn, fam, sc))
                        cases.append(Case(scenario=sc, controller=p, seed=seed)
                                     if mfile is None else
                                     Case(scenario=sc, controller=p, seed=seed, machine=mfile))
    acc: dict[tuple[str, str, str], list[dict[str, float]]] = {}
    for k, r in zip(keys, run_cases(cases, workers=workers, truth=True)):
        m = metrics(r)
        acc.setdefault(k[:3], []).append(m)
        if k[2] == 'sine':
            acc.setdefault((k[0], k[1], k[3]), []).append(m)
    rows = {k: {m: float(np.mean([d[m] for d in v if m in d])) for m in v[0]} for k, v in acc.items()}

    def change(pn: str, cn: str, f: str) -> float:
        key = 'ramp_angle' if f == 'ramp' else 'r2'
        return 100 * (rows[(pn, cn, f)][key] / rows[(pn, 'constant 0 A', f)][key] - 1)

    lines = []
    for cn in cands:
        cells = [f'{f} {change("default", cn, f):+.0f} %' for f in FAMILIES]
        each = {s[len('sine_'):]: 100 * (rows[('default', cn, s)]['r2']
                                         / rows[('default', 'constant 0 A', s)]['r2'] - 1)
                for s in SINES}
        worse = [f'{s} {c:+.0f} %' for s, c in each.items() if c > 0.5]
        duty = np.mean([rows[('default', cn, f)]['duty'] for f in FAMILIES])
        lines.append(f'{cn}: ' + ', '.join(cells) + f'; duty {duty:.2f}; sines worse than 0 A: '
                     + (', '.join(worse) or 'none') + '; each sine: '
                     + ' '.join(f'{s} {c:+.0f}' for s, c in each.items()))
        if plants:
            ch = {f: [change(pn, cn, f) for pn, _ in plist] for f in FAMILIES}
            lines.append(f'    over {len(plist)} plants, mean / worst: ' + ', '.join(
                f'{f} {np.mean(v):+.0f} / {max(v):+.0f} %' for f, v in ch.items()))
    return '\n'.join(lines)


# ---------------------------------------------------------------------- per-tick cost
def tick_cost(ticks: int = 5000, repeats: int = 3,
              cpu: bool = False) -> dict[str, tuple[float, float]]:
    """p50 and p99 (s, wall clock; `cpu`: this thread's CPU time) of one control tick of one
    case, its share of the samples included (2 pot, 0.2 GPS, 0.4 heights per 50 Hz tick), for
    style 5 (field preset), the end-stop, ungated low-pass and kinematic-gate variants and the
    preset (on the pendulum model), interleaved in the same run (best p50/p99 of `repeats`
    passes each)."""
    import time

    from boom_roll_common.samples import BoomSample, ChassisSample, ChassisSource, HeightsSample
    ctls = {'style 5 field': load_params_file(preset('style5_field')),
            'est end-stop term only': load_params_file(preset('estimated')).replace(**END_STOP_ONLY),
            'est mode LP2, ungated, kinematic': load_params_file(preset('estimated')).replace(
                **UNGATED_LOWPASS_MODE),
            'est gate, kinematic estimator': load_params_file(preset('estimated')).replace(
                **KINEMATIC_GATE),
            'estimated (preset)': load_params_file(preset('estimated'))}
    names = ('L2', 'L1', 'R1', 'R2')
    pos = np.array([12.5, 7.0, -7.0, -12.5])
    clock = time.thread_time if cpu else time.perf_counter
    best: dict[str, list[float]] = {c: [math.inf, math.inf] for c in ctls}
    for _ in range(repeats):
        for name, p in ctls.items():
            ctl = Controller(p)
            dts = np.empty(ticks)
            for k in range(ticks):
                t0 = clock()
                for j in (1, 2):
                    t = k * 0.02 + j * 0.01
                    ctl.on_boom(BoomSample(stamp=t, roll=0.01 * math.sin(t), roll_rate=math.nan,
                                           left_cylinder_extension=0.2, right_cylinder_extension=0.2,
                                           left_cylinder_rate=math.nan, right_cylinder_rate=math.nan,
                                           roll_valid=True, cylinders_valid=True))
                t = (k + 1) * 0.02
                if k % 5 == 0:
                    ctl.on_chassis(ChassisSample(stamp=t, roll=0.02 * math.sin(t), roll_rate=math.nan,
                                                 pitch=0.0, yaw_rate=0.0, speed=5.0,
                                                 source=ChassisSource.GPS, valid=True))
                if k % 5 in (0, 2):
                    ctl.on_heights(HeightsSample(stamp=t, names=names, positions=pos,
                                                 heights=np.full(4, 1.0), valid=np.ones(4, bool),
                                                 target_height=1.0))
                ctl.step(t)
                dts[k] = clock() - t0
            p50, p99 = float(np.percentile(dts, 50)), float(np.percentile(dts, 99))
            best[name] = [min(best[name][0], p50), min(best[name][1], p99)]
    return {c: (v[0], v[1]) for c, v in best.items()}


def _accuracy_rows(name: str, mach: str, pm: ControllerParams, scenarios: Sequence[str],
                   models: Sequence[str], markdown: bool) -> None:
    for sc in scenarios:
        dur = 12.0 if sc == 'ramp' else 30.0
        for model in models:
            r = accuracy(mach, sc, pm.replace(estimator_model=model), duration=dur,
                         t0=0.5 if sc == 'ramp' else 10.0)
            if markdown:
                print(f'| {name} {sc} | {model} | ' + ' | '.join(
                    f'{v["rms"]:.4f} / {v["std_truth"]:.4f}, {v["lag"]:.2f} s' for v in r.values()) + ' |')
                continue
            print(f'{name} {sc} ({model}): ' + '; '.join(
                f'{k} rms {v["rms"]:.4f} (truth StDev {v["std_truth"]:.4f}) lag {v["lag"]:.2f} s'
                for k, v in r.items()))


class TableFileError(Exception):
    """A --load or --save file that cannot be read or written as a table."""


def count_arg(minimum: int) -> Callable[[str], int]:
    """An argparse type: an integer >= `minimum`, else argparse's one-line error, exit 2."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < minimum:
            raise argparse.ArgumentTypeError(f'{text!r}: allowed an integer >= {minimum}')
        return value
    return parse


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='boom_roll_study.experiments.estimated', description=__doc__)
    ap.add_argument('what', choices=('accuracy', 'bench', 'cost', 'sweep'))
    ap.add_argument('specs', nargs='*', help="sweep: candidates as 'name=value,name=value'; "
                    'accuracy: changes to the preset, the same way')
    ap.add_argument('--models', default='kinematic,pendulum',
                    help='accuracy: the estimator_model values run side by side')
    ap.add_argument('--markdown', action='store_true', help='accuracy: one table row per run')
    ap.add_argument('--plants', type=count_arg(0), default=0,
                    help="accuracy, sweep: also this many of bench's perturbed plants per machine")
    ap.add_argument('--scenarios', default='sine_3.5deg_4s,sine_1deg_2s,ramp,terrain_medium',
                    help='accuracy: the scenarios')
    ap.add_argument('--ensemble', type=count_arg(0), default=20)
    ap.add_argument('--ticks', type=count_arg(1), default=5000, help='cost: ticks per pass')
    ap.add_argument('--cpu', action='store_true',
                    help="cost: time the thread's CPU, not the wall clock (a loaded machine's preemption left out)")
    ap.add_argument('--seeds', type=count_arg(1), default=2)
    ap.add_argument('--machines', default='30m,30m_imu')
    ap.add_argument('--quick', action='store_true', help='baselines and the preset only')
    ap.add_argument('--workers', type=int, default=None)
    ap.add_argument('--png', default=None)
    ap.add_argument('--save', default=None, help='write the table (JSON) here before summarising')
    ap.add_argument('--load', default=None, help='summarise a table written by --save')
    a = ap.parse_args(argv)
    try:
        return _run(a)
    except (SimError, ControllerError, TableFileError) as e:
        print(f'estimated: {e}', file=sys.stderr)
        return 2


def _run(a: argparse.Namespace) -> int:
    if a.what == 'accuracy':
        p = load_params_file(preset('estimated'))
        if a.specs:
            from boom_roll_controller.params import parse_assignments
            p = p.replace(**parse_assignments(','.join(a.specs).split(',')))
        rng = np.random.default_rng(15)  # the ensemble members of `bench`
        tmp = Path(tempfile.mkdtemp(prefix='boom_roll_ens_'))
        for base_m in a.machines.split(','):
            for i, mach in enumerate([base_m] + [machine_file(tmp, base_m, j, rng)
                                                 for j in range(a.plants)]):
                name = base_m if i == 0 else f'{base_m} ens{i - 1}'
                pm = p.replace(estimator_latency=estimator_latency(mach))
                _accuracy_rows(name, mach, pm, a.scenarios.split(','), a.models.split(','), a.markdown)
        return 0
    if a.what == 'sweep':
        print(sweep(a.specs, a.seeds, a.workers, a.plants))
        return 0
    if a.what == 'cost':
        res = tick_cost(ticks=a.ticks, cpu=a.cpu)
        ref = res['style 5 field']
        for c, (p50, p99) in res.items():
            print(f'{c}: per tick p50 {p50 * 1e6:.0f} us, p99 {p99 * 1e6:.0f} us '
                  f'({p50 / ref[0]:.2f} / {p99 / ref[1]:.2f} x style 5)')
        return 0
    if a.load:
        try:
            rows = json.loads(Path(a.load).read_text(encoding='utf-8'))
            t = Table({tuple(k.split('|')): v for k, v in rows.items()})
        except (OSError, ValueError, AttributeError) as e:
            raise TableFileError(f'--load {a.load}: not a table written by --save ({e})') from e
    else:
        t = bench(a.machines.split(','), a.ensemble, a.seeds, a.quick, a.workers)
    if a.save:
        try:
            Path(a.save).write_text(json.dumps({'|'.join(k): v for k, v in t.rows.items()}))
        except OSError as e:
            raise TableFileError(f'--save {a.save}: {e}') from e
    print(summarise(t))
    if a.png:
        pareto(t, Path(a.png))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
