"""Every plant state over a 30 s run of each scenario kind, on four machine variants, through
the one-case (float) and the batch (array) path, plus the 48-case batch's metrics: written to
an .npz, or compared with one written before (bit for bit). For refactors that must not change
a result: run it on the old commit (`save`), then on the new (`compare`).

    python tests/benchmarks/plant_fingerprint.py save OUT.npz
    python tests/benchmarks/plant_fingerprint.py compare OLD.npz
"""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

from boom_roll_controller.params import ControllerParams as P
from boom_roll_sim.batch import Case, run_batch
from boom_roll_sim.machine import MachineParams, load_machine
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.simulation import Simulation

SCENARIOS = ('wing_raise', 'sine_3.5deg_4s', 'step_5deg', 'release_5deg', 'ramp', 'terrain_medium',
             'terrain_medium_plane', 'drive_file')


def machines() -> dict[str, MachineParams]:
    m30 = load_machine('30m')
    return {'30m': m30, '30m_cab': m30.replace(cab_enabled=True),
            '30m_bingham_tanh': m30.replace(mr_model='bingham', friction_model='tanh'),
            '36m': load_machine('36m')}


def _drive_file(tmp: Path) -> str:
    f = tmp / 'drive.csv'
    f.write_text('t,chassis_roll_deg\n' + ''.join(
        f'{0.1 * i:.1f},{3.0 * np.sin(0.1 * i * 1.7) + np.sin(0.1 * i * 5.3):.4f}\n' for i in range(320)))
    return f'drive_file:{f}'


def run(m: MachineParams, name: str, n: int) -> np.ndarray:
    s = load_scenario(name, m)
    sim = Simulation(m, s, seed=list(range(n)) if n > 1 else 0, n_cases=n)
    out = []
    for k in range(1, 1501):  # 30 s at a 50 Hz command varying through the MR table
        cur = 1.0 + np.sin(0.07 * k + np.arange(n))
        sim.advance(k * 0.02, float(cur[0]) if n == 1 else cur)
        out.append(sim.state())
    return np.stack(out)


def fingerprint() -> dict[str, np.ndarray]:
    got: dict[str, np.ndarray] = {}
    with tempfile.TemporaryDirectory() as tmp:
        drive = _drive_file(Path(tmp))
        for mname, m in machines().items():
            for sname in SCENARIOS:
                for n in (1, 3):
                    got[f'{mname}/{sname}/n{n}'] = run(m, drive if sname == 'drive_file' else sname, n)
    sines = [f'sine_{a}deg_{p}s' for a in (1.0, 2.0, 3.5) for p in (2, 3, 4, 5)]
    ctl = [P(), P(default_current=1.0, triggered_current=1.0), P(style='5'),
           P(style='5', triggered_current=1.5, hold_time=0.5, ramp_time=0.5)]
    for i, r in enumerate(run_batch([Case(s_, c) for s_ in sines for c in ctl])):
        for k, v in r.metrics.items():
            got[f'batch48/{i}/{k}'] = np.asarray(v)
    return got


def main(argv: list[str]) -> int:
    if len(argv) != 2 or argv[0] not in ('save', 'compare'):
        print(__doc__)
        return 2
    got = fingerprint()
    if argv[0] == 'save':
        np.savez_compressed(argv[1], **got)
        print(f'{len(got)} arrays written to {argv[1]}')
        return 0
    old = dict(np.load(argv[1]))
    if set(old) != set(got):
        print(f'different keys: only old {sorted(set(old) - set(got))[:5]}, only new {sorted(set(got) - set(old))[:5]}')
        return 1
    diff = [k for k in old if not np.array_equal(old[k], got[k], equal_nan=True)]
    for k in diff[:20]:
        print(f'{k}: max |diff| {np.nanmax(np.abs(old[k] - got[k]))}')
    print(f'{len(old)} arrays compared, {len(old) - len(diff)} bit-identical, {len(diff)} differ')
    return 1 if diff else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
