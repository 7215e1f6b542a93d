"""`vehicle --replay` keeps the contract: 0 all replayed and recorded, 1 it ran but lost
something and says what (a bad line, no usable frame), 2 bad input in one line; never a
traceback. Logs stamped beyond 2038 replay on a shifted, valid ROS time base."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from tests.programs.conftest import write_sim_can_log

pytestmark = pytest.mark.slow


def vehicle(env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    from ament_index_python.packages import get_package_prefix

    exe = Path(get_package_prefix('boom_roll_bringup')) / 'lib' / 'boom_roll_bringup' / 'vehicle'
    return subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=120, env=env)


@pytest.mark.parametrize('rate', ['-1', 'nan', 'inf', '1e9', 'fast'])
def test_a_bad_replay_rate_is_refused_in_one_line(rate, capsys):
    from boom_roll_bringup.vehicle import main

    with pytest.raises(SystemExit) as exit_:
        main(['--replay', 'x.blf', '--replay-rate', rate])
    assert exit_.value.code == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        f"vehicle: error: argument --replay-rate: {rate!r}: allowed a number in [0, 1000] "
        '(1 recorded timing, 0 as fast as possible)')


@pytest.mark.parametrize('content', ['', 'just some text\nno frames here\n'])
def test_a_log_without_frames_is_rc_1_with_the_summary(tmp_path, ros_subprocess_env, content):
    log = tmp_path / 'empty.asc'
    log.write_text(content)
    done = vehicle(ros_subprocess_env(1), '--replay', str(log), '--replay-rate', '0')
    assert done.returncode == 1, done.stderr[-3000:]
    assert f'replay {log}: 0 frames read, 0 decoded' in done.stderr
    assert 'no usable frame in the log' in done.stderr and 'Traceback' not in done.stderr


def test_a_corrupt_line_is_skipped_named_and_the_rest_replayed(tmp_path, ros_subprocess_env):
    from boom_roll_study.report.bagio import read_bag

    log = tmp_path / 'drive.log'
    frames = write_sim_can_log(log, seconds=1.0)
    lines = log.read_text().splitlines(keepends=True)
    lines[100] = lines[100][:12] + '\n'  # a torn line in the middle
    log.write_text(''.join(lines))
    done = vehicle(ros_subprocess_env(2), '--replay', str(log), '--replay-rate', '0', '--bag', str(tmp_path / 'bag'))
    assert done.returncode == 1, done.stderr[-3000:]
    assert f'replay {log}: {frames - 1} frames read' in done.stderr
    assert '1 bad (line 101: ' in done.stderr and 'Traceback' not in done.stderr
    assert read_bag(tmp_path / 'bag', time_origin='first').counts['/boom/state'] >= 95  # past the bad line


# 1: recorded timing (the replay clock's path); 0: lock-step. A rate far above real time
# (50: the whole log in 20 ms) outruns the graph under load, which is exit 1 naming the samples
# not taken (tests/bringup/test_replay_end.py), so it cannot be the rate of a clean replay.
@pytest.mark.parametrize('rate', ['0', '1'])
def test_a_log_stamped_beyond_2038_replays_and_records(tmp_path, ros_subprocess_env, rate):
    from boom_roll_study.report.bagio import read_bag

    log = tmp_path / 'future.blf'
    write_sim_can_log(log, seconds=1.0, epoch=2459565876.0)  # the vehicle log of issue 12
    done = vehicle(ros_subprocess_env(3 if rate == '0' else 4), '--replay', str(log), '--replay-rate', rate,
                   '--bag', str(tmp_path / 'bag'))
    assert done.returncode == 0, done.stderr[-3000:]
    shifted = [line for line in done.stderr.splitlines() if 'outside ROS time' in line]
    assert len(shifted) == 1 and 'shifted by -1459565876 s' in shifted[0]
    assert read_bag(tmp_path / 'bag', time_origin='first').counts['/boom/state'] == 100
    assert f'vehicle: bag {tmp_path / "bag"}: bag holds every message published: ' in done.stdout


def test_a_recorder_that_loses_messages_is_rc_1_naming_the_topic(tmp_path, ros_subprocess_env):
    """The bag writer drops 7 /boom/state messages (a fault injected, not a race): the
    vehicle compares its bag with what the graph published and says what is missing."""
    import sys

    log = tmp_path / 'drive.blf'
    write_sim_can_log(log, seconds=1.0)
    bag = tmp_path / 'bag'
    lossy = Path(__file__).with_name('lossy_recorder_vehicle.py')
    done = subprocess.run([sys.executable, str(lossy), '/boom/state', '7', '--replay', str(log),
                           '--replay-rate', '0', '--bag', str(bag)],
                          capture_output=True, text=True, timeout=120, env=ros_subprocess_env(6))
    assert done.returncode == 1, done.stderr[-3000:]
    assert (f'vehicle: bag {bag}: INCOMPLETE: the bag lost 7 of the messages the graph published: '
            '/boom/state 93 of 100') in done.stderr.splitlines()
    assert 'Traceback' not in done.stderr


def test_an_unknown_interface_is_refused_at_once(ros_subprocess_env):
    done = vehicle(ros_subprocess_env(5), '--interface', 'socketcann')
    assert done.returncode == 2
    err = [line for line in done.stderr.splitlines() if line.startswith('vehicle:')]
    assert err and err[0].startswith("vehicle: refusing to start: parameter interface: unknown CAN interface "
                                     "type 'socketcann'; known: ")
