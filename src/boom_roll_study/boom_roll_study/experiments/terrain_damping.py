"""Why damping raises the outer height error on natural terrain (docs/controller2.md,
"Why damping hurts on terrain"). Closed-loop runs of the batch simulator with the controller
core, the plant's truth recorded at every control tick, then spectra:

* the boom's absolute roll theta against the chassis roll phi (transmissibility |T(f)| and
  coherence, the H1 estimate), at 0 A and 2 A;
* the ground under the outer sensors: its roll gamma = (g_L2 - g_R2) / (y_L2 - y_R2) and its
  coherence with the chassis roll (what the chassis tells about the ground the boom must follow);
* the exact R2 height error split into frequency bands (band StDev), and into its parts:
  rigid boom attitude to the sensor ground line, wing flex, the ground's own roughness.

    python -m boom_roll_study.experiments.terrain_damping [--seeds 4] [--scenario terrain_medium]

No ROS; prints Markdown tables.
"""
from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence

import numpy as np
from scipy import signal

from boom_roll_controller.core import Controller
from boom_roll_controller.errors import ControllerError
from boom_roll_controller.params import ControllerParams, load_params_file
from boom_roll_sim.errors import SimError
from boom_roll_sim.machine import load_machine
from boom_roll_sim.model import IQL, IQR
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.simulation import Simulation

from .estimated import END_STOP_ONLY, UNGATED_LOWPASS_MODE, count_arg, preset

BANDS = ((0.0, 0.1), (0.1, 0.3), (0.3, 0.7), (0.7, 1.3), (1.3, 2.5), (2.5, 25.0))


def record(machine: str, scenario: str, controllers: dict[str, ControllerParams],
           seeds: Sequence[int], t0: float = 5.0) -> dict[str, dict[str, np.ndarray]]:
    """Every controller x seed in one batch; per controller, arrays (n_seeds, n_ticks) of the
    truth at each tick from t0 on."""
    m = load_machine(machine)
    sc = load_scenario(scenario, m)
    names = list(controllers)
    plist = [controllers[c] for c in names for _ in seeds]
    seed_list = [s for _ in names for s in seeds]
    n = len(plist)
    sim = Simulation(m, [sc] * n, seed=seed_list, n_cases=n)
    ctl = Controller(plist)
    per = ctl.control_period
    i_l2, i_r2 = m.sensor_names.index('L2'), m.sensor_names.index('R2')
    y = np.asarray(m.sensor_positions, dtype=float)
    keys = ('phi', 'theta', 'rel', 'e_r2', 'e_l2', 'g_r2', 'g_l2', 'qL', 'qR', 'current')
    rec: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    cur = np.zeros(n)
    for k in range(1, round(sc.duration / per) + 1):
        t = k * per
        for smp in sim.advance(t, cur):
            ctl.on_sample(smp)
        cur = ctl.step(t).current
        if t < t0:
            continue
        tr = sim.truth()
        g = sim.sensor_ground()  # (n, k)
        X = sim.state()
        rec['phi'].append(np.asarray(tr.chassis_roll))
        rec['theta'].append(np.asarray(tr.boom_angle_to_ground))
        rec['rel'].append(np.asarray(tr.boom_roll))
        rec['e_r2'].append(tr.heights[:, i_r2] - m.target_height)
        rec['e_l2'].append(tr.heights[:, i_l2] - m.target_height)
        rec['g_r2'].append(g[:, i_r2])
        rec['g_l2'].append(g[:, i_l2])
        rec['qL'].append(X[IQL])
        rec['qR'].append(X[IQR])
        rec['current'].append(np.asarray(cur, dtype=float))
    arr = {k: np.stack(v, axis=1) for k, v in rec.items()}  # (n, ticks)
    arr['gamma'] = (arr['g_l2'] - arr['g_r2']) / (y[i_l2] - y[i_r2])
    # angle of the boom to the line through the ground under L2 and R2 (what the outer
    # heights' difference measures, flex included)
    arr['alpha'] = (arr['e_l2'] - arr['e_r2']) / (y[i_l2] - y[i_r2])
    ns = len(seeds)
    return {c: {k: v[j * ns:(j + 1) * ns] for k, v in arr.items()} for j, c in enumerate(names)}


def _welch(x: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    f, p = signal.welch(x, fs=fs, nperseg=1024, axis=-1)
    return f, p.mean(axis=0)


def _csd(x: np.ndarray, y: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    f, p = signal.csd(x, y, fs=fs, nperseg=1024, axis=-1)
    return f, p.mean(axis=0)


def band_std(x: np.ndarray, fs: float) -> list[float]:
    """StDev of x (mean over seeds of the variance) in each of BANDS, from the Welch PSD."""
    f, p = _welch(x - x.mean(axis=-1, keepdims=True), fs)
    df = f[1] - f[0]
    return [math.sqrt(float(np.sum(p[(f >= lo) & (f < hi)]) * df)) for lo, hi in BANDS]


def transmissibility(a: np.ndarray, b: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """H1 = S_ab / S_aa (b's response to a) and the coherence, over seeds."""
    f, saa = _welch(a, fs)
    _, sbb = _welch(b, fs)
    _, sab = _csd(a, b, fs)
    return f, np.abs(sab) / saa, np.abs(sab) ** 2 / (saa * sbb)


def _at(f: np.ndarray, v: np.ndarray, fq: float) -> float:
    return float(np.interp(fq, f, v))


def report(data: dict[str, dict[str, np.ndarray]], fs: float, y_r2: float) -> str:
    out = []
    freqs = (0.05, 0.1, 0.2, 0.3, 0.5, 1.0, 1.7, 3.0)
    out.append('Transmissibility |theta / phi| (boom absolute roll per chassis roll, H1) and '
               'coherence, by frequency:\n')
    out.append('| controller | ' + ' | '.join(f'{q} Hz' for q in freqs) + ' |')
    out.append('|' + ' --- |' * (len(freqs) + 1))
    for c, d in data.items():
        f, T, coh = transmissibility(d['phi'], d['theta'], fs)
        out.append(f'| {c} | ' + ' | '.join(f'{_at(f, T, q):.2f} ({_at(f, coh, q):.2f})'
                                             for q in freqs) + ' |')
    d0 = next(iter(data.values()))
    f, Tg, cg = transmissibility(d0['phi'], d0['gamma'], fs)
    out.append('\nThe ground line under L2-R2 (gamma) against the chassis roll, same runs: '
               '|gamma / phi| (coherence): ' + ', '.join(
                   f'{q} Hz {_at(f, Tg, q):.2f} ({_at(f, cg, q):.2f})' for q in freqs) + '.')
    band_names = [f'{lo}-{hi} Hz' for lo, hi in BANDS]
    out.append('\nBand StDev (mm for heights, mrad for angles; total = root sum of squares):\n')
    out.append('| controller | signal | ' + ' | '.join(band_names) + ' | total |')
    out.append('|' + ' --- |' * (len(BANDS) + 3))
    for c, d in data.items():
        # parts of the R2 error: the rigid attitude to the ground line (alpha, at R2's lever),
        # the flex of the right wing, what remains (the ground's own roughness between the
        # line and R2, heave, wing fold by the height control)
        # e(y) = e_mid + y alpha along the line through L2 and R2: e_R2 = e_mid + y_R2 alpha
        rigid = y_r2 * d['alpha']
        rows = (('R2 error', d['e_r2'], 1e3), ('phi chassis', d['phi'], 1e3),
                ('theta boom', d['theta'], 1e3), ('gamma ground line', d['gamma'], 1e3),
                ('theta - gamma', d['theta'] - d['gamma'], 1e3),
                ('relative roll', d['rel'], 1e3), ('flex q_R', d['qR'] - d['qR'].mean(), 1e3),
                ('R2 error: attitude part y_R2 alpha', rigid, 1e3),
                ('R2 error: mean part (e_L2 + e_R2) / 2', d['e_r2'] - rigid, 1e3))
        for name, x, sc in rows:
            b = band_std(x * sc, fs)
            out.append(f'| {c} | {name} | ' + ' | '.join(f'{v:.1f}' for v in b)
                       + f' | {math.sqrt(sum(v * v for v in b)):.1f} |')
    out.append('\nStDev of the exact R2 error over the run (mm, mean over seeds of each seed\'s '
               'StDev) and duty:\n')
    out.append('| controller | StDev R2 error | duty | mean A |')
    out.append('| --- | --- | --- | --- |')
    for c, d in data.items():
        out.append(f'| {c} | {1e3 * float(np.mean(np.std(d["e_r2"], axis=1, ddof=1))):.1f} | '
                   f'{float(np.mean(d["current"] > 1e-3)):.2f} | {float(np.mean(d["current"])):.2f} |')
    return '\n'.join(out)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='boom_roll_study.experiments.terrain_damping',
                                 description=__doc__)
    ap.add_argument('--machine', default='30m')
    ap.add_argument('--scenario', default='terrain_medium')
    ap.add_argument('--seeds', type=count_arg(1), default=4)
    ap.add_argument('--extra', action='append', default=[],
                    help='NAME=preset: another controller (config/controller_<preset>.yaml)')
    a = ap.parse_args(argv)
    try:
        return _run(a)
    except (SimError, ControllerError) as e:
        print(f'terrain_damping: {e}', file=sys.stderr)
        return 2


def _run(a: argparse.Namespace) -> int:
    est = load_params_file(preset('estimated'))
    ctls = {'0 A': ControllerParams(style='constant', default_current=0.0),
            '2 A': ControllerParams(style='constant', default_current=2.0),
            'end-stop term only': est.replace(**END_STOP_ONLY),
            'mode, LP2 ungated, kinematic': est.replace(**UNGATED_LOWPASS_MODE),
            'mode (preset)': est}
    for e in a.extra:
        name, _, p = e.partition('=')
        ctls[name] = load_params_file(preset(p))
    m = load_machine(a.machine)
    data = record(a.machine, a.scenario, ctls, list(range(a.seeds)))
    y_r2 = float(m.sensor_positions[m.sensor_names.index('R2')])
    fs = 1.0 / next(iter(ctls.values())).control_period
    print(f'## {a.scenario}, machine {a.machine}, seeds 0-{a.seeds - 1}\n')
    print(report(data, fs, y_r2))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
