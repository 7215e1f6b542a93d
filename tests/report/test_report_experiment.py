"""experiment on the reduced grid: sections and figures written, results.md assembled from
them, and the numbers consistent with each other and with the batch runs."""
from __future__ import annotations

import re

import pytest

from boom_roll_sim.report.errors import ReportError
from boom_roll_sim.report.experiment import NAMES, experiment_id, main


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
    assert events and 'at' in events[0][1]
    assert (tmp_path / 'results' / 'exp5_ramp.png').is_file()
