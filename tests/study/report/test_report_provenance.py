"""report names the style and the preset each bag ran, from what the bag holds: the styles on
/controller/status, the controller's start line on /rosout (the params file it was started
with, or overrides), and says so when the bag holds neither."""
from __future__ import annotations

import dataclasses
import subprocess
from pathlib import Path

import pytest

from boom_roll_controller.params import ControllerParams
from boom_roll_sim.batch import Case, run_batch
from boom_roll_study.report.bagio import project_typestore, write_series_bag
from boom_roll_study.report.cli import main
from boom_roll_study.report.provenance import RunSettings, read_settings

START = ("style 'wing', 50 Hz, default 0 A (5 kN*s/m), triggered 2 A (123 kN*s/m), hold 0.5 s, "
         "ramp 0.1 s; from /opt/share/boom_roll_controller/config/controller_wing.yaml "
         "(entry '/**/controller')")


def _zero(cls, **given):
    """A message of `cls` with `given` fields and zeros, '' or False elsewhere (nested headers)."""
    values = {}
    for f in dataclasses.fields(cls):
        if f.name in given:
            values[f.name] = given[f.name]
        elif f.type in ('int', 'float'):
            values[f.name] = 0
        elif f.type == 'str':
            values[f.name] = ''
        elif f.type == 'bool':
            values[f.name] = False
    return cls(**values)


def _controller_bag(path: Path, styles: list[str], log: list[tuple]) -> Path:
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    ours, jazzy = project_typestore(), get_typestore(Stores.ROS2_JAZZY)
    T, J = ours.types, jazzy.types
    header = T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0),
                                      frame_id='')
    with Writer(path, version=9) as w:
        status = w.add_connection('/controller/status', 'boom_roll_msgs/msg/ControllerStatus',
                                  typestore=ours)
        rosout = w.add_connection('/rosout', 'rcl_interfaces/msg/Log', typestore=jazzy)
        t = 1
        for name, text, *logged in log:  # logged: the line's log stamp (s), 0 if not given
            stamp = J['builtin_interfaces/msg/Time'](sec=logged[0] if logged else 0, nanosec=0)
            msg = J['rcl_interfaces/msg/Log'](stamp=stamp, level=20, name=name, msg=text, file='',
                                              function='', line=0)
            w.write(rosout, t, jazzy.serialize_cdr(msg, 'rcl_interfaces/msg/Log'))
            t += 1
        for style in styles:
            msg = _zero(T['boom_roll_msgs/msg/ControllerStatus'], header=header, style=style)
            w.write(status, t, ours.serialize_cdr(msg, 'boom_roll_msgs/msg/ControllerStatus'))
            t += 1
    return path


def test_a_controller_started_with_a_params_file_names_it(tmp_path):
    bag = _controller_bag(tmp_path / 'b', ['wing', 'wing'], [('sim', 'hello'), ('controller', START)])
    got = read_settings(bag)
    assert got.style == 'wing' and got.preset == 'controller_wing.yaml'
    assert got.describe() == ('style wing; preset controller_wing.yaml; 50 Hz, default 0 A '
                              '(5 kN*s/m), triggered 2 A (123 kN*s/m), hold 0.5 s, ramp 0.1 s')


def test_overrides_a_style_change_and_parameter_changes_are_named(tmp_path):
    start = START.split('; from ')[0] + '; from overrides use_sim_time, style'
    bag = _controller_bag(tmp_path / 'b', ['wing', '5', 'wing'],
                          [('sprayer1.controller', start),
                           ('sprayer1.controller', "parameters changed: style='5'")])
    got = read_settings(bag)
    assert got.style == 'wing, 5 (changed during the run)'
    assert got.preset == ('not recorded (the program gave the controller its values as '
                          'overrides); 1 parameter change(s) during the run')


FIVE = START.replace("style 'wing'", "style '5'").replace('controller_wing.yaml', 'controller_style5_field.yaml')


def test_another_graphs_start_line_of_another_style_is_not_the_bags(tmp_path):
    # /rosout is transient local: a live controller of another graph in the domain hands the bag
    # its recent lines, here before the bag's own; the bag's statuses say style 5.
    bag = _controller_bag(tmp_path / 'b', ['5', '5'], [('controller', START, 100), ('controller', FIVE, 103),
                                                       ('recorder', f'recording to {tmp_path / "b"} (mcap): all topics', 104)])
    got = read_settings(bag)
    assert got.style == '5' and got.preset == 'controller_style5_field.yaml'


def test_of_two_start_lines_of_the_bags_style_the_one_nearest_its_recorders_start_counts(tmp_path):
    other = FIVE.replace('controller_style5_field.yaml', 'controller_tuned.yaml')
    recording = f'recording to {tmp_path / "b"} (mcap): all topics'
    bag = _controller_bag(tmp_path / 'b', ['5'], [
        ('recorder', f'recording to {tmp_path / "elsewhere"} (mcap): all topics', 96),  # the other graph's
        ('controller', other, 95), ('controller', "parameters changed: hold_time=1.0", 97),
        ('controller', FIVE, 102), ('recorder', recording, 103),
        ('controller', "parameters changed: ramp_time=0.2", 104)])
    got = read_settings(bag)
    assert got.preset == 'controller_style5_field.yaml; 1 parameter change(s) during the run'
    assert got.changes == ('ramp_time=0.2',)


def test_a_bag_without_controller_topics_says_so():
    assert RunSettings().describe() == ('style unknown (no /controller/status); preset unknown '
                                        '(no controller start line on /rosout)')


def test_report_prints_the_settings_line_of_every_bag(tmp_path, capsys):
    r = run_batch([Case('wing_raise', ControllerParams(style='wing'), seed=0, duration=2.0)])[0]
    bag = write_series_bag(tmp_path / 'sim', r.series)
    assert main([str(bag)]) == 0
    assert capsys.readouterr().out.rstrip().splitlines()[-1] == (
        'sim: style unknown (no /controller/status); preset unknown (no controller start line '
        'on /rosout)')


@pytest.mark.slow
def test_a_bench_bag_names_its_style_and_preset_and_holds_the_frames(tmp_path, ros_subprocess_env):
    from ament_index_python.packages import get_package_prefix
    from rosbags.rosbag2 import Reader

    bench = Path(get_package_prefix('boom_roll_bringup')) / 'lib' / 'boom_roll_bringup' / 'bench'
    done = subprocess.run([str(bench), '--style', '5', '--duration', '1', '--bag',
                           str(tmp_path / 'bag')], capture_output=True, text=True, timeout=180,
                          env=ros_subprocess_env(5))
    assert done.returncode == 0, done.stderr[-3000:]
    got = read_settings(tmp_path / 'bag')
    assert got.style == '5'
    assert got.preset == 'controller_style5_field.yaml'
    assert got.values is not None and got.values.startswith('50 Hz, default ')
    with Reader(tmp_path / 'bag') as reader:  # TF as a vehicle bag: static frames, the boom's roll
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts['/tf_static'] == 1 and counts['/tf'] >= 90 and counts['/robot_description'] == 1
