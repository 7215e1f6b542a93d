"""The programs as a user runs them: exit codes, output, signals, bags that open."""
from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import pytest

from support.programs import exe, wait_for

pytestmark = pytest.mark.slow

# ros2 launch escalates a SIGINT that has not stopped a process to SIGTERM after 5 s (its
# sigterm_timeout), so 5 s is what a user's tooling allows. Quiet, these programs stop in well
# under a second; 2 s (the old bound) failed at a load average of 15 on 2 cores.
STOP_DEADLINE_S = 5.0


def start(argv: list[str], log: Path, env: dict[str, str]) -> subprocess.Popen:
    """The program with stdout and stderr (where ROS logs go) in `log`."""
    with log.open('w') as out:
        return subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, env=env)


def logged(log: Path, marker: str, timeout_s: float = 30.0) -> bool:
    return wait_for(lambda: marker in log.read_text(errors='replace'), timeout_s)


def recorded(bag_dir: Path, topic: str, count: int, timeout_s: float = 30.0) -> bool:
    """The bag (complete at every checkpoint) holds more than `count` messages on `topic`."""
    from boom_roll_study.report.bagio import read_bag

    def enough() -> bool:
        try:
            return read_bag(bag_dir).counts.get(topic, 0) > count
        except Exception:  # caught between checkpoints or before the first: look again
            return False

    return wait_for(enough, timeout_s)


def stop(proc: subprocess.Popen, sig: int) -> float:
    """Send `sig`; the seconds until the process exited."""
    started = time.monotonic()
    proc.send_signal(sig)
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        pytest.fail(f'no exit within 10 s of signal {sig}')
    return time.monotonic() - started


def test_bench_runs_records_and_prints_metrics(tmp_path: Path, ros_subprocess_env) -> None:
    from boom_roll_study.report.bagio import read_bag

    done = subprocess.run([exe('boom_roll_bringup', 'bench'), '--scenario', 'wing_raise', '--style',
                           'wing', '--duration', '2', '--bag', str(tmp_path / 'bag')],
                          capture_output=True, text=True, timeout=120, env=ros_subprocess_env(3))
    assert done.returncode == 0, done.stderr[-3000:]
    assert 'std_r2_height [mm]' in done.stdout and 'style wing' in done.stdout
    bag = read_bag(tmp_path / 'bag')
    assert bag.counts['/boom/state'] == 200
    assert bag.counts['/damper/command'] >= 100


def test_bench_refuses_a_bad_parameter_naming_it(ros_subprocess_env) -> None:
    done = subprocess.run([exe('boom_roll_bringup', 'bench'), '--duration', '1', '--set',
                           'hold_time=-3'], capture_output=True, text=True, timeout=60,
                          env=ros_subprocess_env(3))
    assert done.returncode == 2
    assert 'hold_time' in done.stderr and 'allowed' in done.stderr


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT], ids=['SIGTERM', 'SIGINT'])
def test_bench_stops_on_signal_with_a_readable_bag_and_exit_1(tmp_path: Path, ros_subprocess_env,
                                                              sig: int) -> None:
    """Stopped before its 600 s: the bag holds what ran, and the run is a loss (exit 1)."""
    from boom_roll_study.report.bagio import read_bag

    bag_dir, log = tmp_path / 'bag', tmp_path / 'bench.log'
    proc = start([exe('boom_roll_bringup', 'bench'), '--scenario', 'sine_3.5deg_4s', '--duration',
                  '600', '--realtime', '--bag', str(bag_dir)], log, ros_subprocess_env(4))
    try:
        assert recorded(bag_dir, '/boom/state', 50, 60), log.read_text()[-3000:]
    finally:
        seconds = stop(proc, sig)
    assert proc.returncode == 1, log.read_text()[-3000:]
    assert 'of 600.00 s sim time recorded: the run was interrupted' in log.read_text()
    assert seconds < STOP_DEADLINE_S, f'took {seconds:.2f} s to stop'
    bag = read_bag(bag_dir)
    assert bag.counts.get('/boom/state', 0) > 50


def test_vehicle_replays_a_can_log_as_fast_as_possible(tmp_path: Path, sim_can_log: Path,
                                                        ros_subprocess_env) -> None:
    from boom_roll_sim.metrics import study_metrics
    from boom_roll_study.report.bagio import read_bag

    done = subprocess.run([exe('boom_roll_bringup', 'vehicle'), '--replay', str(sim_can_log),
                           '--replay-rate', '0', '--set', 'style=wing', '--bag',
                           str(tmp_path / 'bag')], capture_output=True, text=True, timeout=120,
                          env=ros_subprocess_env(5))
    assert done.returncode == 0, done.stderr[-3000:]
    bag = read_bag(tmp_path / 'bag', time_origin='first')
    assert bag.counts['/boom/state'] == 300  # every pot frame of the 3 s log
    metrics = study_metrics(bag.series, (0.0, 3.0))
    # The wing raise fires the wing trigger; a fail-safe controller would stay at 0 A.
    assert metrics['trigger_duty_cycle'] > 0.2


def test_vehicle_on_a_live_virtual_bus_stops_on_sigint(tmp_path: Path, ros_subprocess_env) -> None:
    log = tmp_path / 'vehicle.log'
    proc = start([exe('boom_roll_bringup', 'vehicle'), '--interface', 'virtual', '--channel',
                  'vehicle_test'], log, ros_subprocess_env(6))
    try:
        assert logged(log, '[controller]: style'), log.read_text()[-3000:]
        assert proc.poll() is None, log.read_text()[-3000:]
    finally:
        seconds = stop(proc, signal.SIGINT)
    assert proc.returncode == 0, log.read_text()[-3000:]
    assert seconds < STOP_DEADLINE_S, f'took {seconds:.2f} s to stop'


def test_sim_runs_alone_and_finishes_with_its_missing_commands_a_loss(ros_subprocess_env) -> None:
    done = subprocess.run([exe('boom_roll_sim', 'sim'), '--ros-args', '-p', 'duration:=0.4',
                           '-p', 'command_timeout:=0.1'], capture_output=True, text=True,
                          timeout=60, env=ros_subprocess_env(7))
    assert done.returncode == 1, done.stderr[-3000:]  # no controller: every tick went without
    assert 'finished at t=0.40 s' in done.stderr + done.stdout
    assert done.stderr.strip().splitlines()[-1].endswith(' missing commands (0 A applied for them)')


def test_sim_refuses_an_unknown_scenario_listing_known_ones(ros_subprocess_env) -> None:
    done = subprocess.run([exe('boom_roll_sim', 'sim'), '--ros-args', '-p', 'scenario:=nope'],
                          capture_output=True, text=True, timeout=60, env=ros_subprocess_env(7))
    assert done.returncode == 2
    assert 'nope' in done.stderr and 'wing_raise' in done.stderr


def test_sim_refuses_an_out_of_range_parameter_naming_the_range(ros_subprocess_env) -> None:
    done = subprocess.run([exe('boom_roll_sim', 'sim'), '--ros-args', '-p', 'step_period:=5.0'],
                          capture_output=True, text=True, timeout=60, env=ros_subprocess_env(8))
    assert done.returncode == 2
    assert "'step_period'" in done.stderr and '[0.001, 1] s' in done.stderr
    assert 'Traceback' not in done.stderr


def test_sim_takes_its_parameters_from_a_params_file(tmp_path: Path, ros_subprocess_env) -> None:
    params = tmp_path / 'sim.yaml'
    params.write_text('sim:\n  ros__parameters:\n    scenario: step_5deg\n    duration: 0.2\n'
                      '    command_timeout: 0.1\n')
    done = subprocess.run([exe('boom_roll_sim', 'sim'), '--ros-args', '--params-file',
                           str(params)], capture_output=True, text=True, timeout=60,
                          env=ros_subprocess_env(8))
    assert done.returncode == 1, done.stderr[-3000:]  # no controller: missing commands
    out = done.stderr + done.stdout
    assert 'scenario step_5deg' in out and 'finished at t=0.20 s' in out



@pytest.mark.parametrize('package, name', [('boom_roll_sim', 'sim'),
                                           ('boom_roll_bridge', 'bridge')])
def test_a_broken_params_file_is_refused_without_a_traceback(
        package: str, name: str, tmp_path: Path, ros_subprocess_env) -> None:
    done = subprocess.run([exe(package, name), '--ros-args', '--params-file',
                           str(tmp_path / 'missing.yaml')], capture_output=True, text=True,
                          timeout=60, env=ros_subprocess_env(9))
    assert done.returncode == 2
    assert f'{name}: cannot start ROS' in done.stderr and 'missing.yaml' in done.stderr
    assert 'Traceback' not in done.stderr

# (package, executable, arguments, what it logs once it is up)
NODES_ALONE = [
    ('boom_roll_controller', 'controller', [], '[controller]: style'),
    ('boom_roll_bridge', 'bridge', ['--ros-args', '-p', 'interface:=virtual', '-p',
                                    'channel:=alone_test'], '[bridge]: bridge:'),
    ('boom_roll_sim', 'sim', ['--ros-args', '-p', 'duration:=600.0', '-p', 'realtime:=true'],
     'sim: machine'),
    ('boom_roll_recorder', 'record', ['-o', '{tmp}/bag'], 'recording to'),
]


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT], ids=['SIGTERM', 'SIGINT'])
@pytest.mark.parametrize('package,name,args,up', NODES_ALONE, ids=[n[1] for n in NODES_ALONE])
def test_each_node_alone_stops_cleanly_on_signal(tmp_path: Path, ros_subprocess_env, package: str,
                                                 name: str, args: list[str], up: str,
                                                 sig: int) -> None:
    log = tmp_path / f'{name}.log'
    proc = start([exe(package, name), *(a.format(tmp=tmp_path) for a in args)], log,
                 ros_subprocess_env(9))
    try:
        assert logged(log, up), log.read_text()[-3000:]
        assert proc.poll() is None, log.read_text()[-3000:]
    finally:
        seconds = stop(proc, sig)
    output = log.read_text()
    if name == 'sim':  # asked for 600 s, stopped at once: a loss, named
        assert proc.returncode == 1 and 'sim: stopped at t=' in output, output[-3000:]
    else:
        assert proc.returncode == 0, output[-3000:]
    assert 'Traceback' not in output, output[-3000:]
    assert seconds < STOP_DEADLINE_S, f'{name} took {seconds:.2f} s to stop'
