"""Bad input to every study and tool program, as a process: exit 2 and one line naming the
option and what is allowed (after argparse's usage), never a traceback, and nothing run or
written first. Each row is an input that once gave a traceback, ran for minutes, or was
accepted without complaint."""
from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest

from support.refusals import refusal_line

pytestmark = pytest.mark.slow

PROGRAMS = {
    'identify': 'boom_roll_sim', 'model_card': 'boom_roll_sim', 'record': 'boom_roll_recorder',
    'bench': 'boom_roll_bringup', 'vehicle': 'boom_roll_bringup', 'validate': 'boom_roll_study', 'tune': 'boom_roll_study',
    'stationary-test': 'boom_roll_study', 'experiment': 'boom_roll_study',
    'report': 'boom_roll_study', 'sim_batch': 'boom_roll_sim',
}

CASES = [
    ('identify', ['--machine', 'bogus'], r"identify: unknown machine 'bogus'"),
    ('identify', ['--lhs', '-1', '--nm', '0'], r"argument --lhs: '-1': allowed an integer in \[0, 10000\]"),
    ('identify', ['--bound', 'damper_lever_arm'], r"--bound 'damper_lever_arm': allowed NAME=LO:HI"),
    ('identify', ['--bound', 'damper_lever_arm=5:1'], r"--bound 'damper_lever_arm=5:1': allowed LO < HI"),
    ('identify', ['--bound', 'bogus=1:2'], r"--bound 'bogus=1:2': unknown free parameter 'bogus'"),
    ('identify', ['--terrain-duration', 'nan'], r"argument --terrain-duration: 'nan': allowed a number in \(0, inf\)"),
    ('identify', ['--cache', '{dir}'], r'--cache .*: a directory; allowed a JSON file'),
    ('identify', ['--cache', '{garbage}'], r'--cache .*: not an identify cache'),
    ('identify', ['--terrain-seeds', '0'], r"argument --terrain-seeds: '0': allowed an integer in \[1, 100\]"),
    ('identify', ['--seed', '-1'], r"argument --seed: '-1': allowed a seed"),
    ('identify', ['--free', ''], r"--free '': allowed one or more distinct names"),
    ('model_card', ['--machine', 'bogus'], r"model_card: --machine: unknown machine 'bogus'"),
    ('model_card', ['--seeds', '0'], r"argument --seeds: '0': allowed an integer in \[1, 100\]"),
    ('model_card', ['--seeds', '-1'], r"argument --seeds: '-1': allowed an integer in \[1, 100\]"),
    ('model_card', ['--seeds', '4294967296'], r"argument --seeds: '4294967296': allowed an integer in \[1, 100\]"),
    ('model_card', ['--machine', '{garbage_yaml}'], r'model_card: --machine: .*garbage\.yaml'),
    ('record', ['-o', '{new}', 'bad topic name!'], r"argument TOPIC: 'bad topic name!': not a ROS topic name"),
    ('record', ['--min-free-mb', '-5'], r"argument --min-free-mb: '-5': allowed a number in \[0, inf\)"),
    ('record', ['--max-duration', 'nan'], r"argument --max-duration: 'nan': allowed a number in \(0, inf\)"),
    ('record', ['-o', '{dir}'], r'record: bag .*: exists already; a bag is never overwritten'),
    ('record', ['-o', '{new}', '--min-free-mb', '1e12'], r'record: bag .*: only .* MiB free on .*, need at least'),
    ('record', ['--recover', '{new}'], r'record: --recover .*: no such bag'),
    ('bench', ['--params', '/dev/zero'], r'argument --params: /dev/zero: a device; allowed a regular file'),
    ('bench', ['--params', '{fifo}'], r'argument --params: .*fifo: a FIFO; allowed a regular file'),
    ('vehicle', ['--params', '{fifo}'], r'argument --params: .*fifo: a FIFO; allowed a regular file'),
    ('vehicle', ['--bridge-config', '/dev/zero'], r'argument --bridge-config: /dev/zero: a device'),
    ('validate', ['{new}', '--seed', '-1'], r"argument --seed: '-1': allowed a seed"),
    ('validate', ['{new}', '--params', '{fifo}'], r'argument --params: .*: a FIFO'),
    ('tune', ['--seed', '-1'], r"argument --seed: '-1': allowed a seed"),
    ('tune', ['--max-chassis-increase', 'nan'], r"argument --max-chassis-increase: 'nan': allowed a number"),
    ('tune', ['--chunk-size', '0'], r"argument --chunk-size: '0': allowed an integer in \[1, 100000\]"),
    ('stationary-test', ['--seed', '-1'], r"argument --seed: '-1': allowed a seed"),
    ('stationary-test', ['--alpha', '0'], r"argument --alpha: '0': allowed a significance level in \(0, 1\)"),
    ('stationary-test', ['--format', 'md'], r'stationary-test: error: --format md needs --out DIR'),
    ('stationary-test', ['--replicates', '1', '--bags', '{used}'],
     r'stationary-test: --bags .*: holds 1 of these bags already \(setting0_seed0, \.\.\.\); a bag is never overwritten'),
    ('stationary-test', ['--machine', 'bogus'], r"stationary-test: unknown machine 'bogus'"),
    ('experiment', ['1', '--docs', '{garbage}'], r'experiment: --docs .*: not a directory'),
    ('experiment', ['1', '--replicates', '0'], r"argument --replicates: '0': allowed an integer in \[2, 100\]"),
    ('experiment', ['1', '--docs', '{dir}', '--replicates', '1'], r"argument --replicates: '1': allowed an integer in \[2, 100\]"),
    ('sim_batch', ['--scenario', 'ramp', '--param', 'x'], r"sim_batch: --param 'x' must be name=value"),
    ('validate', ['{new}', '--out', '/dev/zero'], r'argument --out: /dev/zero: not a directory'),
    ('report', ['{new}', '--peak-threshold-deg', '-1'], r"argument --peak-threshold-deg: '-1': allowed an angle"),
    ('report', ['{new}', '--peak-threshold-deg', 'nan'], r"argument --peak-threshold-deg: 'nan': allowed an angle"),
]


def _exe(prog: str) -> str:
    from ament_index_python.packages import get_package_prefix

    return str(Path(get_package_prefix(PROGRAMS[prog])) / 'lib' / PROGRAMS[prog] / prog)


@pytest.fixture
def places(tmp_path: Path) -> dict[str, str]:
    (tmp_path / 'dir').mkdir()
    (tmp_path / 'garbage').write_bytes(b'\x00\xff garbage {[')
    (tmp_path / 'garbage.yaml').write_bytes(b'\x00\xff: [garbage')
    os.mkfifo(tmp_path / 'fifo')
    (tmp_path / 'used' / 'setting0_seed0').mkdir(parents=True)
    return {'dir': str(tmp_path / 'dir'), 'garbage': str(tmp_path / 'garbage'),
            'garbage_yaml': str(tmp_path / 'garbage.yaml'), 'fifo': str(tmp_path / 'fifo'),
            'used': str(tmp_path / 'used'), 'new': str(tmp_path / 'new')}


@pytest.mark.parametrize('prog, argv, reason', CASES,
                         ids=[f'{p} {" ".join(a)}' for p, a, _ in CASES])
def test_bad_input_is_refused_in_one_line_with_exit_2(prog, argv, reason, places, tmp_path,
                                                      ros_subprocess_env):
    before = sorted(p.name for p in tmp_path.rglob('*'))
    done = subprocess.run([_exe(prog), *(a.format(**places) for a in argv)], capture_output=True,
                          text=True, timeout=120, env=ros_subprocess_env(4), cwd=tmp_path)
    line = refusal_line(prog, done.stderr)
    assert done.returncode == 2, done.stderr[-2000:]
    assert re.search(reason, line), line
    assert sorted(p.name for p in tmp_path.rglob('*')) == before  # nothing written, no stray .tmp
