"""experiment --machine: one named machine instead of the GPS and IMU pair, refused for an
unknown machine or over the committed results, and the default run unchanged."""
from __future__ import annotations

import re

import pytest

from boom_roll_sim.errors import MachineError
from boom_roll_study.experiments.cli import main
from boom_roll_study.experiments.common import MACHINE_TEXT, MACHINES, machine_set, source_docs_dir

PRODUCED = re.compile(r'^Produced by `[^`]*`; [0-9.]+ s wall for this section\.$', re.MULTILINE)


def _ramp_rows(md: str) -> dict[str, list[str]]:
    """The ramp's summary rows by (machine label, setting): every cell after those two."""
    rows = [[c.strip() for c in line.strip('|').split('|')] for line in md.splitlines()
            if line.startswith('| GPS (') or line.startswith('| IMU (')]
    return {f'{r[0]} / {r[1]}': r[2:] for r in rows}


def test_machine_set_default_and_named():
    assert machine_set(None) == (MACHINES, MACHINE_TEXT)
    assert machine_set('30m_terrain') == ({'GPS': '30m_terrain'},
                                          {'GPS': 'GPS (`30m_terrain`, 10 Hz)'})
    assert machine_set('30m_imu') == ({'GPS': '30m_imu'}, {'GPS': 'IMU (`30m_imu`, 100 Hz)'})
    with pytest.raises(MachineError, match=r"unknown machine 'nope'.*known: \[.*'30m_balanced'"):
        machine_set('nope')


def test_unknown_machine_is_refused_in_one_line_naming_the_known(tmp_path, capsys):
    assert main(['1', '--machine', 'nope', '--docs', str(tmp_path), '--no-progress']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1
    assert re.match(r"experiment: unknown machine 'nope': .*known: \['30m', '30m_balanced', "
                    r"'30m_imu', '30m_terrain', '30m_wing', '36m'\]", err)
    assert not (tmp_path / 'results.md').exists()


def test_machine_is_refused_over_the_committed_results(capsys):
    docs = source_docs_dir()
    before = (docs / 'results.md').read_bytes()
    assert main(['5', '--machine', '30m_wing', '--docs', str(docs), '--no-progress']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1
    assert re.match(r'experiment: --machine 30m_wing: writes to \./experiment_results or another '
                    r'--docs DIR, not over the committed .*results\.md', err)
    assert (docs / 'results.md').read_bytes() == before


def test_the_ramp_by_default_is_the_committed_section_and_a_bracket_plant_differs(tmp_path):
    default, bracket = tmp_path / 'default', tmp_path / 'terrain'
    assert main(['5', '--docs', str(default), '--no-progress']) == 0
    ours = (default / 'results' / 'exp5.md').read_text(encoding='utf-8')
    committed = (source_docs_dir() / 'results' / 'exp5.md').read_text(encoding='utf-8')
    # the same section byte for byte, but for the line naming the command and its wall time
    assert PRODUCED.sub('', ours) == PRODUCED.sub('', committed)
    assert 'Produced by `experiment 5 --no-progress`' in ours

    assert main(['5', '--machine', '30m_terrain', '--docs', str(bracket), '--no-progress']) == 0
    md = (bracket / 'results' / 'exp5.md').read_text(encoding='utf-8')
    assert 'Produced by `experiment 5 --machine 30m_terrain --no-progress`' in md
    assert '### GPS (`30m_terrain`, 10 Hz)' in md and '30m_imu' not in md
    assert 'against constant 0 A, on GPS (`30m_terrain`, 10 Hz).' in md
    assert '**This run: every section on the machine `30m_terrain` alone**' in (
        bracket / 'results.md').read_text(encoding='utf-8')
    assert '**This run' not in (default / 'results.md').read_text(encoding='utf-8')
    rows, base = _ramp_rows(md), _ramp_rows(ours)
    assert list(rows) == ['GPS (`30m_terrain`, 10 Hz) / constant',
                          'GPS (`30m_terrain`, 10 Hz) / style 5 (field)']
    for setting in ('constant', 'style 5 (field)'):
        plant = rows[f'GPS (`30m_terrain`, 10 Hz) / {setting}']
        ref = base[f'GPS (`30m`, 10 Hz) / {setting}']
        # the plant's suspension, tyres and dampers are its own: so are the boom's figures
        assert plant[0] != ref[0] and plant[4] != ref[4]  # max boom angle to ground, exact R2
    assert (bracket / 'results' / 'exp5_ramp_gps.png').stat().st_size > 5000
    assert not (bracket / 'results' / 'exp5_ramp_imu.png').exists()
