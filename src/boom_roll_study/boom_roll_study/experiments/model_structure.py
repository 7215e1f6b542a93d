"""The model's measured diagnosis (docs/model_structure.md): free decay of the boom mode, the
study's design case (3.5 deg / 4 s sine) dissected, and one-factor tables of the model card's
deciding rows over machine-file variants.

    python -m boom_roll_study.experiments.model_structure decay   [--machine M]
    python -m boom_roll_study.experiments.model_structure design  [--machine M] [--seeds N]
    python -m boom_roll_study.experiments.model_structure factors FILE... [--seeds N] [--every-row]

Every table is Markdown on stdout. Bad input (unknown machine, file that is no machine)
answers one line and exit 2.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from boom_roll_controller.errors import ControllerError
from boom_roll_controller.params import ControllerParams
from boom_roll_sim.batch import Case, RunResult, run_batch
from boom_roll_sim.errors import SimError
from boom_roll_sim.identify import DEFAULT_SEEDS, FIGURE_KEYS, FIGURES, SETTLE_RUN, figures
from boom_roll_sim.machine import load_machine
from boom_roll_sim.metrics import settling_time
from boom_roll_sim.model_card import Row as CardRow
from boom_roll_sim.model_card import rows as card_rows
from boom_roll_study.experiments.common import (
    CONSTANT,
    CONSTANT_2A,
    STUDY_STYLES,
    STYLE5_FIELD,
    chassis_style,
    with_exact_r2,
)
from boom_roll_study.report.tables import md_table

F = npt.NDArray[np.float64]
DEG = 180.0 / math.pi

# the model card rows that decide between the candidate structures, in table order
CARD_ROWS = ('terrain_boom_rate_mild', 'terrain_boom_rate_medium', 'terrain_chassis_rate_medium',
             'terrain_r2_medium', 'wing_settling_0A', 'wing_r2_0A', 'wing_r2_0.25A', 'wing_roll_0A')


@dataclass(frozen=True)
class Decay:
    """A free decay about its final value: the extrema after the start, their spacing and
    their decrease."""

    times: F           # s, the extrema
    amplitudes: F      # |x - final| at the extrema, same unit as x
    frequency: float   # Hz, from the mean spacing of successive extrema (half periods)
    zeta: float        # damping ratio from the log decrement of extrema one period apart
    coulomb_step: float  # mean drop of amplitude per half period (a friction decay's constant)


def extrema(t: F, x: F, t_start: float, floor: float) -> tuple[F, F]:
    """Times and |x - final| of the local extrema of x - final after t_start whose deviation
    exceeds `floor` (final: the mean of the last second), alternating in sign."""
    sel = t >= t_start
    tt, xx = t[sel], x[sel]
    final = float(np.mean(xx[tt >= tt[-1] - 1.0]))
    d = xx - final
    dd = np.diff(d)
    turn = np.nonzero(np.sign(dd[:-1]) * np.sign(dd[1:]) < 0)[0] + 1
    turn = turn[np.abs(d[turn]) > floor]
    keep: list[int] = []
    for i in turn:  # one extremum per half cycle: the largest of a run with the same sign
        if keep and np.sign(d[i]) == np.sign(d[keep[-1]]):
            if abs(d[i]) > abs(d[keep[-1]]):
                keep[-1] = int(i)
        else:
            keep.append(int(i))
    return tt[keep], np.abs(d[keep])


def fit_decay(t: F, x: F, t_start: float, floor: float, from_rest: bool = False) -> Decay:
    """Frequency, damping ratio (log decrement of successive half-cycle extrema, as a linear
    mode's) and Coulomb step of a decay. `from_rest`: x starts at rest at t_start (a release),
    so its start counts as the first extremum."""
    times, amps = extrema(t, x, t_start, floor)
    if from_rest:
        sel = t >= t_start
        final = float(np.mean(x[t >= t[-1] - 1.0]))
        times = np.concatenate([[t[sel][0]], times])
        amps = np.concatenate([[abs(float(x[sel][0]) - final)], amps])
    return _decay_of(times, amps)


def _decay_of(times: F, amps: F) -> Decay:
    if times.size < 2:
        return Decay(times, amps, math.nan, math.nan, math.nan)
    freq = 1.0 / (2.0 * float(np.mean(np.diff(times))))
    delta = 2.0 * float(np.mean(np.log(amps[:-1] / amps[1:])))
    zeta = delta / math.sqrt(4.0 * math.pi ** 2 + delta ** 2)
    return Decay(times, amps, freq, zeta, float(np.mean(-np.diff(amps))))


def zeta_for_settling(frequency: float, settling: float, fraction: float = 0.1) -> float:
    """Damping ratio of a linear mode at `frequency` (Hz) whose envelope falls to `fraction`
    of its start in `settling` s: zeta * omega = ln(1 / fraction) / settling (zeta < 1)."""
    wn_zeta = math.log(1.0 / fraction) / settling
    w = 2.0 * math.pi * frequency
    # envelope exp(-zeta wn t) with wn = w / sqrt(1 - zeta^2) for the damped frequency w
    z = wn_zeta / w
    return z / math.sqrt(1.0 + z * z)


def _truth_run(cases: Sequence[Case]) -> list[RunResult]:
    return [with_exact_r2(r) for r in run_batch(cases, truth=True)]


def _decay_row(name: str, t: F, x: F, t0: float, from_rest: bool) -> list[str]:
    """One decay: the main swings (extrema above a fifth of the start's deviation) as
    frequency and equivalent zeta, the resting offset, the residual oscillation (the smaller
    extrema) and the card's settling time (10 % of the peak deviation)."""
    sel = t >= t0
    final = float(np.mean(x[t >= t[-1] - 1.0]))
    dev0 = float(x[sel][0] - final)
    d = fit_decay(t, x, t0, 0.002, from_rest)
    big = d.amplitudes > 0.2 * abs(dev0)
    if not from_rest:
        big[0] = True  # the swing the wing's stop starts
    main = _decay_of(d.times[big], d.amplitudes[big])
    rest = _decay_of(d.times[~big], d.amplitudes[~big])
    return [name, f'{dev0:+.2f}', f'{int(np.sum(big)) - int(from_rest)}',
            f'{main.frequency:.2f}', f'{main.zeta:.2f}', f'{final:+.2f}',
            f'{rest.frequency:.2f}', f'{rest.zeta:.2f}',
            f'{float(np.max(rest.amplitudes)) if rest.amplitudes.size else math.nan:.3f}',
            f'{settling_time(t, x, t0, 0.1):.1f}']


def decay_table(machines: Sequence[str]) -> str:
    """The free decays after the wing stops (0 A wing raise) and after the 5 deg release
    (0 A, no stops) of each machine, and what a 3-4 s settling means for a linear mode."""
    rows = []
    for m in machines:
        wing, rel = _truth_run([Case('wing_raise', CONSTANT, machine=m, duration=SETTLE_RUN),
                                Case('release_5deg', CONSTANT, machine=m, duration=15.0)])
        for name, r, t0, from_rest in ((f'{m}: wing raise, after the wing stops', wing, 1.0, False),
                                       (f'{m}: release from 5 deg', rel, 0.02, True)):
            s = r.series
            assert s.truth_t is not None and s.truth_boom_roll is not None
            rows.append(_decay_row(name, s.truth_t, s.truth_boom_roll * DEG, t0, from_rest))
    head = ['decay (true relative roll, 0 A)', 'start - rest [deg]', 'swings > 20 % of start',
            'swings: frequency [Hz]', 'swings: zeta (equiv.)', 'rest value [deg]',
            'residual: frequency [Hz]', 'residual: zeta', 'residual: largest [deg]',
            'settling to 10 % [s]']
    imp = [[f'{f:g}', f'{1 / (2 * f):.2f}', f'{3.5 * 2 * f:.1f}',
            f'{zeta_for_settling(f, 4.0):.2f} - {zeta_for_settling(f, 3.0):.2f}']
           for f in (0.14, 0.2, 0.28, 0.4, 0.6, 1.0)]
    return (md_table(head, rows) + '\n\n'
            + md_table(['mode [Hz]', 'half period [s]', 'half cycles in 3.5 s',
                        'zeta for 10 % in 4-3 s (linear)'], imp))


DESIGN = 'sine_3.5deg_4s'
DRIVE_HZ = 0.25


def harmonic(t: F, y: F, u: F, freq: float) -> tuple[float, float]:
    """Gain and phase (deg, + = y leads) of y against u at `freq` (their first harmonics)."""
    e = np.exp(-2j * math.pi * freq * t)
    ratio = complex(np.sum((y - y.mean()) * e) / np.sum((u - u.mean()) * e))
    return abs(ratio), math.degrees(math.atan2(ratio.imag, ratio.real))


def _design_settings() -> dict[str, ControllerParams]:
    return {'constant 0 A': CONSTANT, 'constant 2 A': CONSTANT_2A,
            **{f'style {s}': chassis_style(s) for s in STUDY_STYLES},
            'style 5 field': STYLE5_FIELD}


def _physics_of(r: RunResult, stop: float) -> dict[str, float]:
    """Stop contact share, amplitudes to the chassis, and style 5's condition evaluated on the
    true rates (|boom rate to ground| > |chassis rate|) and against the 0.5 deg/s dead band."""
    s = r.series
    assert s.truth_t is not None and s.truth_boom_roll is not None
    assert s.truth_chassis_roll is not None
    t0, t1 = r.window
    w = (s.truth_t >= max(t0, 8.0)) & (s.truth_t <= t1)  # the periodic part (two periods in)
    c, b = s.truth_chassis_roll, s.truth_boom_roll
    cr, br = np.gradient(c, s.truth_t), np.gradient(b, s.truth_t)
    g = cr + br
    gain, phase = harmonic(s.truth_t[w], (c + b)[w], c[w], DRIVE_HZ)
    return {
        'gain': gain, 'phase': phase,
        'contact': float(np.mean(np.abs(b[w]) >= stop)),
        'rel_amp': float(np.std(b[w]) / np.std(c[w])),
        'ground_amp': float(np.std((c + b)[w]) / np.std(c[w])),
        's5_true': float(np.mean(np.abs(g[w]) > np.abs(cr[w]))),
        'in_deadband': float(np.mean(np.abs(cr[w]) <= math.radians(0.5))),
        'rel_rate': float(np.std(br[w]) * DEG),
    }


def design_table(machine: str, seeds: int) -> str:
    """Styles 2-6, style 5 field and constant 0 / 2 A on the design case, with the physics."""
    settings = _design_settings()
    cases = [Case(DESIGN, p, seed=k, machine=machine) for p in settings.values()
             for k in range(seeds)]
    res = _truth_run(cases)
    stop = load_machine(machine).roll_stop_angle
    rows = []
    for i, name in enumerate(settings):
        part = res[i * seeds:(i + 1) * seeds]
        ph = [_physics_of(r, stop) for r in part]
        mean = {k: float(np.mean([p[k] for p in ph])) for k in ph[0]}
        r2 = float(np.mean([r.metrics['exact_std_r2_height_m'] for r in part])) * 1e3
        r2m = float(np.mean([r.metrics['std_r2_height_m'] for r in part])) * 1e3
        duty = float(np.nanmean([r.metrics['trigger_duty_cycle'] for r in part])) * 100
        cur = float(np.mean([r.metrics.get('mean_current_a', math.nan) for r in part]))
        chassis = float(np.mean([r.metrics['std_chassis_roll_rad'] for r in part])) * DEG
        rows.append([name, f'{r2:.0f}', f'{r2m:.0f}', f'{duty:.0f}', f'{cur:.2f}',
                     f'{mean["contact"] * 100:.0f}', f'{mean["rel_amp"]:.2f}',
                     f'{mean["ground_amp"]:.2f}', f'{mean["gain"]:.2f} / {mean["phase"]:+.0f}',
                     f'{mean["rel_rate"]:.1f}',
                     f'{mean["s5_true"] * 100:.0f}', f'{mean["in_deadband"] * 100:.0f}',
                     f'{chassis:.2f}'])
    head = ['setting', 'exact StDev R2 [mm]', 'ultrasonic StDev R2 [mm]', 'duty [%]',
            'mean current [A]', 'at a roll stop [% of time]', 'StDev rel. roll / chassis',
            'StDev boom to ground / chassis', 'boom to ground / chassis at 0.25 Hz: gain / phase [deg]',
            'StDev rel. rate [deg/s]',
            'style 5 condition true (true rates) [%]', 'chassis rate in 0.5 deg/s band [%]',
            'StDev chassis roll [deg]']
    return md_table(head, rows)


def factors_table(files: Sequence[str], seeds: int, cache: Path | None = None,
                  every_row: bool = False) -> str:
    """The model card's deciding rows (CARD_ROWS; `every_row`: every figure and the rows met of
    the card) per machine file, the first the reference. `cache`: a JSON file of figures per
    (file, seeds), read and extended, so a long run resumes."""
    labels = {f.key: (f.label, f.field, f.unit) for f in FIGURES}
    known = json.loads(cache.read_text()) if cache is not None and cache.is_file() else {}
    cols = []
    for f in files:
        key = f'{f} seeds={seeds}'
        if key not in known:
            known[key] = figures(load_machine(f), tuple(range(seeds)))
            if cache is not None:
                cache.write_text(json.dumps(known, indent=1, sort_keys=True))
        cols.append(known[key])
    rows = []
    for key in (FIGURE_KEYS if every_row else CARD_ROWS):
        label, field, unit = labels[key]
        rows.append([label, f'{field:.3g} {unit}'] + [f'{c[key]:.3g}' for c in cols])
    if every_row:
        cards = [card_rows(model=c) for c in cols]
        rows.append(['wing raise vs current: shape', '-'] + ['met' if _passed(c, 'wing_shape') else 'not met'
                                                            for c in cards])
        rows.append(['**card rows met**', f'of {len(cards[0])}'] + [f'**{sum(r.passed for r in c)}**'
                                                                   for c in cards])
    return md_table(['figure', 'field'] + list(files), rows)


def _passed(card: Sequence[CardRow], key: str) -> bool:
    return next(r.passed for r in card if r.key == key)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='boom_roll_study.experiments.model_structure',
                                 description=__doc__.split('\n')[0])
    ap.add_argument('what', choices=('decay', 'design', 'factors'))
    ap.add_argument('files', nargs='*', help='machine names or files (factors: the first is the '
                    'reference; decay: instead of --machine)')
    ap.add_argument('--machine', default='30m', help='decay, design: machine name or file')
    ap.add_argument('--seeds', type=int, default=len(DEFAULT_SEEDS),
                    help='terrain (factors) or sensor-noise (design) seeds, >= 1')
    ap.add_argument('--cache', type=Path, default=None, help='factors: JSON cache of the figures')
    ap.add_argument('--every-row', action='store_true',
                    help='factors: every card figure and the rows met, not only the deciding ones')
    a = ap.parse_args(argv)
    try:
        if a.seeds < 1:
            raise SimError(f'--seeds {a.seeds}: allowed an integer >= 1')
        if a.what == 'factors' and not a.files:
            raise SimError('factors: give at least one machine file')
        for m in (a.files or [a.machine]):
            load_machine(m)
        if a.what == 'decay':
            print(decay_table(a.files or [a.machine]))
        elif a.what == 'design':
            print(design_table(a.machine, a.seeds))
        else:
            print(factors_table(a.files, a.seeds, a.cache, a.every_row))
    except (SimError, ControllerError) as e:
        print(f'model_structure: {e}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
