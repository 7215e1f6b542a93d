"""The controller as a ROS 2 driver: presets under a namespace, relative topic names, two graphs
side by side, best-effort sensor publishers, qos_overrides, frame ids; in-process and the
installed executable under `-r __ns:=/sprayer1`."""
from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from boom_roll_controller.errors import ParameterError
from boom_roll_controller.params import entries_for_node, key_matches_node, load_params_file
from support.refused_nodes import Refusal, Refusals, refuse_in_a_process
from support.ros import subprocess_env

REPO = Path(__file__).resolve().parents[2]
CONFIG = REPO / 'config'
EXE = REPO / 'install' / 'boom_roll_controller' / 'lib' / 'boom_roll_controller' / 'controller'
PRESETS = sorted(p.name for p in CONFIG.glob('controller_*.yaml'))


@pytest.mark.parametrize('key,fqn,matches', [
    ('/**/controller', '/controller', True),
    ('/**/controller', '/sprayer1/controller', True),
    ('/**/controller', '/a/b/controller', True),
    ('/**', '/sprayer1/controller', True),
    ('controller', '/controller', True),
    ('controller', '/sprayer1/controller', False),  # a rooted key matches only the root namespace
    ('/sprayer1/controller', '/sprayer1/controller', True),
    ('/sprayer1/controller', '/sprayer2/controller', False),
    ('/*/controller', '/sprayer1/controller', True),
    ('/*/controller', '/controller', False),
    ('/sprayer*/controller', '/sprayer7/controller', True),
    ('/**/bridge', '/sprayer1/controller', False),
    ('', '/controller', False),
])
def test_params_file_keys_match_nodes_as_rcl_does(key: str, fqn: str, matches: bool) -> None:
    assert key_matches_node(key, fqn) is matches


@pytest.mark.parametrize('preset', PRESETS)
def test_every_preset_applies_in_any_namespace(preset: str) -> None:
    keys, _ = entries_for_node(CONFIG / preset, '/sprayer1/controller')
    assert keys == ['/**/controller']
    load_params_file(CONFIG / preset)  # the core's loader takes the key too


def _ns_context(args: list[str]) -> Any:
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(args=['controller', '--ros-args', *args], context=ctx,
               domain_id=int(os.environ['ROS_DOMAIN_ID']))
    return ctx


def test_preset_applies_under_a_namespace_in_process() -> None:
    import rclpy

    from boom_roll_controller.node import ControllerNode
    path = CONFIG / 'controller_style5_field.yaml'
    ctx = _ns_context(['--params-file', str(path), '-r', '__ns:=/sprayer1'])
    try:
        node = ControllerNode(context=ctx, start_parameter_services=False, params_files=[str(path)])
        try:
            assert node.get_fully_qualified_name() == '/sprayer1/controller'
            assert node.controller.params[0] == load_params_file(path)
            assert node.controller.params[0].style == '5'
            topics = {name for name, _ in node.get_publisher_names_and_types_by_node('controller', '/sprayer1')}
            assert {'/sprayer1/damper/command', '/sprayer1/controller/status', '/diagnostics'} <= topics
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


BAD_DRIVER_PARAMETERS = [
    ('qos_overrides./damper/comand.publisher.depth', 3,
     r"parameter 'qos_overrides./damper/comand.publisher.depth' overrides no QoS of node /controller"),
    ('qos_overrides./damper/command.publisher.reliability', 'sometimes',
     r"parameter 'qos_overrides./damper/command.publisher.reliability'.*sometimes.*allowed history"),
    ('command_frame_id', '/boom link', r"parameter 'command_frame_id' = '/boom link' invalid: allowed a non-empty"),
    ('command_frame_id', '', r"parameter 'command_frame_id' = '' invalid"),
]


@pytest.fixture(scope='module')
def refused(tmp_path_factory: pytest.TempPathFactory) -> Refusals:
    """This module's refused controllers, constructed in one process of its own
    (support.refused_nodes: a refused node's teardown has hung a pytest worker)."""
    old_style = tmp_path_factory.mktemp('refused') / 'old_style.yaml'
    old_style.write_text("controller:\n  ros__parameters:\n    style: '5'\n")
    cases = {f'{name}={value!r}': Refusal('controller', {name: value}) for name, value, _ in BAD_DRIVER_PARAMETERS}
    cases['old style'] = Refusal('controller', cli_args=('--ros-args', '--params-file', str(old_style)),
                                 context_args=('-r', '__ns:=/sprayer1'))
    return refuse_in_a_process(cases, subprocess_env(5))


def test_params_file_without_an_entry_for_the_node_is_refused(refused: Refusals) -> None:
    with pytest.raises(ParameterError, match=r"old_style.yaml: no entry for node /sprayer1/controller "
                                             r"\(keys: 'controller'\); key it '/\*\*/controller:'"):
        refused.raise_for('old style')


class Graph:
    """One controller in namespace `ns` and a probe publishing/subscribing relative names there."""

    def __init__(self, context: Any, ns: str, sensor_qos: Any = 10, **overrides: Any) -> None:
        from rclpy.node import Node
        from rclpy.parameter import Parameter

        from boom_roll_controller.node import ControllerNode
        from boom_roll_msgs.msg import BoomState, ChassisState, ControllerStatus, DamperCommand
        self.ctl = ControllerNode(context=context, namespace=ns, start_parameter_services=False,
                                  parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
        self.io = Node('probe', namespace=ns, context=context, start_parameter_services=False)
        self.pub_chassis = self.io.create_publisher(ChassisState, 'chassis/state', sensor_qos)
        self.pub_boom = self.io.create_publisher(BoomState, 'boom/state', sensor_qos)
        self.commands: list[Any] = []
        self.status: list[Any] = []
        self.io.create_subscription(DamperCommand, 'damper/command', self.commands.append, 50)
        self.io.create_subscription(ControllerStatus, 'controller/status', self.status.append, 50)

    def send(self, chassis_rate: float, boom_rate: float) -> None:
        from boom_roll_common import conversions as conv
        from support import synthetic as syn
        t = self.io.get_clock().now().nanoseconds * 1e-9
        self.pub_chassis.publish(conv.chassis_to_msg(syn.chassis(t, roll=0.0, roll_rate=chassis_rate)))
        self.pub_boom.publish(conv.boom_to_msg(syn.boom(t, roll=0.0, roll_rate=boom_rate)))

    def close(self) -> None:
        self.io.destroy_node()
        self.ctl.destroy_node()


def _pump(executor: Any, graphs: list[Graph], cond: Callable[[], bool], spin: Callable[..., bool],
          timeout: float = 8.0) -> bool:
    next_pub = [0.0]

    def step() -> bool:
        if time.monotonic() >= next_pub[0]:
            for g in graphs:
                g.send(0.05, 0.02)
            next_pub[0] = time.monotonic() + 0.01
        return cond()
    return spin(executor, step, timeout)


def test_two_namespaced_graphs_side_by_side_no_cross_talk(ros_context: Any, spin: Callable[..., bool]) -> None:
    from rclpy.executors import SingleThreadedExecutor

    from boom_roll_common.samples import DamperMode
    one = Graph(ros_context, '/sprayer1', style='5', filter='lowlag')
    two = Graph(ros_context, '/sprayer2', style='constant', default_current=0.5)
    executor = SingleThreadedExecutor(context=ros_context)
    for g in (one, two):
        executor.add_node(g.ctl)
        executor.add_node(g.io)
    try:
        # Only sprayer1's probe publishes sensors; each probe hears its own controller only.
        assert _pump(executor, [one], lambda: bool(one.commands) and one.commands[-1].mode == DamperMode.TRIGGERED
                     and len(two.status) > 5, spin)
        assert {s.style for s in one.status} == {'5'} and {s.style for s in two.status} == {'constant'}
        assert two.status[-1].messages_received == 0 and one.status[-1].messages_received > 0
        assert all(c.currents[0] == 0.5 for c in two.commands)
        assert one.pub_chassis.get_subscription_count() == 1 and two.pub_chassis.get_subscription_count() == 1
    finally:
        executor.shutdown()
        one.close()
        two.close()


def test_best_effort_sensor_publisher_reaches_the_controller(ros_context: Any, spin: Callable[..., bool]) -> None:
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import qos_profile_sensor_data

    g = Graph(ros_context, '/', sensor_qos=qos_profile_sensor_data, style='5', filter='lowlag')
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(g.ctl)
    executor.add_node(g.io)
    try:
        assert _pump(executor, [g], lambda: bool(g.status) and g.status[-1].messages_received > 10, spin)
        assert g.commands[-1].header.frame_id == 'boom_link' and g.status[-1].header.frame_id == 'boom_link'
    finally:
        executor.shutdown()
        g.close()


@pytest.mark.parametrize('sim_time,expected', [(False, 'BEST_EFFORT'), (True, 'RELIABLE')])
def test_sensor_subscriptions_best_effort_live_reliable_on_sim_time(ros_context: Any, sim_time: bool,
                                                                    expected: str) -> None:
    """A lock-step driver advances /clock once every reliable reader has acknowledged the
    period's samples: on sim time the readers must be reliable, live they take any publisher."""
    from rclpy.parameter import Parameter
    from rclpy.qos import ReliabilityPolicy

    from boom_roll_controller.node import ControllerNode
    node = ControllerNode(context=ros_context, start_parameter_services=False,
                          parameter_overrides=[Parameter('use_sim_time', value=sim_time)])
    try:
        assert {s.qos_profile.reliability for s, _, _ in node._inputs} == {ReliabilityPolicy[expected]}
    finally:
        node.destroy_node()


def test_qos_overrides_are_honoured(ros_context: Any) -> None:
    from rclpy.parameter import Parameter
    from rclpy.qos import ReliabilityPolicy

    from boom_roll_controller.node import ControllerNode
    node = ControllerNode(context=ros_context, namespace='/sprayer1', start_parameter_services=False,
                          parameter_overrides=[
                              Parameter('qos_overrides./sprayer1/damper/command.publisher.depth', value=3),
                              Parameter('qos_overrides./sprayer1/chassis/state.subscription.reliability',
                                        value='reliable')])
    try:
        assert node._pub_cmd.qos_profile.depth == 3
        subs = {s.topic_name: s for s, _, _ in node._inputs}
        assert subs['/sprayer1/chassis/state'].qos_profile.reliability == ReliabilityPolicy.RELIABLE
        assert subs['/sprayer1/boom/state'].qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
    finally:
        node.destroy_node()


@pytest.mark.parametrize('name,value,match', BAD_DRIVER_PARAMETERS)
def test_bad_driver_parameters_refused(refused: Refusals, name: str, value: Any, match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        refused.raise_for(f'{name}={value!r}')


def test_executable_under_a_namespace_runs_the_preset(ros_subprocess_env: Callable[[int], dict],
                                                      spin: Callable[..., bool]) -> None:
    if not EXE.exists():
        pytest.skip('not built: run make build')
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from boom_roll_msgs.msg import ControllerStatus
    env = ros_subprocess_env(3)
    preset = CONFIG / 'controller_style5_field.yaml'
    proc = subprocess.Popen([str(EXE), '--ros-args', '--params-file', str(preset), '-r', '__ns:=/sprayer1'],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(env['ROS_DOMAIN_ID']))
    try:
        probe = Node('probe', context=ctx, start_parameter_services=False)
        got: list[Any] = []
        probe.create_subscription(ControllerStatus, '/sprayer1/controller/status', got.append, 10)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(probe)
        try:
            assert spin(executor, lambda: bool(got) or proc.poll() is not None, 30.0)
            assert got, proc.communicate(timeout=10)
            assert got[-1].style == '5'
        finally:
            executor.shutdown()
            probe.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err
    assert "[sprayer1.controller]: style '5'" in err and 'triggered 2 A' in err
    assert f'from {preset} (entry \'/**/controller\')' in err


def test_executable_refuses_a_params_file_for_another_namespace(ros_subprocess_env: Callable[[int], dict],
                                                                tmp_path: Path) -> None:
    if not EXE.exists():
        pytest.skip('not built: run make build')
    path = tmp_path / 'other.yaml'
    path.write_text("/sprayer2/controller:\n  ros__parameters:\n    style: '5'\n")
    run = subprocess.run([str(EXE), '--ros-args', '--params-file', str(path), '-r', '__ns:=/sprayer1'],
                         env=ros_subprocess_env(4), capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and 'Traceback' not in run.stderr
    assert "refusing to start: params file" in run.stderr and 'no entry for node /sprayer1/controller' in run.stderr
