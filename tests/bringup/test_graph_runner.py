"""The composed graphs' executor: rclpy's EventsExecutor unless a node has a guard condition."""
from __future__ import annotations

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
