"""BridgeNode as a managed node: what each lifecycle transition does to the bus (issue 14)."""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from boom_roll_common.samples import DamperMode
from support.refused_nodes import Refusal, refuse_in_a_process
from support.ros import subprocess_env

REPO = Path(__file__).resolve().parents[2]
BRIDGE_YAML = REPO / 'config' / 'bridge.yaml'


def make_bridge(context, channel: str, **kwargs):
    from rclpy.parameter import Parameter

    from boom_roll_bridge.node import BridgeNode

    values = {'config_file': str(BRIDGE_YAML), 'interface': 'virtual', 'channel': channel}
    return BridgeNode(context=context, start_parameter_services=False,
                      parameter_overrides=[Parameter(k, value=v) for k, v in values.items()],
                      **kwargs)


def state(node) -> str:
    return node._state_machine.current_state[1]


def spin_for(executor, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)


def commands(ecu) -> list:
    out = []
    while (cmd := ecu.poll_command(0.0)) is not None:
        out.append(cmd)
    return out


@pytest.fixture
def ecu(channel, sim_codec):
    from boom_roll_bridge.damper_ecu import DamperEcu, open_ecu_bus

    bus = open_ecu_bus(channel, sim_codec)
    yield DamperEcu(bus, sim_codec)
    bus.shutdown()


def test_each_transition_on_a_virtual_bus(ros_context, channel, ecu, spin):
    import can.interfaces.virtual as virtual
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.lifecycle import TransitionCallbackReturn as R

    bridge = make_bridge(ros_context, channel, autostart=False)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(bridge)
    try:
        assert state(bridge) == 'unconfigured' and bridge.bus is None
        assert bridge.trigger_configure() == R.SUCCESS
        assert state(bridge) == 'inactive' and bridge.bus is not None
        assert len(virtual.channels[channel]) == 2  # the bus is open: the ECU's and the bridge's
        spin_for(executor, 0.3)  # a command period is 20 ms: the scheduler would have sent
        assert commands(ecu) == [] and bridge.frames_transmitted == 0

        assert bridge.trigger_activate() == R.SUCCESS and bridge.active
        got: list = []
        assert spin(executor, lambda: got.extend(commands(ecu)) or len(got) >= 2, 10.0)

        commands(ecu)  # frames go out on the executor thread only: none while it is idle
        sent = bridge.frames_transmitted
        assert bridge.trigger_deactivate() == R.SUCCESS and state(bridge) == 'inactive'
        (last,) = commands(ecu)
        assert last.mode is DamperMode.FAILSAFE and np.all(last.currents == 0.0)
        assert bridge.frames_transmitted == sent + 1
        spin_for(executor, 0.3)
        assert commands(ecu) == []

        assert bridge.trigger_cleanup() == R.SUCCESS and state(bridge) == 'unconfigured'
        assert bridge.bus is None and len(virtual.channels[channel]) == 1  # only the ECU's
    finally:
        executor.shutdown()
        bridge.destroy_node()


@pytest.mark.parametrize('how', ['keyword', 'parameter'])
def test_autostart_false_stays_unconfigured(ros_context, channel, ecu, how):
    import can.interfaces.virtual as virtual
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from boom_roll_bridge.node import BridgeNode

    if how == 'keyword':
        bridge = make_bridge(ros_context, channel, autostart=False)
    else:
        bridge = BridgeNode(context=ros_context, start_parameter_services=False, parameter_overrides=[
            Parameter('config_file', value=str(BRIDGE_YAML)), Parameter('interface', value='virtual'),
            Parameter('channel', value=channel), Parameter('autostart', value=False)])
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(bridge)
    try:
        spin_for(executor, 0.2)
        assert state(bridge) == 'unconfigured' and bridge.bus is None and not bridge.active
        assert len(virtual.channels[channel]) == 1 and commands(ecu) == []
    finally:
        executor.shutdown()
        bridge.destroy_node()


def test_autostart_default_is_active(ros_context, channel):
    bridge = make_bridge(ros_context, channel)
    try:
        assert state(bridge) == 'active' and bridge.active and bridge.bus is not None
    finally:
        bridge.destroy_node()


def test_a_failed_configure_leaves_it_unconfigured_with_the_reason():
    from boom_roll_bridge.errors import BridgeConfigError

    values = {'config_file': str(BRIDGE_YAML), 'interface': 'no_such_bus'}
    # In a process of its own (support.refused_nodes): a failed node's teardown has hung a worker.
    failed = refuse_in_a_process({'bus': Refusal('bridge', values, kwargs={'autostart': False},
                                                 transitions=('configure',), probes=('bus',))},
                                 subprocess_env(5)).transitions('bus')
    assert failed.steps == [('configure', 'FAILURE', 'unconfigured')] and failed.probes == {'bus': 'None'}
    assert isinstance(failed.error, BridgeConfigError)
    assert 'no_such_bus' in str(failed.error)
