"""Issue 15 experiment: the ensemble plants are loadable variants of the identified machine,
each perturbed value within its spread, and the candidates include every baseline."""
from __future__ import annotations

import numpy as np

from boom_roll_sim.machine import load_machine
from boom_roll_study.experiments.estimated import ENSEMBLE_CONTROLLERS, PERTURB, candidates, machine_file


def test_ensemble_members_are_valid_perturbed_machines(tmp_path) -> None:
    base = load_machine('30m')
    rng = np.random.default_rng(15)
    moved = set()
    for i in range(5):
        m = load_machine(machine_file(tmp_path, '30m', i, rng))
        for name, spread in PERTURB:
            b, v = getattr(base, name), getattr(m, name)
            tol = 0.01 if name == 'gps_latency' else 1e-9  # latency is rounded to the 0.01 s grid
            assert abs(v - b) <= spread * abs(b) + tol, name
            moved.add(name) if v != b else None
        assert m.sensor_names == base.sensor_names  # everything else is the base machine's
    assert len(moved) >= len(PERTURB) - 1


def test_candidates_cover_the_baselines() -> None:
    c = candidates(quick=True)
    for name in ('constant 0 A', 'constant 2 A', 'style 5 field', 'skyhook', *ENSEMBLE_CONTROLLERS):
        assert name in c
    assert c['style 5 field'].style == '5' and c['estimated (preset)'].style == 'estimated'


def test_accuracy_runs_both_estimator_models_side_by_side(capsys) -> None:
    from boom_roll_study.experiments.estimated import main
    assert main(['accuracy', '--machines', '30m', '--scenarios', 'ramp', '--markdown']) == 0
    rows = [r for r in capsys.readouterr().out.splitlines() if r.startswith('| 30m ramp |')]
    assert [r.split('|')[2].strip() for r in rows] == ['kinematic', 'pendulum']
    # column 6: the boom rate to ground, 'rms / truth StDev, lag'
    rms = [float(r.split('|')[6].split('/')[0]) for r in rows]
    assert rms[1] < 0.5 * rms[0], rows
