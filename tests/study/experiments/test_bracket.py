"""`experiment bracket`: the plants carried onto every machine, the targets' verdicts and the
best constant from a table of results, and bad options refused in one line with exit 2."""
from __future__ import annotations

import re

import numpy as np
import pytest

from boom_roll_sim.machine import load_machine
from boom_roll_study.experiments.bracket import controllers, estimated_for
from boom_roll_study.experiments.bracket_plants import (
    PERTURB,
    bracket_plants,
    carried,
    plant_label,
)
from boom_roll_study.experiments.bracket_table import Results, tables, verdict
from boom_roll_study.experiments.cli import main as experiment

K40 = 'docs/model_structure/machine_k40.yaml'


@pytest.fixture
def k40(tmp_path):
    path = tmp_path / 'machine_k40.yaml'
    path.write_text('name: k40\nextends: 30m\nparameters:\n  centering_stiffness: '
                    "{value: 1000000.0, unit: 'N*m/rad', source: estimated (test)}\n")
    return str(path)


def test_a_plant_is_carried_onto_each_machine_as_a_factor(tmp_path, k40) -> None:
    assert plant_label(K40) == 'k40' and plant_label('30m_terrain') == '30m_terrain'
    ratio = 1e6 / load_machine('30m').centering_stiffness
    assert set(carried(k40, '36m')) == {'centering_stiffness'}
    plants = bracket_plants(tmp_path, ['30m_imu', '36m'], ['30m', k40], ensemble=2)
    assert [(p.machine, p.plant, p.member) for p in plants][:3] == [
        ('30m_imu', '30m', 'nominal'), ('30m_imu', '30m', 'ens0'), ('30m_imu', '30m', 'ens1')]
    by = {(p.machine, p.plant, p.member): load_machine(p.path) for p in plants}
    m36 = load_machine('36m')
    assert by[('36m', 'k40', 'nominal')].centering_stiffness == pytest.approx(
        m36.centering_stiffness * ratio)
    assert by[('36m', '30m', 'nominal')] == m36.__class__(**{**m36.__dict__,
                                                              'name': '36m-30m'})
    assert by[('30m_imu', 'k40', 'nominal')].imu_enabled  # the machine's own change stays
    for (mach, plant, mem), m in by.items():
        nominal = by[(mach, plant, 'nominal')]
        for name, spread in PERTURB:
            tol = 0.01 if name == 'gps_latency' else 1e-9
            assert abs(getattr(m, name) - getattr(nominal, name)) <= (
                spread * abs(getattr(nominal, name)) + tol), (mach, plant, mem, name)
    assert by[('36m', 'k40', 'ens0')] != by[('36m', 'k40', 'ens1')]


def test_the_estimated_preset_is_generated_from_the_nominal_plant(tmp_path, k40) -> None:
    plants = bracket_plants(tmp_path, ['30m'], [k40], ensemble=1)
    ens = plants[1]
    assert ens.member == 'ens0' and ens.nominal == plants[0].path
    ctl = controllers(ens, [2.0], ['estimated_mode_max_current=2.0'])
    assert list(ctl) == ['constant 0 A', 'constant 2 A', 'style 5 field', 'tuned', 'skyhook',
                         'estimated', 'estimated estimated_mode_max_current=2.0']
    assert ctl['estimated'].estimator_centering_stiffness == 1e6
    assert ctl['estimated estimated_mode_max_current=2.0'].estimated_mode_max_current == 2.0
    assert estimated_for('36m').estimator_boom_inertia != estimated_for('30m').estimator_boom_inertia


@pytest.mark.parametrize(('vs0', 'vs_best', 'chassis', 'expected'), [
    ([-0.2, -0.1], [-0.1, 0.02], [0.0, 0.1], 'meets'),
    ([-0.2, 0.004], [0.0], [0.0], 'tie with 0 A'),
    ([-0.2, 0.006], [0.0], [0.0], 'above 0 A'),
    ([-0.2], [0.021], [0.101], '> best constant + 2 %, chassis > +10 %'),
])
def test_the_verdict_takes_the_worst_member(vs0, vs_best, chassis, expected) -> None:
    assert verdict(vs0, vs_best, chassis) == expected


def _results() -> Results:
    r2 = {'constant 0 A': (0.20, 0.22), 'constant 2 A': (0.15, 0.16), 'estimated': (0.152, 0.17)}
    return Results({('30m', 'k40', mem, c, 'medium'): (v[i], 0.01 * (1.2 if c == 'estimated' else 1), 0.0)
                    for c, v in r2.items() for i, mem in enumerate(('nominal', 'ens0'))})


def test_the_tables_compare_each_member_with_its_own_baseline_and_best_constant() -> None:
    res = _results()
    assert res.best_constant('30m', 'k40', 'medium') == 'constant 2 A'
    assert res.changes('30m', 'k40', 'estimated', 'medium') == pytest.approx([-0.24, 0.17 / 0.22 - 1])
    text = tables(res)
    row = next(line for line in text.splitlines() if line.startswith('| k40 | medium | estimated |'))
    worst_vs_best = 100 * (0.17 / 0.16 - 1)
    assert f'+{worst_vs_best:.1f}' in row
    assert row.rstrip(' |').endswith('> best constant + 2 %, chassis > +10 %')
    assert '| k40 | medium | 200 mm | 2 A: ' in text
    assert np.isfinite(worst_vs_best)


@pytest.mark.parametrize(('argv', 'match'), [
    (['--currents', '3'], r"--currents '3': allowed comma-separated values in \(0, 2\]"),
    (['--machines', 'bogus'], r"unknown machine 'bogus'"),
    (['--presets', 'style5'], r"--presets 'style5': allowed style 5 field, tuned, skyhook, estimated"),
    (['--variant', 'estimated_mode_gain=-1'], r'estimated_mode_gain'),
    (['--ensemble', '-1'], r'--ensemble -1 / --seeds 1: allowed >= 0 / >= 1'),
])
def test_bad_options_are_refused_in_one_line(capsys, argv, match) -> None:
    assert experiment(['bracket', *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith('experiment bracket: ')
    assert re.search(match, err), err


def test_a_saved_table_is_summarised_again(tmp_path, capsys) -> None:
    bad = tmp_path / 'bad.json'
    bad.write_text('[1, 2')
    assert experiment(['bracket', '--load', str(bad)]) == 2
    assert '--load' in capsys.readouterr().err
