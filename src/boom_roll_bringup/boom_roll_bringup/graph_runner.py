"""The life of a composed graph (bench, vehicle): a private context, its nodes on one
executor, and the teardown in reverse order on the program's own thread.

`running_graph()` inits ROS without rclpy's signal handlers (boom_roll_common.program), yields
a `Graph` to add nodes to, and on the way out, whatever happened: the `before_stop` hooks (a
managed node's fail-safe command while the executor still stands), the executor, every node
destroyed last-added first (the recorder closes its bag there; a RecordingError of that close
is kept, not raised, in `recording_error`), the `after_stop` hooks (CAN buses), the context.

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

import contextlib
import io
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from boom_roll_recorder.errors import RecordingError


class Graph:
    """The nodes of one composed graph and their executor (`start()` makes it)."""

    def __init__(self, context: Context) -> None:
        self.context = context
        self.nodes: list[Node] = []
        self.executor: Any = None
        self.before_stop: list[Callable[[], None]] = []
        self.after_stop: list[Callable[[], None]] = []
        self.recording_error: str | None = None  # a bag's last write or close failed

    def add(self, node: Any) -> Any:
        """`node`, kept for the executor and the teardown; returns it."""
        self.nodes.append(node)
        return node

    def start(self, nodes_may_add_guards: bool = False) -> Any:
        """The executor with every node added so far (lockstep_executor). `nodes_may_add_guards`:
        a node may create a guard condition after this (one configured later by an external
        lifecycle manager), which only the SingleThreadedExecutor serves."""
        self.executor = lockstep_executor(self.context, self.nodes, nodes_may_add_guards)
        return self.executor

    def recorder_error(self, recorder: Any) -> str | None:
        """Why `recorder` (None: no recorder) lost messages: its close, or its writer's error."""
        if recorder is None:
            return None
        if self.recording_error is None and recorder.error is not None:
            return str(recorder.error)
        return self.recording_error

    def stop(self) -> None:
        for hook in self.before_stop:
            hook()
        if self.executor is not None:
            self.executor.shutdown(timeout_sec=1.0)
        for node in reversed(self.nodes):
            try:
                node.destroy_node()  # the recorder closes its bag here
            except RecordingError as error:  # the bag's last write or close failed
                self.recording_error = str(error)
        for hook in self.after_stop:
            hook()


@contextlib.contextmanager
def running_graph(ros_args: Sequence[str] = (), domain_id: int | None = None) -> Iterator[Graph]:
    """A Graph on a new context (`ros_args`: the program's --ros-args; `domain_id`: None the
    environment's), torn down on the way out (see the module note)."""
    context = Context()
    rclpy.init(args=list(ros_args) or None, context=context, domain_id=domain_id,
               signal_handler_options=SignalHandlerOptions.NO)
    graph = Graph(context)
    try:
        yield graph
    finally:
        try:
            graph.stop()
        finally:
            rclpy.try_shutdown(context=context)


def lockstep_executor(context: Context, nodes: Sequence[Node], guards: bool = False) -> Any:
    """An executor on `context` with `nodes` added: rclpy's EventsExecutor, or the
    SingleThreadedExecutor where this rclpy has none, a node has a guard condition or `guards`
    says one may come (both: spin_once(timeout_sec), shutdown(timeout_sec))."""
    executor = _new_executor(context, guards or any(any(True for _ in node.guards) for node in nodes))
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
    try:
        return EventsExecutor(context=context)
    except io.UnsupportedOperation:
        # Its wrapper first enables faulthandler on sys.stderr, which needs a file descriptor:
        # under a caller that captured stderr (pytest, a StringIO) make it as the wrapper does.
        executor = _rclpy.EventsExecutor(context)
        context.on_shutdown(executor.wake)
        return executor
