"""The programs as a user runs them: exit codes, output, signals, bags that open."""
from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path
from typing import Callable

import pytest

pytestmark = pytest.mark.slow


def exe(package: str, name: str) -> str:
    from ament_index_python.packages import get_package_prefix

    return str(Path(get_package_prefix(package)) / 'lib' / package / name)


def wait_for(condition: Callable[[], bool], timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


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
    from boom_roll_sim.report.bagio import read_bag

    done = subprocess.run([exe('boom_roll_sim', 'bench'), '--scenario', 'wing_raise', '--style',
                           'wing', '--duration', '2', '--bag', str(tmp_path / 'bag')],
                          capture_output=True, text=True, timeout=120, env=ros_subprocess_env(3))
    assert done.returncode == 0, done.stderr[-3000:]
    assert 'std_r2_height [mm]' in done.stdout and 'style wing' in done.stdout
    bag = read_bag(tmp_path / 'bag')
    assert bag.counts['/boom/state'] == 200
    assert bag.counts['/damper/command'] >= 100


def test_bench_refuses_a_bad_parameter_naming_it(ros_subprocess_env) -> None:
    done = subprocess.run([exe('boom_roll_sim', 'bench'), '--duration', '1', '--set',
                           'hold_time=-3'], capture_output=True, text=True, timeout=60,
                          env=ros_subprocess_env(3))
    assert done.returncode == 2
    assert 'hold_time' in done.stderr and 'allowed' in done.stderr


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT], ids=['SIGTERM', 'SIGINT'])
def test_bench_stops_on_signal_with_a_complete_bag(tmp_path: Path, ros_subprocess_env,
                                                   sig: int) -> None:
    from boom_roll_sim.report.bagio import read_bag

    bag_dir = tmp_path / 'bag'
    proc = subprocess.Popen([exe('boom_roll_sim', 'bench'), '--scenario', 'sine_3.5deg_4s',
                             '--duration', '600', '--realtime', '--bag', str(bag_dir)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=ros_subprocess_env(4))
    try:
        assert wait_for(lambda: any(bag_dir.glob('*.mcap')) and time.sleep(1.5) is None, 60)
    finally:
        seconds = stop(proc, sig)
    out, err = proc.communicate()
    assert proc.returncode == 0, err[-3000:]
    assert seconds < 2.0, f'took {seconds:.2f} s to stop'
    bag = read_bag(bag_dir)
    assert bag.counts.get('/boom/state', 0) > 50


def test_vehicle_replays_a_can_log_as_fast_as_possible(tmp_path: Path, sim_can_log: Path,
                                                        ros_subprocess_env) -> None:
    from boom_roll_sim.metrics import study_metrics
    from boom_roll_sim.report.bagio import read_bag

    done = subprocess.run([exe('boom_roll_bridge', 'vehicle'), '--replay', str(sim_can_log),
                           '--replay-rate', '0', '--set', 'style=wing', '--bag',
                           str(tmp_path / 'bag')], capture_output=True, text=True, timeout=120,
                          env=ros_subprocess_env(5))
    assert done.returncode == 0, done.stderr[-3000:]
    bag = read_bag(tmp_path / 'bag', time_origin='first')
    assert bag.counts['/boom/state'] == 300  # every pot frame of the 3 s log
    metrics = study_metrics(bag.series, (0.0, 3.0))
    # The wing raise fires the wing trigger; a fail-safe controller would stay at 0 A.
    assert metrics['trigger_duty_cycle'] > 0.2


def test_vehicle_on_a_live_virtual_bus_stops_on_sigint(ros_subprocess_env) -> None:
    proc = subprocess.Popen([exe('boom_roll_bridge', 'vehicle'), '--interface', 'virtual',
                             '--channel', 'vehicle_test'], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=ros_subprocess_env(6))
    try:
        time.sleep(3.0)  # nothing to wait on from outside: give it time to come up
        assert proc.poll() is None, proc.stdout.read() if proc.stdout else ''
    finally:
        seconds = stop(proc, signal.SIGINT)
    assert proc.returncode == 0
    assert seconds < 2.0, f'took {seconds:.2f} s to stop'


def test_sim_runs_alone_and_finishes(ros_subprocess_env) -> None:
    done = subprocess.run([exe('boom_roll_sim', 'sim'), '--ros-args', '-p', 'duration:=0.4',
                           '-p', 'command_timeout:=0.1'], capture_output=True, text=True,
                          timeout=60, env=ros_subprocess_env(7))
    assert done.returncode == 0, done.stderr[-3000:]
    assert 'finished at t=0.40 s' in done.stderr + done.stdout


def test_sim_refuses_an_unknown_scenario_listing_known_ones(ros_subprocess_env) -> None:
    done = subprocess.run([exe('boom_roll_sim', 'sim'), '--ros-args', '-p', 'scenario:=nope'],
                          capture_output=True, text=True, timeout=60, env=ros_subprocess_env(7))
    assert done.returncode == 2
    assert 'nope' in done.stderr and 'wing_raise' in done.stderr


def test_sim_refuses_an_out_of_range_parameter_naming_the_range(ros_subprocess_env) -> None:
    done = subprocess.run([exe('boom_roll_sim', 'sim'), '--ros-args', '-p', 'step_period:=5.0'],
                          capture_output=True, text=True, timeout=60, env=ros_subprocess_env(8))
    assert done.returncode == 2
    assert "'step_period'" in done.stderr and '[0.001, 1.0]' in done.stderr
    assert 'Traceback' not in done.stderr


def test_sim_takes_its_parameters_from_a_params_file(tmp_path: Path, ros_subprocess_env) -> None:
    params = tmp_path / 'sim.yaml'
    params.write_text('sim:\n  ros__parameters:\n    scenario: step_5deg\n    duration: 0.2\n'
                      '    command_timeout: 0.1\n')
    done = subprocess.run([exe('boom_roll_sim', 'sim'), '--ros-args', '--params-file',
                           str(params)], capture_output=True, text=True, timeout=60,
                          env=ros_subprocess_env(8))
    assert done.returncode == 0, done.stderr[-3000:]
    out = done.stderr + done.stdout
    assert 'scenario step_5deg' in out and 'finished at t=0.20 s' in out


NODES_ALONE = [
    ('boom_roll_controller', 'controller', []),
    ('boom_roll_bridge', 'bridge', ['--ros-args', '-p', 'interface:=virtual', '-p',
                                    'channel:=alone_test']),
    ('boom_roll_sim', 'sim', ['--ros-args', '-p', 'duration:=600.0', '-p', 'realtime:=true']),
    ('boom_roll_bridge', 'record', ['-o', '{tmp}/bag']),
]


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT], ids=['SIGTERM', 'SIGINT'])
@pytest.mark.parametrize('package,name,args', NODES_ALONE, ids=[n for _, n, _ in NODES_ALONE])
def test_each_node_alone_stops_cleanly_on_signal(tmp_path: Path, ros_subprocess_env, package: str,
                                                 name: str, args: list[str], sig: int) -> None:
    argv = [exe(package, name), *(a.format(tmp=tmp_path) for a in args)]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=ros_subprocess_env(9))
    try:
        time.sleep(2.5)  # up and running: nothing to observe from outside before that
        assert proc.poll() is None, proc.stdout.read() if proc.stdout else ''
    finally:
        seconds = stop(proc, sig)
    output = proc.stdout.read() if proc.stdout else ''
    assert proc.returncode == 0, output[-3000:]
    assert 'Traceback' not in output, output[-3000:]
    assert seconds < 2.0, f'{name} took {seconds:.2f} s to stop'
