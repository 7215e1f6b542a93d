"""vehicle and bench take the standard ROS arguments as a user types them: applied to the nodes
they compose (a params file reaches the controller, a namespace moves every topic and the
summary, -p reaches the bridge, a node renamed), or refused in one line with exit 2."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from support.programs import exe

pytestmark = pytest.mark.slow

STYLE5 = 'controller_style5_field.yaml'


def preset(name: str) -> str:
    from ament_index_python.packages import get_package_share_directory

    return str(Path(get_package_share_directory('boom_roll_controller')) / 'config' / name)


def run(argv: list[str], env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(argv, capture_output=True, text=True, timeout=120, env=env)


def topics(bag: Path) -> set[str]:
    from rosbags.rosbag2 import Reader

    with Reader(bag) as reader:
        return {c.topic for c in reader.connections if reader.message_count}


def test_vehicle_applies_a_params_file_to_its_controller(sim_can_log: Path, tmp_path: Path,
                                                        ros_subprocess_env) -> None:
    from boom_roll_study.report.provenance import read_settings

    bag = tmp_path / 'bag'
    done = run([exe('boom_roll_bringup', 'vehicle'), '--replay', str(sim_can_log), '--replay-rate', '0',
                '--bag', str(bag), '--ros-args', '--params-file', preset(STYLE5)], ros_subprocess_env(4))
    assert done.returncode == 0, done.stderr[-3000:]
    assert "[controller]: style '5'" in done.stderr  # the node's own log of what it runs
    assert "vehicle: controller style '5' from " in done.stdout
    assert f"then params file {preset(STYLE5)} entry '/**/controller'" in done.stdout
    # the bag names both layers: the vehicle's default preset, then the params file over it
    assert read_settings(bag).preset == 'controller_constant.yaml, controller_style5_field.yaml'


def test_vehicle_under_a_namespace_moves_every_topic_and_its_summary(
        sim_can_log: Path, tmp_path: Path, ros_subprocess_env) -> None:
    bag = tmp_path / 'bag'
    done = run([exe('boom_roll_bringup', 'vehicle'), '--replay', str(sim_can_log), '--replay-rate', '0',
                '--bag', str(bag), '--ros-args', '-r', '__ns:=/sprayer1', '-r', 'controller:__node:=damping',
                '-p', 'publish_raw_frames:=false'], ros_subprocess_env(5))
    assert done.returncode == 0, done.stderr[-3000:]
    assert '[sprayer1.damping]: style ' in done.stderr
    recorded = topics(bag)
    assert {'/sprayer1/chassis/state', '/sprayer1/boom/state', '/sprayer1/damper/command',
            '/sprayer1/controller/status', '/sprayer1/robot_description', '/tf', '/tf_static'} <= recorded
    assert not {t for t in recorded if t.startswith(('/chassis', '/boom', '/damper', '/controller'))}
    assert not {t for t in recorded if t.endswith(('can/rx', 'can/tx'))}  # -p reached the bridge
    # the summary heard the namespaced status: the fail-safe share and the bag's length
    assert 'vehicle: fail-safe ' in done.stdout and ' of 150 ticks' in done.stdout
    assert f'vehicle: bag {bag}: 2.98 of 2.98 s recorded' in done.stdout


@pytest.mark.parametrize('args, message', [
    (['-r', '__ns:=/sprayer1'], 'vehicle: refusing to start: -r: a ROS argument outside --ros-args'),
    (['--ros-args', '-r', '__node:=x'], 'vehicle: refusing to start: -r __node:=x: would give all its nodes'),
    (['--ros-args', '-r', 'bridge:__ns:=/x'], 'vehicle: refusing to start: -r bridge:__ns:=/x: would move one node'),
    (['--ros-args', '-p', 'nonsense:=1'], "vehicle: refusing to start: -p nonsense:=1: 'nonsense' is no parameter"),
    (['--ros-args', '-p', 'autostart:=false'], "parameter 'autostart' is set by vehicle itself"),
    (['--ros-args', '-p', 'hold_time:=-1.0'], "-p hold_time:=-1.0: parameter 'hold_time' = -1.0 out of range"),
    (['--ros-args', '--bogus'], 'vehicle: refusing to start: --ros-args --bogus: not a ROS argument'),
    (['--ros-args', '--log-level', 'nonsense'], "vehicle: refusing to start: --ros-args --log-level nonsense: "
                                                "Failed to parse ROS arguments: Couldn't parse log level"),
])
def test_vehicle_refuses_what_it_cannot_apply_in_one_line(
        args: list[str], message: str, ros_subprocess_env) -> None:
    done = run([exe('boom_roll_bringup', 'vehicle'), '--replay', 'unused.blf', *args], ros_subprocess_env(6))
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], done.stderr


def test_vehicle_refuses_a_params_file_with_no_entry_for_its_nodes(tmp_path: Path, ros_subprocess_env) -> None:
    path = tmp_path / 'sim.yaml'
    path.write_text('/**/sim:\n  ros__parameters:\n    seed: 3\n')
    done = run([exe('boom_roll_bringup', 'vehicle'), '--ros-args', '--params-file', str(path)],
               ros_subprocess_env(6))
    assert done.returncode == 2
    assert done.stderr.strip() == (f'vehicle: refusing to start: --params-file {path}: no entry for any '
                                   'of its nodes (/bridge, /controller, /tf_broadcaster, /run_summary); key one e.g. '
                                   '/**/controller:')


def test_bench_applies_a_params_file_and_p_to_its_controller(ros_subprocess_env) -> None:
    done = run([exe('boom_roll_bringup', 'bench'), '--scenario', 'wing_raise', '--duration', '1',
                '--style', 'constant', '--ros-args', '--params-file', preset(STYLE5),
                '-p', 'hold_time:=0.25'], ros_subprocess_env(7))
    assert done.returncode == 0, done.stderr[-3000:]
    assert 'bench: style 5 on wing_raise' in done.stdout
    assert "[controller]: style '5', 50 Hz" in done.stderr and 'hold 0.25 s' in done.stderr


@pytest.mark.parametrize('args, message', [
    (['--ros-args', '-r', '__ns:=/x'], 'bench: refusing to start: -r __ns:=/x: not supported'),
    (['--ros-args', '--log-level', 'debug'], 'bench: refusing to start: --ros-args --log-level debug: not supported'),
    (['--ros-args', '-p', 'seed:=3'], "bench: refusing to start: -p seed:=3: 'seed' is no parameter of controller"),
    (['--compare', 'constant,5', '--ros-args', '-p', "style:='5'"], 'bench: refusing to start: --compare'),
    (['-p', 'hold_time:=0.5'], 'bench: refusing to start: -p: a ROS argument outside --ros-args'),
])
def test_bench_refuses_what_it_cannot_apply_in_one_line(args: list[str], message: str, ros_subprocess_env) -> None:
    done = run([exe('boom_roll_bringup', 'bench'), '--duration', '1', *args], ros_subprocess_env(8))
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], done.stderr


def test_bench_through_can_names_its_virtual_bus(tmp_path: Path, ros_subprocess_env) -> None:
    done = run([exe('boom_roll_bringup', 'bench'), '--scenario', 'wing_raise', '--duration', '1',
                '--through-can'], ros_subprocess_env(7))
    assert done.returncode == 0, done.stderr[-3000:]
    assert 'socketcan:can0' not in done.stderr + done.stdout
    assert '[bridge]: bridge: virtual:boom_roll_bench_' in done.stderr


def test_vehicle_replays_its_own_bag_under_a_namespace(sim_can_log: Path, tmp_path: Path, ros_subprocess_env) -> None:
    vehicle, bag = exe('boom_roll_bringup', 'vehicle'), tmp_path / 'bag'
    under_ns = ['--ros-args', '-r', '__ns:=/sprayer1']
    first = run([vehicle, '--replay', str(sim_can_log), '--replay-rate', '0', '--bag', str(bag), *under_ns],
                ros_subprocess_env(8))
    assert first.returncode == 0, first.stderr[-3000:]
    assert '/sprayer1/can/rx' in topics(bag)
    again = run([vehicle, '--replay', str(bag), '--replay-rate', '0', *under_ns], ros_subprocess_env(8))
    assert again.returncode == 0, again.stderr[-3000:]
    assert f'[sprayer1.bridge]: replay {bag}: 750 frames read, 750 decoded' in again.stderr
    assert 'vehicle: lock-step: 150 ticks, 0 without a controller answer' in again.stdout
