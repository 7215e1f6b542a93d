"""The standard ROS arguments of a composing program, resolved per node (no ROS needed)."""
from __future__ import annotations

from pathlib import Path

import pytest

from boom_roll_bringup.ros_args import (
    Composition,
    RosArgs,
    RosArgsError,
    known_names,
    node_names,
    parse_ros_args,
    resolve,
    split_argv,
)

NODES = {'bridge': known_names(['channel', 'use_sim_time'], ('j1939.',)),
         'controller': known_names(['style', 'hold_time', 'use_sim_time']),
         'run_summary': known_names(())}
VEHICLE = Composition(NODES, reserved={'use_sim_time': 'set by the program'})


def _file(tmp_path: Path, text: str, name: str = 'params.yaml') -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_split_takes_every_ros_args_block_and_returns_after_the_double_dash() -> None:
    user, ros = split_argv(['--bag', 'b', '--ros-args', '-r', '__ns:=/s', '--', '--replay', 'x',
                            '--ros-args', '-p', 'a:=1'], 'vehicle')
    assert user == ['--bag', 'b', '--replay', 'x']
    assert ros == ['-r', '__ns:=/s', '-p', 'a:=1']


@pytest.mark.parametrize('arg', ['-r', '--params-file', '-p', '__ns:=/sprayer1'])
def test_a_ros_argument_outside_ros_args_is_refused_naming_it(arg: str) -> None:
    with pytest.raises(RosArgsError, match=rf'^{arg}: a ROS argument outside --ros-args'):
        split_argv([arg, 'x'], 'vehicle')


def test_parameters_leave_the_rcl_arguments_and_the_rest_stays() -> None:
    ros = parse_ros_args(['-r', '__ns:=/s1', '-p', 'hold_time:=0.5', '--log-level', 'debug',
                          '--disable-rosout-logs'])
    assert ros.rcl_args == ('-r', '__ns:=/s1', '--log-level', 'debug', '--disable-rosout-logs')
    assert ros.init_args()[0] == '--ros-args'
    assert ros.namespace == '/s1'
    assert [s.values for s in ros.params] == [{'hold_time': 0.5}]
    assert RosArgs().init_args() == []


@pytest.mark.parametrize('tokens, message', [
    (['--bogus'], r'--ros-args --bogus: not a ROS argument'),
    (['-p'], r'--ros-args -p: needs a value'),
    (['-p', 'hold_time=0.5'], r'-p hold_time=0.5: must be NAME:=VALUE'),
    (['-p', 'controller:hold_time:=0.5'], r'a node-specific -p does not exist'),
    (['-r', 'nothing'], r'-r nothing: must be \[NODE:\]FROM:=TO'),
    (['--params-file', '/nonexistent/p.yaml'], r'--params-file /nonexistent/p.yaml: cannot read it'),
])
def test_malformed_arguments_are_refused_naming_them(tokens: list[str], message: str) -> None:
    with pytest.raises(RosArgsError, match=message):
        parse_ros_args(tokens)


def test_a_params_file_reaches_the_node_it_names_under_any_namespace(tmp_path: Path) -> None:
    path = _file(tmp_path, "/**/controller:\n  ros__parameters:\n    style: '5'\n"
                           "/**/bridge:\n  ros__parameters:\n    j1939:\n      identity_number: 7\n")
    nodes, notes = resolve(parse_ros_args(['-r', '__ns:=/sprayer1', '--params-file', path]), VEHICLE)
    assert nodes['controller'].fqn == '/sprayer1/controller'
    assert nodes['controller'].values == {'style': '5'}
    assert nodes['controller'].origins['style'] == f"params file {path} entry '/**/controller'"
    assert nodes['bridge'].values == {'j1939.identity_number': 7}  # nested names flattened
    assert nodes['run_summary'].values == {} and notes == []


def test_later_arguments_win_and_a_global_p_reaches_every_node_that_has_it(tmp_path: Path) -> None:
    path = _file(tmp_path, "controller:\n  ros__parameters:\n    hold_time: 0.5\n")
    nodes, _ = resolve(parse_ros_args(['--params-file', path, '-p', 'hold_time:=0.25',
                                       '-p', 'channel:=can1']), VEHICLE)
    assert nodes['controller'].values == {'hold_time': 0.25}
    assert nodes['bridge'].values == {'channel': 'can1'}


def test_an_entry_for_a_renamed_node_follows_its_new_name(tmp_path: Path) -> None:
    path = _file(tmp_path, "/s1/damping:\n  ros__parameters:\n    hold_time: 0.5\n")
    ros = parse_ros_args(['-r', '__ns:=/s1', '-r', 'controller:__node:=damping', '--params-file', path])
    assert node_names(ros, VEHICLE)['controller'] == '/s1/damping'
    assert resolve(ros, VEHICLE)[0]['controller'].values == {'hold_time': 0.5}


def test_an_entry_for_no_node_is_noted_and_a_file_for_no_node_refused(tmp_path: Path) -> None:
    both = _file(tmp_path, "sim:\n  ros__parameters:\n    seed: 3\n"
                           "controller:\n  ros__parameters:\n    hold_time: 0.5\n", 'both.yaml')
    _, notes = resolve(parse_ros_args(['--params-file', both]), VEHICLE)
    assert notes == [f"params file {both} entry 'sim': no node of vehicle has this name "
                     '(/bridge, /controller, /run_summary); not applied']
    other = _file(tmp_path, "sim:\n  ros__parameters:\n    seed: 3\n", 'other.yaml')
    with pytest.raises(RosArgsError, match=rf'--params-file {other}: no entry for any of its nodes'):
        resolve(parse_ros_args(['--params-file', other]), VEHICLE)


@pytest.mark.parametrize('tokens, message', [
    (['-p', 'nonsense:=1'], r"-p nonsense:=1: 'nonsense' is no parameter of bridge, controller, run_summary"),
    (['-p', 'use_sim_time:=true'], r"parameter 'use_sim_time' is set by vehicle itself: set by the program"),
    (['-r', '__node:=x'], r'-r __node:=x: would give all its nodes \(bridge, controller, run_summary\) one name'),
    (['-r', 'bridge:__ns:=/x'], r'-r bridge:__ns:=/x: would move one node away'),
    (['-r', 'sim:__node:=x'], r"-r sim:__node:=x: no node 'sim' in vehicle"),
    (['-r', '__ns:=sprayer1'], r'-r __ns:=sprayer1: a namespace must be absolute'),
])
def test_what_the_composition_cannot_apply_is_refused(tokens: list[str], message: str) -> None:
    with pytest.raises(RosArgsError, match=message):
        resolve(parse_ros_args(tokens), VEHICLE)


def test_a_composition_without_remaps_or_with_option_nodes_refuses_them(tmp_path: Path) -> None:
    bench = Composition({'controller': known_names(['style'])}, unsupported_nodes={'sim': 'use --seed'},
                        remaps_supported=False, prog='bench')
    with pytest.raises(RosArgsError, match=r'-r __ns:=/x: not supported'):
        resolve(parse_ros_args(['-r', '__ns:=/x']), bench)
    path = _file(tmp_path, "/**/sim:\n  ros__parameters:\n    seed: 3\n")
    with pytest.raises(RosArgsError, match=rf"params file {path} entry '/\*\*/sim': use --seed"):
        resolve(parse_ros_args(['--params-file', path]), bench)
