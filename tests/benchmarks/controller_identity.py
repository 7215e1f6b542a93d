"""Controller outputs as fingerprints, to show a refactoring of the controller left them equal.

Runs every shipped controller preset (and the chassis styles 2-6 on the style 5 field preset,
the estimated preset on both estimator models) on one scenario of every kind on the GPS and the
IMU machine, closed loop as the batch runs them, and records every tick's full ControlOutput
(currents, rates, modes, trigger names, fail-safe reasons, counters, the estimator's values)
and a `peek` before every fifth step. Prints one SHA-256 per case and one over all:

    python tests/benchmarks/controller_identity.py --save /tmp/before.json   # on the old code
    python tests/benchmarks/controller_identity.py --compare /tmp/before.json

--compare exits 1 and names the cases whose outputs differ.

--backends runs the controllers twice, the core on its numpy path (the reference) and on its
compiled kernels ($BOOM_ROLL_CONTROLLER_CORE), and prints how many cases differ at all, the
ticks where a non-float output (mode, trigger, fail-safe, counters) differs, and the largest
difference of a float output relative to that output's largest magnitude in the case:

    python tests/benchmarks/controller_identity.py --backends [--only estimated]
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from boom_roll_controller.core import Controller, ControlOutput
from boom_roll_controller.params import ControllerParams, load_params_file
from boom_roll_controller.presets import config_file
from boom_roll_sim.batch import closed_loop
from boom_roll_sim.machine import load_machine
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.simulation import Simulation

PRESETS = ('constant', 'wing', 'style5_field', 'skyhook', 'tuned', 'tuned_imu', 'estimated')
SCENARIOS = ('wing_raise', 'sine_3.5deg_4s', 'sine_1deg_2s', 'step_5deg', 'release_5deg', 'ramp',
             'terrain_medium')
MACHINES = ('30m', '30m_imu')
DURATION = 20.0  # s at most per run: every kind's event and its settling


def controllers() -> dict[str, ControllerParams]:
    """The candidates, by name."""
    out = {name: load_params_file(config_file(f'controller_{name}.yaml')) for name in PRESETS}
    for style in ('2', '3', '4', '6'):
        out[f'style{style}'] = out['style5_field'].replace(style=style)
    out['style5_wing'] = out['style5_field'].replace(wing_trigger=True)
    out['estimated_kinematic'] = out['estimated'].replace(estimator_model='kinematic')
    out['estimated_pendulum'] = out['estimated'].replace(estimator_model='pendulum')
    out['skyhook_onoff'] = out['skyhook'].replace(skyhook_mode='onoff')
    return out


def _fields(out: ControlOutput) -> list[Any]:
    names = ('current', 'damping_rate', 'mode', 'failsafe', 'terrain_severity', 'gate_open',
             'chassis_rate_filtered', 'boom_rate_to_ground_filtered', 'duty_cycle', 'trigger_count',
             'failsafe_count', 'messages_received', 'messages_rejected', 'est_chassis_roll',
             'est_chassis_rate', 'est_boom_angle_to_ground', 'est_boom_rate_to_ground',
             'est_mode_gate_open')
    return [getattr(out, n, None) for n in names] + [out.trigger, out.failsafe_reason]


class RecordingController(Controller):
    """A Controller that hashes every output of step (and of a peek before every fifth)."""

    def __init__(self, params: Sequence[ControllerParams], keep: bool = False) -> None:
        super().__init__(params)
        self.hashes = [hashlib.sha256() for _ in params]
        # every output kept as well (keep): per case, per output, floats and the others
        self.floats: list[list[list[float]]] | None = [[] for _ in params] if keep else None
        self.others: list[list[str]] = [[] for _ in params]

    def _feed(self, out: ControlOutput) -> None:
        for i, h in enumerate(self.hashes):
            row: list[float] = []
            for v in _fields(out):
                if v is None:
                    h.update(b'-')
                elif isinstance(v, tuple):
                    h.update(repr(v[i]).encode())
                else:
                    a = np.ascontiguousarray(np.asarray(v)[i])
                    h.update(a.tobytes())
                    if self.floats is not None and a.dtype.kind == 'f':
                        row += a.ravel().tolist()
                    elif self.floats is not None:
                        self.others[i].append(repr(a.tolist()))
            if self.floats is not None:
                self.floats[i].append(row)

    def step(self, now: float) -> ControlOutput:
        if self.state.ticks % 5 == 0:
            self._feed(self.peek(now))
        out = super().step(now)
        self._feed(out)
        return out


def fingerprints(only: str = '', seconds: float = DURATION) -> dict[str, str]:
    """SHA-256 of every case's outputs, keyed machine|scenario|controller (the controllers
    whose name contains `only`; runs of `seconds` at most)."""
    return {k: rc.hashes[i].hexdigest() for k, (rc, i) in _runs(only, seconds, False).items()}


def _runs(only: str, seconds: float, keep: bool) -> dict[str, tuple[RecordingController, int]]:
    """Every case closed loop: its recording controller and its index there, keyed as
    `fingerprints` keys them."""
    ctl = {k: v for k, v in controllers().items() if only in k}
    names = list(ctl)
    out: dict[str, tuple[RecordingController, int]] = {}
    for mname in MACHINES:
        machine = load_machine(mname)
        for sname in SCENARIOS:
            scen = load_scenario(sname, machine)
            dur = min(scen.duration, seconds)
            sim = Simulation(machine, [scen] * len(names), seed=[0] * len(names),
                             n_cases=len(names))
            rc = RecordingController([ctl[n] for n in names], keep)
            closed_loop(sim, rc, dur, record=False)
            for i, n in enumerate(names):
                out[f'{mname}|{sname}|{n}'] = (rc, i)
    return out


def compare_backends(only: str, seconds: float) -> int:
    """Print how the compiled core's outputs differ from the numpy path's (see --backends)."""
    runs = {}
    for backend in ('numpy', 'compiled'):
        os.environ['BOOM_ROLL_CONTROLLER_CORE'] = backend
        runs[backend] = _runs(only, seconds, True)
    differ, flips, worst, where = 0, 0, 0.0, ''
    for key, (rc, i) in runs['numpy'].items():
        rc2, j = runs['compiled'][key]
        if rc.hashes[i].digest() == rc2.hashes[j].digest():
            continue
        differ += 1
        flips += sum(a != b for a, b in zip(rc.others[i], rc2.others[j], strict=True))
        assert rc.floats is not None and rc2.floats is not None
        a, b = np.array(rc.floats[i]), np.array(rc2.floats[j])
        with np.errstate(invalid='ignore'):
            scale = np.nanmax(np.abs(a), axis=0)
            rel = np.nanmax(np.abs(a - b), axis=0) / np.where(scale > 0.0, scale, 1.0)
        if np.nanmax(rel) > worst:
            worst, where = float(np.nanmax(rel)), key
    print(f'compiled against numpy: {len(runs["numpy"])} cases, {differ} differ; non-float outputs '
          f'differing: {flips}; largest difference of a float output, relative to its largest '
          f'magnitude in the case: {worst:.2e}' + (f' ({where})' if where else ''))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--save', type=Path, help='write the fingerprints (JSON) here')
    ap.add_argument('--compare', type=Path, help='compare with fingerprints written by --save')
    ap.add_argument('--only', default='', help='the controllers whose name contains this (comparing them only)')
    ap.add_argument('--seconds', type=float, default=DURATION, help='run length at most (s)')
    ap.add_argument('--backends', action='store_true',
                    help="the compiled core's outputs against the numpy path's (no fingerprints)")
    a = ap.parse_args(argv)
    if a.backends:
        return compare_backends(a.only, a.seconds)
    fp = fingerprints(a.only, a.seconds)
    total = hashlib.sha256(json.dumps(fp, sort_keys=True).encode()).hexdigest()
    print(f'{len(fp)} cases, all outputs: {total}')
    if a.save:
        a.save.write_text(json.dumps(fp, indent=1, sort_keys=True) + '\n', encoding='utf-8')
    if a.compare:
        ref = json.loads(a.compare.read_text(encoding='utf-8'))
        if a.only or a.seconds != DURATION:
            ref = {k: v for k, v in ref.items() if k in fp}
        diff = sorted(k for k in ref.keys() | fp.keys() if ref.get(k) != fp.get(k))
        print(f'against {a.compare}: {len(ref)} cases, {len(diff)} differ'
              + ('' if not diff else ': ' + ', '.join(diff)))
        return 1 if diff else 0
    return 0


if __name__ == '__main__':
    sys.exit(main())
