"""Lifecycle requests never kill a node: random transition ids (and labels) sent through the
ChangeState service to the controller and the bridge in each of their states are answered,
success only for a transition the state has; every other request leaves the node in its
state, alive and answering GetState, its damper command as it was. Derandomized."""
from __future__ import annotations

import itertools
import random
from typing import Any

import pytest

rclpy = pytest.importorskip('rclpy')
from lifecycle_msgs.msg import State, Transition  # noqa: E402
from lifecycle_msgs.srv import ChangeState, GetState  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.lifecycle import TransitionCallbackReturn as R  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from boom_roll_common.managed_node import REQUESTABLE  # noqa: E402
from boom_roll_msgs.msg import DamperCommand  # noqa: E402
from support.refused_nodes import Refusal, refuse_in_a_process  # noqa: E402
from support.ros import subprocess_env  # noqa: E402

REQUESTS_PER_STATE = 12
_channels = itertools.count()
# How to reach each primary state from unconfigured (labels of the transitions to run).
PATHS = {'unconfigured': [], 'inactive': ['configure'], 'active': ['configure', 'activate'],
         'finalized': ['shutdown']}


def make_controller(context: Any, channel: str) -> Any:
    from boom_roll_controller.node import ControllerNode

    return ControllerNode(context=context, autostart=False)


def make_bridge(context: Any, channel: str) -> Any:
    from tests.bridge.conftest import BRIDGE_YAML

    from boom_roll_bridge.node import BridgeNode

    values = {'config_file': str(BRIDGE_YAML), 'interface': 'virtual', 'channel': channel,
              'j1939.address_claim': False}
    return BridgeNode(context=context, autostart=False,
                      parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])


class Manager:
    """A lifecycle manager on the same executor: ChangeState and GetState clients."""

    def __init__(self, context: Any, node: Any) -> None:
        self.node = node
        self.io = Node('fuzz_lifecycle_manager', context=context, start_parameter_services=False)
        name = node.get_fully_qualified_name()
        self.change = self.io.create_client(ChangeState, f'{name}/change_state')
        self.get = self.io.create_client(GetState, f'{name}/get_state')
        self.commands: list[DamperCommand] = []
        self.io.create_subscription(DamperCommand, 'damper/command', self.commands.append, 100)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(node)
        self.executor.add_node(self.io)

    def call(self, client: Any, request: Any) -> Any:
        assert client.wait_for_service(timeout_sec=10.0)
        future = client.call_async(request)
        self.executor.spin_until_future_complete(future, timeout_sec=10.0)
        assert future.done(), 'no answer: the node is gone'
        return future.result()

    def set(self, transition_id: int = 0, label: str = '') -> bool:
        request = ChangeState.Request(transition=Transition(id=transition_id, label=label))
        return bool(self.call(self.change, request).success)

    def state(self) -> str:
        return str(self.call(self.get, GetState.Request()).current_state.label)

    def close(self) -> None:
        self.executor.shutdown()
        self.io.destroy_node()
        self.node.destroy_node()


@pytest.fixture
def manager(ros_context: Any, channel: str):
    made: list[Manager] = []

    def make(factory: Any) -> Manager:
        made.append(Manager(ros_context, factory(ros_context, channel)))
        return made[-1]

    yield make
    for m in made:
        m.close()


@pytest.fixture
def channel() -> str:
    return f'fuzz-lifecycle-{next(_channels)}'


@pytest.mark.parametrize('factory', [make_controller, make_bridge], ids=['controller', 'bridge'])
@pytest.mark.parametrize('start', list(PATHS))
def test_random_transition_ids_on_each_state(manager: Any, factory: Any, start: str) -> None:
    m = manager(factory)
    for label in PATHS[start]:
        assert m.set(label=label), label
    assert m.state() == start
    rng = random.Random(f'{factory.__name__}-{start}')
    ids = [1, 3, 99, 255, 0, 8, 10, 97] + [rng.randrange(256) for _ in range(REQUESTS_PER_STATE)]
    for transition_id in ids:
        before = m.state()
        available = m.node.available_transitions()
        valid = transition_id in available and transition_id in REQUESTABLE
        assert m.set(transition_id) is valid, (before, transition_id)
        after = m.state()
        if not valid:
            assert after == before, (before, transition_id)
        else:
            assert after != before, (before, transition_id)
    assert m.node.refused_requests >= 4


@pytest.mark.parametrize('factory', [make_controller, make_bridge], ids=['controller', 'bridge'])
def test_the_issue_requests_answer_false_and_change_nothing(manager: Any, factory: Any) -> None:
    m = manager(factory)
    assert m.set(Transition.TRANSITION_ACTIVATE) is False  # activate before configure
    assert m.set(label='activate') is False
    assert m.state() == 'unconfigured' and not m.node.active
    assert m.set(label='configure') and m.set(label='activate')
    for bad in (Transition.TRANSITION_CONFIGURE, 99, Transition.TRANSITION_CLEANUP):
        assert m.set(bad) is False, bad  # configure on an active node, id 99, cleanup while active
        assert m.state() == 'active' and m.node.active
    assert m.set(label='no such transition') is False
    # the trigger methods a composer calls answer the same way, without RCLError
    assert m.node.trigger_configure() == R.FAILURE and m.node.state_label == 'active'


def test_commands_keep_flowing_through_refused_requests(manager: Any, spin: Any) -> None:
    m = manager(make_controller)
    assert m.set(label='configure') and m.set(label='activate')
    assert spin(m.executor, lambda: len(m.commands) >= 2, 10.0)
    for bad in (Transition.TRANSITION_CONFIGURE, 99, Transition.TRANSITION_ACTIVATE):
        assert m.set(bad) is False
    seen = len(m.commands)
    assert spin(m.executor, lambda: len(m.commands) >= seen + 3, 10.0)  # still ticking
    assert m.state() == 'active'


def test_a_node_without_the_lifecycle_services_still_refuses_by_trigger() -> None:
    # In a process of its own (support.refused_nodes): a node refused and destroyed at once,
    # its context's last, has hung a worker in its participant's teardown.
    refused = refuse_in_a_process({'no services': Refusal(
        'controller', kwargs={'autostart': False, 'enable_communication_interface': False},
        transitions=('activate', 'shutdown', 'configure'), probes=('_state_machine.current_state',))},
        subprocess_env(5)).transitions('no services')
    assert refused.steps == [('activate', 'FAILURE', 'unconfigured'), ('shutdown', 'SUCCESS', 'finalized'),
                             ('configure', 'FAILURE', 'finalized')]
    assert refused.probes == {'_state_machine.current_state': repr((State.PRIMARY_STATE_FINALIZED, 'finalized'))}
