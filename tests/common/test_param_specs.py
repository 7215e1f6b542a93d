"""ParamSpec tables without ROS: the check of a given value names the parameter, the value and
the rule (an integer given for a double says what to write), unknown names are refused, and
a params file must hold an entry for the node."""
from __future__ import annotations

import pytest

from boom_roll_common.param_specs import (
    ParamSpec,
    ParamSpecError,
    check_params_files,
    key_matches_node,
    params_files,
    read_params_doc,
    refuse_unknown,
)

RATE = ParamSpec('replay_rate', float, 1.0, 0.0, 1000.0, description='speed')
BITRATE = ParamSpec('bitrate', int, 0, 0, 8_000_000, unit='bit/s')
FLAG = ParamSpec('publish_range', bool, False)
STYLE = ParamSpec('style', str, 'a', choices=('a', 'b'))


@pytest.mark.parametrize('spec, value, why', [
    (RATE, 0, r"'replay_rate' = 0 invalid: an integer where ROS needs a double: write 0\.0 "
              r'\(allowed \[0, 1000\]\)'),
    (RATE, -1.0, r"'replay_rate' = -1\.0 invalid: allowed \[0, 1000\]$"),
    (RATE, float('nan'), r"= nan invalid: allowed \[0, 1000\]"),
    (RATE, 'fast', r"= 'fast' invalid: allowed \[0, 1000\]"),
    (RATE, True, r'= True invalid: allowed'),
    (BITRATE, 2.5, r'a double where ROS needs an integer \(allowed an integer in \[0, 8000000\] bit/s\)'),
    (BITRATE, 9_000_000, r'allowed an integer in \[0, 8000000\] bit/s'),
    (FLAG, 1, r'allowed true or false'),
    (STYLE, 'c', r"allowed one of 'a', 'b'"),
    (STYLE, 3, r"allowed one of 'a', 'b'"),
])
def test_a_bad_value_is_named_with_its_rule(spec: ParamSpec, value: object, why: str) -> None:
    with pytest.raises(ParamSpecError, match=why):
        spec.check(value)


@pytest.mark.parametrize('spec, value', [(RATE, 0.0), (RATE, 1000.0), (BITRATE, 250000), (FLAG, False),
                                         (STYLE, 'b')])
def test_a_good_value_passes(spec: ParamSpec, value: object) -> None:
    assert spec.check(value) == value


def test_help_line_names_type_default_range_and_unit() -> None:
    assert BITRATE.help_line() == '  bitrate (int, default 0, an integer in [0, 8000000] bit/s):  [bit/s]'
    assert RATE.help_line() == '  replay_rate (float, default 1.0, [0, 1000]): speed'


def test_unknown_names_refused_first_by_name_ros_own_and_prefixes_pass() -> None:
    refuse_unknown('/bridge', ['use_sim_time', 'qos_overrides./x.publisher.depth', 'bitrate'],
                   ['bitrate'], ('qos_overrides.',))
    with pytest.raises(ParamSpecError, match=r"unknown parameter 'bogus' \(and 'zzz'\); known: bitrate "
                                             r'\(node /bridge\)'):
        refuse_unknown('/bridge', ['zzz', 'bitrate', 'bogus'], ['bitrate'])


@pytest.mark.parametrize('key, fqn, matches', [
    ('/**/bridge', '/sprayer1/bridge', True), ('bridge', '/bridge', True), ('bridge', '/ns/bridge', False),
    ('/**', '/a/b', True), ('/**/controller', '/bridge', False), ('/*/bridge', '/ns/bridge', True)])
def test_key_matching_as_rcl(key: str, fqn: str, matches: bool) -> None:
    assert key_matches_node(key, fqn) is matches


def test_a_params_file_without_an_entry_for_the_node_is_refused(tmp_path) -> None:
    preset = tmp_path / 'controller_tuned.yaml'
    preset.write_text('/**/controller:\n  ros__parameters:\n    style: "5"\n')
    with pytest.raises(ParamSpecError, match=r"controller_tuned.yaml: no entry for node /bridge "
                                             r"\(keys: '/\*\*/controller'\); key it '/\*\*/bridge:'"):
        check_params_files([str(preset)], '/bridge')
    assert check_params_files([str(preset)], '/ns/controller') == [f"{preset} (entry '/**/controller')"]
    with pytest.raises(ParamSpecError, match=r'nope.yaml: cannot read it'):
        check_params_files([str(tmp_path / 'nope.yaml')], '/bridge')


def test_params_files_only_inside_ros_args() -> None:
    argv = ['--params-file', 'a', '--ros-args', '--params-file', 'b', '--', '--params-file', 'c',
            '--ros-args', '-p', 'x:=1', '--params-file', 'd']
    assert params_files(argv) == ['b', 'd']


@pytest.mark.parametrize('content, reason', [
    (None, r'cannot read it: No such file or directory'),
    (b'controller: [\n', r'not valid YAML'),
    (b'\xb0/s\n', r'not a UTF-8 text file \(byte 0\)'),
    (b'- 1\n', r'expected a mapping of node names \(NODE: ros__parameters: ...\)'),
    (b'', r'expected a mapping of node names'),
])
def test_one_params_file_reader_gives_every_reader_the_same_reason(tmp_path, content, reason) -> None:
    from boom_roll_bringup.ros_args import RosArgsError, parse_ros_args
    from boom_roll_controller.errors import ParameterError
    from boom_roll_controller.params import load_params_file

    path = tmp_path / 'p.yaml'
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(ParamSpecError, match=rf'^params file {path}: {reason}'):
        read_params_doc(path)
    with pytest.raises(ParamSpecError, match=rf'^params file {path}: {reason}'):
        check_params_files([str(path)], '/controller')
    with pytest.raises(ParameterError, match=rf'^params file {path}: {reason}'):
        load_params_file(path)
    with pytest.raises(RosArgsError, match=rf'^--params-file {path}: {reason}'):
        parse_ros_args(['--params-file', str(path)])
