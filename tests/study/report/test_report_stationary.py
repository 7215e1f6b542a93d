"""stationary-test: sim replicates and group table, and its errors."""
from __future__ import annotations

import re

import pytest

from boom_roll_study.stationary import main


def _rows(out: str, prefix: str) -> list[str]:
    return [line for line in out.splitlines() if line.startswith(prefix)]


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


def test_there_is_no_machine_path(capsys):
    # The bridge has no wing valve command: the test runs in the simulator only.
    with pytest.raises(SystemExit):
        main(['--on-machine'])
    assert 'unrecognized arguments: --on-machine' in capsys.readouterr().err
