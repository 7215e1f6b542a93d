"""Issue 15 experiment: the ensemble plants are loadable variants of the identified machine,
each perturbed value within its spread, and the candidates include every baseline."""
from __future__ import annotations

import numpy as np
import pytest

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


def _table(rms: bool):
    from boom_roll_study.experiments.estimated import FAMILIES, SINES, Table
    rows = {}
    for ctl, scale in (('constant 0 A', 1.0), ('estimated (preset)', 0.5)):
        for fam in (*FAMILIES, *SINES):
            row = {'r2': 0.2 * scale, 'ramp_angle': 0.02 * scale, 'chassis_roll': 0.01,
                   'chassis_rate': 0.02, 'duty': 0.0, 'mean_current': 0.0}
            if rms:
                row['rms_l2_r2'] = 0.1 * (0.8 if ctl != 'constant 0 A' else 1.0)
            rows[('30m', 'default', ctl, fam)] = row
    return Table(rows)


def test_the_summary_reports_the_rms_height_error_at_l2_and_r2_against_0_a() -> None:
    from boom_roll_study.experiments.estimated import summarise
    text = summarise(_table(rms=True))
    head = next(i for i, line in enumerate(text.splitlines()) if 'RMS height error at L2 and R2' in line)
    row = next(line for line in text.splitlines()[head:] if line.startswith('| estimated (preset) |'))
    assert row.count('0.080 (-20 %)') == 5  # every family, against 0 A's 0.100
    # a table saved before the column existed still summarises, without that table
    assert 'RMS height error' not in summarise(_table(rms=False))


@pytest.mark.parametrize('argv, says', [
    (['accuracy', '--machines', '30m', '--scenarios', 'ramp', '--models', 'foo'],
     "estimated: parameter 'estimator_model' = 'foo' invalid: allowed one of 'kinematic', 'pendulum'"),
    (['accuracy', '--machines', '30m', '--scenarios', 'nope'], "estimated: unknown scenario 'nope'"),
    (['sweep', 'bogus=1'], "estimated: --set 'bogus=1': expected NAME=VALUE"),
    (['bench', '--load', '/nonexistent/table.json'], 'estimated: --load /nonexistent/table.json: '
     'not a table written by --save'),
])
def test_bad_input_is_one_line_and_exit_2(argv, says, capsys) -> None:
    from boom_roll_study.experiments.estimated import main
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(says), err


@pytest.mark.parametrize('option', ['--plants=-1', '--ensemble=x', '--seeds=0', '--ticks=0'])
def test_counts_out_of_range_are_refused_by_argparse(option, capsys) -> None:
    from boom_roll_study.experiments.estimated import main
    with pytest.raises(SystemExit) as done:
        main(['sweep', option])
    assert done.value.code == 2
    name, value = option.split('=')
    assert f"argument {name}: '{value}': allowed an integer >= " in capsys.readouterr().err


@pytest.mark.parametrize('argv, says', [
    (['--scenario', 'nope'], "terrain_damping: unknown scenario 'nope'"),
    (['--machine', 'zz'], "terrain_damping: unknown machine 'zz'"),
])
def test_terrain_damping_answers_bad_input_in_one_line_and_exit_2(argv, says, capsys) -> None:
    from boom_roll_study.experiments.terrain_damping import main
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(says), err
