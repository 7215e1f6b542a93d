"""The sim program's exit code says what the run lost: ticks without a command (0 A applied)
are a loss (exit 1, counted by name); an unknown or mistyped parameter is refused (exit 2)."""
from __future__ import annotations

import subprocess
import sys
from typing import Any

import pytest


def test_missing_commands_are_a_loss_exit_1(capsys: Any) -> None:
    from boom_roll_sim.node import main

    # No controller anywhere: every tick ends on the (short) answer timeout.
    assert main(['sim', '--ros-args', '-p', 'duration:=0.2', '-p', 'command_timeout:=0.01']) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith('sim: ') and err[-1].endswith(' missing commands (0 A applied for them)')
    assert int(err[-1].split()[1]) >= 5


@pytest.mark.parametrize('args, why', [
    (['-p', 'bogus:=1'], "sim: refusing to start: unknown parameter 'bogus'; known: "),
    (['-p', 'duration:=1'], "sim: refusing to start: parameter 'duration' = 1 invalid: an integer where ROS "
                            'needs a double: write 1.0 (allowed [0, 86400] s)'),
    (['-p', 'seed:=-1'], "sim: refusing to start: parameter 'seed' = -1 invalid: allowed an integer in "
                         '[0, 2147483647]'),
])
def test_unknown_and_mistyped_parameters_refused_by_name(ros_subprocess_env: Any, args: list[str],
                                                         why: str) -> None:
    # In a process of its own, as `ros2 run` starts it: in a test worker that ran other graphs
    # before, rmw_fastrtps' participant teardown of the refused node has hung (spinning in
    # DomainParticipant::set_listener with the GIL held), which a fresh process never showed.
    done = subprocess.run([sys.executable, '-m', 'boom_roll_sim.node', '--ros-args', *args],
                          env=ros_subprocess_env(5), capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stderr[-2000:]
    err = [line for line in done.stderr.strip().splitlines() if line.startswith('sim: ')]
    assert len(err) == 1 and err[0].startswith(why), done.stderr[-2000:]
