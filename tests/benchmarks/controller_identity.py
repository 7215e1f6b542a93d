"""Controller outputs as fingerprints, to show a refactoring of the controller left them equal.

Runs every shipped controller preset (and the chassis styles 2-6 on the style 5 field preset,
the estimated preset on both estimator models) on one scenario of every kind on the GPS and the
IMU machine, closed loop as the batch runs them, and records every tick's full ControlOutput
(currents, rates, modes, trigger names, fail-safe reasons, counters, the estimator's values)
and a `peek` before every fifth step. Prints one SHA-256 per case and one over all:

    python tests/benchmarks/controller_identity.py --save /tmp/before.json   # on the old code
    python tests/benchmarks/controller_identity.py --compare /tmp/before.json

--compare exits 1 and names the cases whose outputs differ.
"""
from __future__ import annotations

import argparse
import hashlib
import json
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

    def __init__(self, params: Sequence[ControllerParams]) -> None:
        super().__init__(params)
        self.hashes = [hashlib.sha256() for _ in params]

    def _feed(self, out: ControlOutput) -> None:
        for i, h in enumerate(self.hashes):
            for v in _fields(out):
                if v is None:
                    h.update(b'-')
                elif isinstance(v, tuple):
                    h.update(repr(v[i]).encode())
                else:
                    h.update(np.ascontiguousarray(np.asarray(v)[i]).tobytes())

    def step(self, now: float) -> ControlOutput:
        if self.state.ticks % 5 == 0:
            self._feed(self.peek(now))
        out = super().step(now)
        self._feed(out)
        return out


def fingerprints(only: str = '', seconds: float = DURATION) -> dict[str, str]:
    """SHA-256 of every case's outputs, keyed machine|scenario|controller (the controllers
    whose name contains `only`; runs of `seconds` at most)."""
    ctl = {k: v for k, v in controllers().items() if only in k}
    names = list(ctl)
    out: dict[str, str] = {}
    for mname in MACHINES:
        machine = load_machine(mname)
        for sname in SCENARIOS:
            scen = load_scenario(sname, machine)
            dur = min(scen.duration, seconds)
            sim = Simulation(machine, [scen] * len(names), seed=[0] * len(names),
                             n_cases=len(names))
            rc = RecordingController([ctl[n] for n in names])
            closed_loop(sim, rc, dur, record=False)
            for n, h in zip(names, rc.hashes, strict=True):
                out[f'{mname}|{sname}|{n}'] = h.hexdigest()
    return out


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--save', type=Path, help='write the fingerprints (JSON) here')
    ap.add_argument('--compare', type=Path, help='compare with fingerprints written by --save')
    ap.add_argument('--only', default='', help='the controllers whose name contains this (comparing them only)')
    ap.add_argument('--seconds', type=float, default=DURATION, help='run length at most (s)')
    a = ap.parse_args(argv)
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
