"""`vehicle --managed`: the bridge and the controller wait unconfigured with their lifecycle
services up; an external manager configures and activates them and the commands flow."""
from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest

from support.programs import exe

pytestmark = pytest.mark.slow


def _call(executor: Any, client: Any, request: Any, timeout_s: float = 10.0) -> Any:
    future = client.call_async(request)
    executor.spin_until_future_complete(future, timeout_sec=timeout_s)
    assert future.done(), f'{client.srv_name}: no answer within {timeout_s} s'
    return future.result()


def test_an_external_manager_configures_and_activates_the_nodes_and_commands_flow(
        ros_context, tmp_path: Path) -> None:
    from can_msgs.msg import Frame
    from lifecycle_msgs.msg import State, Transition
    from lifecycle_msgs.srv import ChangeState, GetState
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from boom_roll_msgs.msg import DamperCommand

    log = tmp_path / 'vehicle.log'
    env = dict(os.environ)  # this worker's domain: the test's client is in it
    env.pop('_ROS_WHEELS_BOOTSTRAP_COMPLETE', None)
    with log.open('w') as out:
        proc = subprocess.Popen([exe('boom_roll_bringup', 'vehicle'), '--managed', '--interface', 'virtual',
                                 '--channel', f'managed_{os.getpid()}', '--ros-args', '-r', '__ns:=/unit7'],
                                stdout=out, stderr=subprocess.STDOUT, env=env)
    manager = Node('manager', context=ros_context, start_parameter_services=False)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(manager)
    commands: list[Any] = []
    frames: list[Any] = []
    manager.create_subscription(DamperCommand, '/unit7/damper/command', commands.append, 100)
    manager.create_subscription(Frame, '/unit7/can/tx', frames.append, 100)
    try:
        clients = {name: (manager.create_client(GetState, f'/unit7/{name}/get_state'),
                          manager.create_client(ChangeState, f'/unit7/{name}/change_state'))
                   for name in ('bridge', 'controller')}
        for get, change in clients.values():
            assert get.wait_for_service(timeout_sec=30.0) and change.wait_for_service(timeout_sec=10.0), \
                log.read_text()[-2000:]
        for get, _ in clients.values():
            assert _call(executor, get, GetState.Request()).current_state.id == State.PRIMARY_STATE_UNCONFIGURED
        deadline = time.monotonic() + 1.0  # unconfigured: no command, no frame
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert commands == [] and frames == []
        for transition in (Transition.TRANSITION_CONFIGURE, Transition.TRANSITION_ACTIVATE):
            for name in ('bridge', 'controller'):
                answer = _call(executor, clients[name][1], ChangeState.Request(
                    transition=Transition(id=transition)))
                assert answer.success, f'{name} {transition}: {log.read_text()[-2000:]}'
        deadline = time.monotonic() + 20.0
        while (len(commands) < 10 or len(frames) < 5) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert len(commands) >= 10 and len(frames) >= 5, log.read_text()[-2000:]
        for get, _ in clients.values():
            assert _call(executor, get, GetState.Request()).current_state.id == State.PRIMARY_STATE_ACTIVE
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            code = proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            raise
        executor.shutdown()
        manager.destroy_node()
    assert code == 0, log.read_text()[-2000:]
    text = log.read_text()
    assert 'vehicle: managed: /unit7/bridge, /unit7/controller unconfigured, waiting for a lifecycle manager' in text


def test_managed_with_a_replay_is_refused(ros_subprocess_env) -> None:
    done = subprocess.run([exe('boom_roll_bringup', 'vehicle'), '--managed', '--replay', 'x.blf'],
                          capture_output=True, text=True, timeout=60, env=ros_subprocess_env(9))
    assert done.returncode == 2
    assert done.stderr.strip() == ('vehicle: refusing to start: --managed with --replay: a replay runs '
                                   'its own lifecycle; --managed is for a live bus')
