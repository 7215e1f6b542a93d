"""stationary-test: sim replicates and group table; the machine path refuses without both a
configured wing valve command ID and --allow-wing-commands."""
from __future__ import annotations

import re

import pytest

from boom_roll_study.report.errors import ReportError, WingCommandRefused
from boom_roll_study.stationary import (EXIT_REFUSED, MachinePermission,
                                             check_machine_permission, main, parse_can_id,
                                             wing_valve_id_from_mapping)


@pytest.mark.parametrize('vid,allow,match', [
    (None, False, 'no wing valve command ID is configured.*--allow-wing-commands was not given'),
    (None, True, r'no wing valve command ID is configured[^;]*\. Without both'),
    (0x18FF1234, False, r'refused: --allow-wing-commands was not given\.'),
])
def test_machine_path_refused_without_both(vid, allow, match):
    with pytest.raises(WingCommandRefused, match=match):
        check_machine_permission(MachinePermission(vid, 'test', allow))


def test_machine_path_passes_the_check_with_both():
    check_machine_permission(MachinePermission(0x18FF1234, '--wing-valve-id', True))


@pytest.mark.parametrize('args,err', [
    (['--on-machine'], 'no wing valve command ID'),
    (['--on-machine', '--allow-wing-commands'], 'no wing valve command ID'),
    (['--on-machine', '--wing-valve-id', '0x18FF1234'], '--allow-wing-commands was not given'),
    (['--on-machine', '--wing-valve-id', '0x18FF1234', '--allow-wing-commands'],
     'not implemented in this version; nothing was sent'),
])
def test_machine_cli_never_runs_the_valve(args, err, capsys):
    assert main(args) == EXIT_REFUSED
    assert err in capsys.readouterr().err


def test_wing_valve_id_from_the_bridge_mapping(tmp_path, capsys):
    with_id = tmp_path / 'with.yaml'
    with_id.write_text('dbc: x.dbc\nwing_valve: {id: "0x0CFE2051"}\n')
    without = tmp_path / 'without.yaml'
    without.write_text('dbc: x.dbc\n')
    assert wing_valve_id_from_mapping(with_id) == (0x0CFE2051, f'{with_id}: wing_valve.id')
    assert wing_valve_id_from_mapping(without)[0] is None
    assert main(['--on-machine', '--bridge-config', str(without), '--allow-wing-commands']) == EXIT_REFUSED
    assert 'no wing valve command ID' in capsys.readouterr().err
    assert main(['--on-machine', '--bridge-config', str(with_id), '--allow-wing-commands']) == EXIT_REFUSED
    assert '0xCFE2051' in capsys.readouterr().err


@pytest.mark.parametrize('raw,match', [
    ('twelve', "'twelve' is not a CAN identifier"),
    (True, 'True is not a CAN identifier'),
    (0x20000000, r'outside \[0, 0x1FFFFFFF\]'),
    (-1, r'outside \[0, 0x1FFFFFFF\]'),
])
def test_bad_can_ids(raw, match):
    with pytest.raises(ReportError, match=match):
        parse_can_id(raw, '--wing-valve-id')


def _rows(out: str, prefix: str) -> list[str]:
    return [l for l in out.splitlines() if l.startswith(prefix)]


def test_sim_replicates_and_group_table(tmp_path, capsys):
    out = tmp_path / 'st'
    assert main(['--style', 'wing', '--group-by', 'current=0,1', '--replicates', '3',
                 '--no-progress', '--out', str(out), '--bags', str(tmp_path / 'bags')]) == 0
    text = capsys.readouterr().out
    reps = _rows(text, 'current=')
    assert len(reps) == 6 and {r.split()[1] for r in reps} == {'0', '1', '2'}
    r2 = {c: [float(r.split()[2]) for r in reps if r.startswith(f'current={c} ')] for c in '01'}
    assert max(r2['1']) < min(r2['0'])  # the wing trigger at 1 A lowers StDev R2
    row = _rows(text, 'StDev R2 height [mm]')[0]
    assert re.findall(r'\] ([a-z]+)', row) == ['a', 'b']
    assert (out / 'stationary.md').read_text().count('current=') >= 8
    assert len(list((tmp_path / 'bags').iterdir())) == 6


def test_unknown_style_and_axis(capsys):
    assert main(['--style', 'seven', '--no-progress']) == 2
    assert "--style 'seven': must be one of" in capsys.readouterr().err
    assert main(['--group-by', 'stiffness=1,2', '--no-progress']) == 2
    assert "--group-by 'stiffness': unknown controller parameter" in capsys.readouterr().err
    assert main(['--set', 'hold_time=99', '--no-progress']) == 2
    assert "hold_time" in capsys.readouterr().err
