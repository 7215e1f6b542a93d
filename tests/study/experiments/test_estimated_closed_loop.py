"""Closed loop on the simulator (GPS machine, default plant): the preset's mode term stays
passive on a small, fast scripted sine, where the passive boom is isolated and an always-on
low-passed mode term drags it along, and still acts on terrain."""
from __future__ import annotations

import numpy as np

from boom_roll_controller.params import ControllerParams, load_params_file
from boom_roll_sim.batch import Case
from boom_roll_sim.sweep import run_cases
from boom_roll_study.experiments.estimated import UNGATED_LOWPASS_MODE, metrics, preset


def test_preset_is_passive_on_a_small_fast_sine_and_acts_on_terrain() -> None:
    ctls = {'0 A': ControllerParams(style='constant', default_current=0.0),
            'preset': load_params_file(preset('estimated')),
            'ungated lowpass': load_params_file(preset('estimated')).replace(**UNGATED_LOWPASS_MODE)}
    keys = [(c, sc, seed) for sc, seeds in (('sine_1deg_2s', (0,)), ('terrain_medium', (0, 1)))
            for seed in seeds for c in ctls]
    res = run_cases([Case(scenario=sc, controller=ctls[c], seed=seed) for c, sc, seed in keys],
                    workers=1, truth=True)
    m = {k: metrics(r) for k, r in zip(keys, res)}
    sine = {c: m[(c, 'sine_1deg_2s', 0)] for c in ctls}
    # terrain: the mean over two seeds (one pass of 60 s is a short sample of a random surface)
    terrain = {c: {q: float(np.mean([m[(c, 'terrain_medium', s)][q] for s in (0, 1)]))
                   for q in ('r2', 'duty')} for c in ctls}
    # the sine: near passive (0 A 0.061 m; ungated lowpass 0.199 m, +224 %)
    assert sine['preset']['r2'] < 1.05 * sine['0 A']['r2'], sine
    assert sine['preset']['duty'] < 0.05, sine
    assert sine['ungated lowpass']['r2'] > 1.5 * sine['0 A']['r2'], sine
    # terrain: it acts, and lowers the height error below 0 A's
    assert terrain['preset']['duty'] > 0.2, terrain
    assert terrain['preset']['r2'] < 0.95 * terrain['0 A']['r2'], terrain
