"""BenchConfig: the bench's library input, validated field by field without ROS; the CLI
builds the same configs from argv."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from boom_roll_bringup.bench import BenchConfig, BenchConfigError
from boom_roll_bringup.bench_cli import build_parser, configs_from_args
from boom_roll_controller.params import ControllerParams


@pytest.mark.parametrize('changes,match', [
    (dict(scenario=''), r"BenchConfig\.scenario = '': must be a scenario name"),
    (dict(style='7'), r"BenchConfig\.style = '7': must be one of constant, wing, 2, 3, 4, 5, 6, skyhook"),
    (dict(seed=-1), r'BenchConfig\.seed = -1: must be an int >= 0'),
    (dict(seed=1.5), r'BenchConfig\.seed = 1\.5: must be an int'),
    (dict(duration=0.0), r'BenchConfig\.duration = 0\.0: must be None .* > 0'),
    (dict(duration=float('nan')), r'BenchConfig\.duration = nan'),
    (dict(storage='zip'), r"BenchConfig\.storage = 'zip': must be one of mcap, sqlite3"),
    (dict(machine=''), r"BenchConfig\.machine = ''"),
    (dict(bag='out'), r"BenchConfig\.bag = 'out': must be a Path or None"),
    (dict(params_file='p.yaml'), r"BenchConfig\.params_file = 'p\.yaml': must be a Path"),
    (dict(through_can=1), r'BenchConfig\.through_can = 1: must be True or False'),
    (dict(realtime='yes'), r"BenchConfig\.realtime = 'yes'"),
    (dict(ros_domain='lan'), r"BenchConfig\.ros_domain = 'lan': must be 'auto', 'env' or a domain id in \[0, 232\]"),
    (dict(ros_domain=233), r'BenchConfig\.ros_domain = 233'),
    (dict(ros_domain=True), r'BenchConfig\.ros_domain = True'),
    (dict(overrides=['hold_time=1']), r'BenchConfig\.overrides .*: must be a tuple'),
    (dict(overrides=('hold_time',)), r"BenchConfig\.overrides 'hold_time': expected NAME=VALUE"),
    (dict(overrides=('bogus=1',)), r"BenchConfig\.overrides 'bogus=1': expected NAME=VALUE"),
    (dict(overrides=('hold_time=abc',)), r'BenchConfig\.overrides hold_time=abc: must be a number'),
    (dict(params=ControllerParams(style='wing')), r"BenchConfig\.style = '5': must be the style "
                                                  r"of params \('wing'\)"),
    (dict(params=ControllerParams(style='5'), overrides=('hold_time=1',)),
     r'BenchConfig\.params = .*: must be given alone'),
])
def test_a_bad_field_is_refused_naming_it(changes, match):
    with pytest.raises(BenchConfigError, match=match):
        BenchConfig(**changes)


def test_params_given_are_the_controllers_as_they_are():
    params = ControllerParams(style='wing', wing_triggered_current=1.5)
    assert BenchConfig(style='wing', params=params).controller_params() == (params, None)


def test_a_style_takes_its_preset_with_the_overrides_on_top():
    params, preset = BenchConfig(style='5', overrides=('hold_time=1.5',)).controller_params()
    assert params.style == '5' and params.hold_time == 1.5
    assert preset is not None and preset.name == 'controller_style5_field.yaml'


def test_the_cli_turns_argv_into_configs(tmp_path: Path):
    opts = build_parser().parse_args(['--scenario', 'wing_raise', '--compare', 'wing,5', '--seed',
                                      '3', '--duration', '2', '--set', 'hold_time=1', '--bag',
                                      str(tmp_path / 'b'), '--through-can'])
    configs = configs_from_args(opts)
    assert [c.style for c in configs] == ['wing', '5']
    assert [c.bag for c in configs] == [tmp_path / 'b' / 'b_wing', tmp_path / 'b' / 'b_5']
    assert all(c.scenario == 'wing_raise' and c.seed == 3 and c.duration == 2.0
               and c.overrides == ('hold_time=1',) and c.through_can for c in configs)
    # The command prints metrics only: its runs keep no series (memory bounded over hours).
    assert not any(c.keep_series for c in configs)
    one = configs_from_args(build_parser().parse_args([]))
    assert one == [BenchConfig(keep_series=False)]


def test_building_a_config_loads_no_ros():
    code = ('import sys, boom_roll_bringup.bench as b; b.BenchConfig().controller_params(); '
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'rclpy', 'can'}))")
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == '[]'
