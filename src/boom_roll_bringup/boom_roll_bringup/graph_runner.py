"""The executor a composed graph (bench, vehicle) spins its nodes on.

A lock-step run (bench, a replay at rate 0) is a chain of DDS round trips, one per control
period: samples out, /clock, the controller's tick, its status back. rclpy's
SingleThreadedExecutor rebuilds its wait set from every node's entities in Python on each
wake-up and runs one callback per spin_once; at ~20 callbacks a period that bookkeeping took
two thirds of the bench's wall time. rclpy's EventsExecutor (C++, in Jazzy since rclpy
7.1.4) queues each entity's events and runs the callbacks without that rebuild. It takes
no guard conditions (RuntimeError "Guard conditions not supported"), and the CAN bridge wakes
its executor with one from python-can's receive thread: a graph with a guard condition keeps
the SingleThreadedExecutor.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node


def lockstep_executor(context: Context, nodes: Sequence[Node]) -> Any:
    """An executor on `context` with `nodes` added: rclpy's EventsExecutor, or the
    SingleThreadedExecutor where this rclpy has none or a node has a guard condition (both:
    spin_once(timeout_sec), shutdown(timeout_sec))."""
    executor = _new_executor(context, any(any(True for _ in node.guards) for node in nodes))
    for node in nodes:
        executor.add_node(node)
    return executor


def _new_executor(context: Context, guards: bool) -> Any:
    if guards:
        return SingleThreadedExecutor(context=context)
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:  # an rclpy older than 7.1.4
        return SingleThreadedExecutor(context=context)
    return EventsExecutor(context=context)
