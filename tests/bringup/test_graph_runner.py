"""The composed graphs' executor: rclpy's EventsExecutor unless a node has a guard condition."""
from __future__ import annotations

import os
from typing import Any

import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from boom_roll_bringup.graph_runner import lockstep_executor


@pytest.mark.parametrize('guard,kind', [(False, 'EventsExecutor'), (True, 'SingleThreadedExecutor')])
def test_events_executor_unless_a_node_has_a_guard_condition(ros_context: Any, guard: bool,
                                                               kind: str) -> None:
    node = Node('runner_probe', context=ros_context, start_parameter_services=False)
    try:
        if guard:  # as the CAN bridge wakes its executor from python-can's receive thread
            node.create_guard_condition(lambda: None)
        executor = lockstep_executor(ros_context, [node])
        try:
            assert type(executor).__name__ == kind
            assert isinstance(executor, SingleThreadedExecutor) == guard
            assert node in executor.get_nodes()
        finally:
            executor.shutdown(timeout_sec=1.0)
    finally:
        node.destroy_node()


class _Node:
    def __init__(self, name: str, log: list[str], error: Exception | None = None) -> None:
        self.name, self.log, self.error = name, log, error

    def destroy_node(self) -> None:
        self.log.append(f'destroy {self.name}')
        if self.error is not None:
            raise self.error


def test_teardown_in_reverse_order_keeping_the_bags_error() -> None:
    from boom_roll_bringup.graph_runner import running_graph
    from boom_roll_recorder.errors import RecordingError

    log: list[str] = []
    with running_graph(domain_id=int(os.environ['ROS_DOMAIN_ID'])) as graph:
        context = graph.context
        graph.before_stop.append(lambda: log.append('before'))
        graph.after_stop.append(lambda: log.append(f'after, context ok {context.ok()}'))
        graph.add(_Node('controller', log))
        graph.add(_Node('recorder', log, RecordingError('bag b: disk full')))
        graph.add(_Node('sim', log))
    assert log == ['before', 'destroy sim', 'destroy recorder', 'destroy controller',
                   'after, context ok True']
    assert graph.recording_error == 'bag b: disk full'
    assert not context.ok()


def test_an_error_in_the_graph_still_tears_it_down() -> None:
    from boom_roll_bringup.graph_runner import running_graph

    log: list[str] = []
    with pytest.raises(ValueError, match='^boom$'):
        with running_graph(domain_id=int(os.environ['ROS_DOMAIN_ID'])) as graph:
            graph.add(_Node('controller', log))
            raise ValueError('boom')
    assert log == ['destroy controller'] and not graph.context.ok()


def test_events_executor_under_a_stderr_without_a_file_descriptor(ros_context: Any,
                                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    import io

    monkeypatch.setattr('sys.stderr', io.StringIO())  # as pytest's capture, or a caller's buffer
    node = Node('runner_probe', context=ros_context, start_parameter_services=False)
    try:
        executor = lockstep_executor(ros_context, [node])
        try:
            assert type(executor).__name__ == 'EventsExecutor'
            executor.spin_once(timeout_sec=0.01)
        finally:
            executor.shutdown(timeout_sec=1.0)
    finally:
        node.destroy_node()
