"""A run stopped by SIGINT/SIGTERM before the end it was asked for is a loss: the summary says
how much of it ran and the bag holds, of how much, and the program exits 1."""
from __future__ import annotations

import re
import signal
import subprocess
from pathlib import Path

import pytest

from support.can_logs import write_sim_can_log
from support.programs import exe, wait_for

pytestmark = pytest.mark.slow


def run_until(argv: list[str], marker: str, sig: int, log: Path, env: dict[str, str]) -> int:
    """Start the program, send `sig` once its output shows `marker`; its exit code."""
    with log.open('w') as out:
        proc = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, env=env)
    try:
        assert wait_for(lambda: marker in log.read_text(errors='replace'), 60.0), log.read_text()[-3000:]
        proc.send_signal(sig)
        return proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT])
def test_an_interrupted_bench_run_is_incomplete_and_exit_1(sig: int, tmp_path: Path, ros_subprocess_env) -> None:
    bag = tmp_path / 'bag'
    code = run_until([exe('boom_roll_bringup', 'bench'), '--duration', '30', '--bag', str(bag), '--realtime'],
                     'sim: machine 30m', sig, tmp_path / 'bench.log', ros_subprocess_env(1))
    text = (tmp_path / 'bench.log').read_text()
    assert code == 1, text[-3000:]
    held = re.search(rf'bench: style 5: bag {bag}: INCOMPLETE, ([0-9.]+) of 30.00 s sim time recorded: '
                     r'the run was interrupted \(SIGINT/SIGTERM\)', text)
    assert held is not None and float(held.group(1)) < 30.0, text[-3000:]
    assert re.search(r'bench: style 5: interrupted at [0-9.]+ of 30.00 s sim time', text)


def test_an_interrupted_replay_is_incomplete_and_exit_1(tmp_path: Path, ros_subprocess_env) -> None:
    log = tmp_path / 'long.blf'
    frames = write_sim_can_log(log, seconds=20.0)
    bag = tmp_path / 'bag'
    code = run_until([exe('boom_roll_bringup', 'vehicle'), '--replay', str(log), '--replay-rate', '1',
                      '--bag', str(bag)], 'forwarding it', signal.SIGTERM, tmp_path / 'vehicle.log',
                     ros_subprocess_env(2))
    text = (tmp_path / 'vehicle.log').read_text()
    assert code == 1, text[-3000:]
    assert re.search(rf'vehicle: INCOMPLETE: the replay was interrupted before the end of its log '
                     rf'\(replay {log}: \d+ frames read, .*; the log holds {frames} frames over 19\.9\d s\)', text), text[-3000:]
    held = re.search(rf'vehicle: bag {bag}: INCOMPLETE, ([0-9.]+) of 19\.9\d s recorded: the replay was '
                     'interrupted before the end of its log', text)
    assert held is not None and float(held.group(1)) < 19.0, text[-3000:]


def test_a_replay_to_its_end_is_complete_and_exit_0(sim_can_log: Path, tmp_path: Path, ros_subprocess_env) -> None:
    done = subprocess.run([exe('boom_roll_bringup', 'vehicle'), '--replay', str(sim_can_log), '--replay-rate',
                           '0', '--bag', str(tmp_path / 'bag')], capture_output=True, text=True, timeout=120,
                          env=ros_subprocess_env(3))
    assert done.returncode == 0, done.stderr[-3000:]
    assert 'INCOMPLETE' not in done.stdout + done.stderr
