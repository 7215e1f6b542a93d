"""ControllerNode as a managed node: nothing published until active, one fail-safe command on
deactivate, autostart false waits unconfigured."""
from __future__ import annotations

import time
from typing import Any

import pytest

rclpy = pytest.importorskip('rclpy')
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.lifecycle import TransitionCallbackReturn as R  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from boom_roll_common.samples import DamperMode  # noqa: E402
from boom_roll_controller.errors import ParameterError  # noqa: E402
from boom_roll_controller.node import ControllerNode  # noqa: E402
from boom_roll_msgs.msg import DamperCommand  # noqa: E402
from support.refused_nodes import Refusal, refuse_in_a_process  # noqa: E402
from support.ros import subprocess_env  # noqa: E402


def state(node: Any) -> str:
    return node._state_machine.current_state[1]


def spin_for(executor: Any, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)


class Graph:
    def __init__(self, context: Any, node: ControllerNode) -> None:
        self.ctl = node
        self.io = Node('controller_lifecycle_io', context=context, start_parameter_services=False)
        self.commands: list[DamperCommand] = []
        self.io.create_subscription(DamperCommand, '/damper/command', self.commands.append, 100)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.ctl)
        self.executor.add_node(self.io)

    def close(self) -> None:
        self.executor.shutdown()
        self.io.destroy_node()
        self.ctl.destroy_node()


@pytest.fixture
def graph(ros_context: Any):
    made: list[Graph] = []

    def make(**kwargs: Any) -> Graph:
        made.append(Graph(ros_context, ControllerNode(context=ros_context, start_parameter_services=False,
                                                      **kwargs)))
        return made[-1]

    yield make
    for g in made:
        g.close()


def stamp_ns(msg: DamperCommand) -> int:
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def test_transitions_gate_the_commands(graph: Any, spin: Any) -> None:
    g = graph(autostart=False)
    assert state(g.ctl) == 'unconfigured'
    assert g.ctl.trigger_configure() == R.SUCCESS and state(g.ctl) == 'inactive'
    assert spin(g.executor, lambda: g.ctl.count_subscribers('/damper/command') >= 1, 10.0)
    spin_for(g.executor, 0.3)  # 50 Hz ticks would have published
    assert g.commands == []
    assert g.ctl.trigger_activate() == R.SUCCESS and g.ctl.active
    assert spin(g.executor, lambda: len(g.commands) >= 3, 10.0)

    t_stop = g.ctl.get_clock().now().nanoseconds
    assert g.ctl.trigger_deactivate() == R.SUCCESS and state(g.ctl) == 'inactive'
    spin_for(g.executor, 0.3)
    after = [c for c in g.commands if stamp_ns(c) >= t_stop]  # the tick stamps are the node clock's
    assert len(after) == 1, after
    assert after[0].mode == int(DamperMode.FAILSAFE) and list(after[0].currents) == [0.0] * 4
    assert g.commands[-1] is after[0]

    assert g.ctl.trigger_cleanup() == R.SUCCESS and state(g.ctl) == 'unconfigured'
    spin_for(g.executor, 0.2)
    assert g.commands[-1] is after[0]


@pytest.mark.parametrize('how', ['keyword', 'parameter'])
def test_autostart_false_stays_unconfigured(graph: Any, how: str) -> None:
    g = (graph(autostart=False) if how == 'keyword'
         else graph(parameter_overrides=[Parameter('autostart', value=False)]))
    spin_for(g.executor, 0.3)
    assert state(g.ctl) == 'unconfigured' and not g.ctl.active and g.commands == []


def test_autostart_default_is_active(graph: Any, spin: Any) -> None:
    g = graph()
    assert state(g.ctl) == 'active'
    assert spin(g.executor, lambda: g.commands, 10.0)


def test_bad_parameter_fails_configure_with_the_reason(ros_context: Any) -> None:
    node = ControllerNode(context=ros_context, start_parameter_services=False, autostart=False,
                          parameter_overrides=[Parameter('no_such_parameter', value=1.0)])
    try:
        node.report_transition_errors = False
        assert node.trigger_configure() == R.FAILURE and state(node) == 'unconfigured'
        assert isinstance(node.transition_error, ParameterError)
        assert 'no_such_parameter' in str(node.transition_error)
    finally:
        node.destroy_node()


def test_bad_parameter_refuses_construction_under_autostart() -> None:
    # In a process of its own (support.refused_nodes): a refused node's teardown has hung a worker.
    refused = refuse_in_a_process({'autostart': Refusal('controller', {'no_such_parameter': 1.0})},
                                  subprocess_env(5))
    with pytest.raises(ParameterError, match="unknown parameter 'no_such_parameter'"):
        refused.raise_for('autostart')
