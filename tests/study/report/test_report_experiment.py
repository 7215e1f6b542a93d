"""experiment on the reduced grid: sections and figures written, results.md assembled from
them, and the numbers consistent with each other and with the batch runs."""
from __future__ import annotations

import math
import re

import pytest

from boom_roll_study.experiments.cli import NAMES, experiment_id, main
from boom_roll_study.report.errors import ReportError


@pytest.mark.parametrize('name,ids', [('1', ['1']), ('timing', ['3']), ('skyhook', ['6']),
                                      ('all', list(NAMES))])
def test_names_and_aliases(name, ids):
    assert experiment_id(name) == ids


def test_unknown_experiment(capsys):
    with pytest.raises(ReportError, match="unknown experiment 'seven'; known: all, 1 "):
        experiment_id('seven')
    assert main(['seven']) == 2


def _table_rows(md: str, first_cell: str) -> list[list[str]]:
    return [[c.strip() for c in l.strip('|').split('|')] for l in md.splitlines()
            if l.startswith(f'| {first_cell}')]


def test_wing_trigger_and_constant_current_quick(tmp_path, capsys):
    assert main(['1', '--quick', '--docs', str(tmp_path), '--no-progress']) == 0
    assert main(['constant-current', '--quick', '--docs', str(tmp_path), '--no-progress']) == 0
    results = (tmp_path / 'results.md').read_text()
    assert results.index('Experiment 1') < results.index('Experiment 4')
    exp1 = (tmp_path / 'results' / 'exp1.md').read_text()
    r2 = [float(row[2].split()[0]) for row in _table_rows(exp1, '')
          if re.match(r'^\d', row[0]) and len(row) == 5]
    assert len(r2) == 3 and r2[0] > r2[1] > r2[2]  # more wing damping, less StDev R2
    exp4 = (tmp_path / 'results' / 'exp4.md').read_text()
    wing = exp4.split('### terrain_medium')[0]
    zero, one = (float(_table_rows(wing, f'{c} A')[0][1].split()[0]) for c in ('0', '1'))
    assert one < zero  # 1 A constant lowers StDev R2 in the wing raise
    assert 'Produced by `experiment 1 --quick --no-progress`' in exp1
    for png in ('exp1_wing_trigger.png', 'exp4_wing_raise.png', 'exp4_terrain_medium.png'):
        assert (tmp_path / 'results' / png).stat().st_size > 5000
        assert f'results/{png}' in results
    assert 'wall' in capsys.readouterr().out


def test_ramp_events_quick(tmp_path):
    assert main(['5', '--quick', '--docs', str(tmp_path), '--no-progress']) == 0
    exp5 = (tmp_path / 'results' / 'exp5.md').read_text()
    events = _table_rows(exp5, '1 ')
    assert len(events) == 2 and all('at' in e[1] for e in events)  # one table per machine
    assert exp5.index('### GPS (`30m`') < exp5.index('### IMU (`30m_imu`')
    for m in ('gps', 'imu'):
        assert (tmp_path / 'results' / f'exp5_ramp_{m}.png').stat().st_size > 5000


@pytest.mark.parametrize('scenario,exact', [('sine_3.5deg_4s', True), ('sine_1deg_2s', True),
                                            ('step_5deg', True), ('ramp', True),
                                            ('release_5deg', True), ('wing_raise', False),
                                            ('terrain_medium', False)])
def test_r2_source_per_scenario(scenario, exact):
    from boom_roll_study.experiments.common import EXACT_R2, MEASURED_R2, r2_key, uses_exact_r2

    assert uses_exact_r2(scenario) is exact
    assert r2_key(scenario) == (EXACT_R2 if exact else MEASURED_R2)


def test_exact_r2_is_what_the_dropouts_hide():
    # On the sine at 0 A the ultrasonic loses R2 out of range; the StDev of what is left is
    # smaller than that of the exact height, which is why the experiments report the exact one.
    from boom_roll_controller.params import ControllerParams
    from boom_roll_sim.batch import Case, run_batch
    from boom_roll_study.experiments.common import exact_std_r2

    sine, wing = run_batch([Case('sine_3.5deg_4s', ControllerParams(), duration=10.0),
                            Case('wing_raise', ControllerParams())], truth=True)
    assert sine.metrics['r2_dropouts'] > 0
    assert exact_std_r2(sine) > 1.1 * sine.metrics['std_r2_height_m']
    # without dropouts the exact (100 Hz) and measured (20 Hz, noisy) StDevs agree closely
    assert wing.metrics['r2_dropouts'] == 0
    assert exact_std_r2(wing) == pytest.approx(wing.metrics['std_r2_height_m'], rel=0.03)
    no_truth = run_batch([Case('wing_raise', ControllerParams(), duration=1.0)])[0]
    assert math.isnan(exact_std_r2(no_truth))


def test_styles_quick_has_both_machines_and_the_exact_r2_of_a_direct_run(tmp_path):
    from boom_roll_controller.params import ControllerParams
    from boom_roll_sim.batch import Case, run_batch
    from boom_roll_study.experiments.common import exact_std_r2

    assert main(['styles', '--quick', '--docs', str(tmp_path), '--no-progress']) == 0
    exp2 = (tmp_path / 'results' / 'exp2.md').read_text()
    header = [l for l in exp2.splitlines() if l.startswith('| setting')][0]
    assert '`30m`' in header and '`30m_imu`' in header
    row = _table_rows(exp2, 'constant 0 A')[0]
    direct = run_batch([Case('sine_3.5deg_4s', ControllerParams(), seed=s, duration=10.0,
                             machine=m) for m in ('30m', '30m_imu') for s in (0, 1)], truth=True)
    for cell, runs in zip(row[1:3], (direct[:2], direct[2:])):
        expected = sum(exact_std_r2(r) for r in runs) / 2 * 1e3
        assert float(cell.split()[0]) == pytest.approx(expected, abs=0.06), cell
    for name in ('style 5', 'constant 2 A'):
        assert len(_table_rows(exp2, name)[0]) == 4


@pytest.mark.timeout(120)
def test_graph_rows_carry_the_case_to_the_bench():
    # The batch case's machine, seed and every controller field reach the node graph: the
    # graph run of a short wing-trigger case equals the batch run.
    from boom_roll_sim.batch import Case, run_batch
    from boom_roll_study.experiments.common import wing_rate
    from boom_roll_study.experiments.graph import graph_rows

    case = Case('wing_raise', wing_rate(88.0)[0], seed=1, duration=2.0, machine='30m_imu')
    rows = graph_rows('1', run_batch([case])[0])
    by_key = {r[4]: r for r in rows}
    assert all(r[2] == '30m_imu' and r[3] == 'wing' for r in rows)
    assert float(by_key['trigger_duty_cycle'][5]) > 10.0  # the trigger fired: not vacuous
    for r in rows:
        if r[4] == 'damper commands':  # the node adds messages on state changes, never fewer
            assert int(r[6]) >= int(r[5]) >= round(2.0 / 0.02), r
        else:
            assert r[5] == r[6] and float(r[7]) < 1e-9, r


@pytest.mark.parametrize('scenario,seconds', [('wing_raise', None), ('terrain_medium', 20.0)])
def test_measured_r2_scenarios_keep_r2_in_range(scenario, seconds):
    # The rule behind r2_key: where the experiments report the ultrasonic R2, it stays in range
    # at the softest and the stiffest damper, so nothing is hidden by dropouts.
    from boom_roll_controller.params import ControllerParams
    from boom_roll_sim.batch import Case, run_batch
    from boom_roll_study.experiments.common import uses_exact_r2

    assert not uses_exact_r2(scenario)
    runs = run_batch([Case(scenario, ControllerParams(default_current=c), seed=s, duration=seconds)
                      for c in (0.0, 2.0) for s in (0, 1)])
    assert all(r.metrics['r2_dropouts'] == 0 for r in runs)
    assert all(r.metrics['std_r2_height_m'] > 0.02 for r in runs)  # a real signal, not a constant
