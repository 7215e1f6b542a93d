"""The bridge refuses what it cannot use in one line (rc 2), never retrying or a traceback:
a parameter outside its range or of the wrong type, an interface type python-can lacks."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from boom_roll_bridge.bus import check_interface
from boom_roll_bridge.errors import BridgeConfigError
from support.refused_nodes import Refusal, refuse_in_a_process
from support.ros import subprocess_env

REPO = Path(__file__).resolve().parents[2]


def bridge_exe() -> str:
    from ament_index_python.packages import get_package_prefix

    return str(Path(get_package_prefix('boom_roll_bridge')) / 'lib' / 'boom_roll_bridge' / 'bridge')


def run_bridge(env: dict[str, str], *ros_args: str) -> tuple[int, list[str]]:
    done = subprocess.run([bridge_exe(), '--ros-args', *ros_args], env=env, capture_output=True,
                          text=True, timeout=60)
    return done.returncode, done.stderr.strip().splitlines()


@pytest.mark.parametrize('value, shown, why', [
    ('-5.0', '-5.0', 'allowed [0, 1000] Hz'),
    ('5', '5', 'an integer where ROS needs a double: write 5.0 (allowed [0, 1000] Hz)'),
    ('fast', "'fast'", 'allowed [0, 1000] Hz')])
def test_command_rate_out_of_range_or_not_a_double(ros_subprocess_env, value, shown, why):
    rc, err = run_bridge(ros_subprocess_env(1), '-p', f'command_rate:={value}', '-p', 'interface:=virtual')
    assert rc == 2
    assert err == [f"bridge: refusing to start: parameter 'command_rate' = {shown} invalid: {why}"]


def test_an_unknown_interface_type_is_refused_at_once(ros_subprocess_env):
    rc, err = run_bridge(ros_subprocess_env(2), '-p', 'interface:=virtuall')
    assert rc == 2 and len(err) == 1
    assert err[0].startswith("bridge: refusing to start: parameter interface: unknown CAN interface type "
                             "'virtuall'; known: ")
    assert 'socketcan' in err[0] and 'virtual' in err[0].split('known: ')[1].split(', ')


def test_check_interface_names_the_known_ones():
    import can

    for name in can.interfaces.VALID_INTERFACES:
        check_interface(name)
    with pytest.raises(BridgeConfigError, match=r"bridge\.yaml: bus\.interface: unknown CAN interface type "
                                                r"'sockectan'; known: .*\bsocketcan\b"):
        check_interface('sockectan', 'bridge.yaml: bus.interface')


def test_a_typo_in_the_mapping_file_interface_is_refused(tmp_path):
    import yaml
    from tests.bridge.conftest import BRIDGE_YAML

    config = yaml.safe_load(BRIDGE_YAML.read_text())
    config['bus']['interface'] = 'pcann'
    config['dbc'] = str((BRIDGE_YAML.parent / config['dbc']).resolve())
    path = tmp_path / 'bridge.yaml'
    path.write_text(yaml.safe_dump(config))
    # In a process of its own (support.refused_nodes): a refused node's teardown has hung a worker.
    refused = refuse_in_a_process({'typo': Refusal('bridge', {'config_file': str(path)})}, subprocess_env(5))
    with pytest.raises(BridgeConfigError, match=f"{path}: bus.interface: unknown CAN interface type 'pcann'"):
        refused.raise_for('typo')


REPLAY_RATE_INT = ("bridge: refusing to start: parameter 'replay_rate' = 0 invalid: an integer where ROS "
                   'needs a double: write 0.0 (allowed [0, 1000])')


@pytest.mark.parametrize('args, expected', [
    (['-p', 'bogus_param:=3'], "bridge: refusing to start: unknown parameter 'bogus_param'; known: "),
    (['-p', 'replay_rate:=0'], REPLAY_RATE_INT),
    (['--params-file', str(REPO / 'config' / 'controller_tuned.yaml')],
     f"bridge: refusing to start: params file {REPO / 'config' / 'controller_tuned.yaml'}: no entry for "
     "node /bridge (keys: '/**/controller'); key it '/**/bridge:'"),
])
def test_unknown_mistyped_and_foreign_parameters_refused_by_name(ros_subprocess_env, args, expected):
    rc, err = run_bridge(ros_subprocess_env(3), '-p', 'interface:=virtual', *args)
    assert rc == 2 and len(err) == 1, err
    assert err[0].startswith(expected), err


def test_a_managed_bridge_fails_configure_on_an_unknown_parameter(ros_context, channel):
    from rclpy.lifecycle import TransitionCallbackReturn as R
    from rclpy.parameter import Parameter
    from tests.bridge.conftest import BRIDGE_YAML

    from boom_roll_bridge.node import BridgeNode

    values = {'config_file': str(BRIDGE_YAML), 'interface': 'virtual', 'channel': channel, 'bogus': 1}
    node = BridgeNode(context=ros_context, autostart=False,
                      parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
    try:
        node.report_transition_errors = False
        assert node.trigger_configure() == R.FAILURE and node.state_label == 'unconfigured'
        assert isinstance(node.transition_error, BridgeConfigError)
        assert "unknown parameter 'bogus'" in str(node.transition_error)
        assert node.bus is None  # nothing left open
    finally:
        node.destroy_node()
