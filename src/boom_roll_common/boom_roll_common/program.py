"""Spin loops that stop on SIGINT/SIGTERM and tear ROS down on the program's own thread.

rclpy's own signal handlers (``SignalHandlerOptions.ALL``, the default for the default
context) shut the context down on rclpy's signal thread while the main thread may still be in
``rcl_wait``, publishing, or destroying nodes. That teardown is not safe against concurrent
use (ros2/rclpy#1352), and a vehicle run in CI died of SIGSEGV on Ctrl-C. So our programs
init ROS with ``SignalHandlerOptions.NO`` inside ``stop_on_signals()``: a signal only sets a
flag, the spin loop ends within one spin timeout, and the program then destroys its nodes,
closes its bag and shuts the context down itself, in that order, on one thread. A second
signal while that teardown runs raises KeyboardInterrupt, for a user who means it.
"""
from __future__ import annotations

import contextlib
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from boom_roll_common.graph_guard import LockstepConflict

# What rclpy.init and remove_ros_args raise on a broken --params-file or --ros-args: rcl's
# RCLError / RCLInvalidROSArgsError / UnknownROSArgsError (RuntimeErrors), ValueError.
ROS_ARGS_ERRORS = (RuntimeError, ValueError)

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)

_requested: int | None = None  # the signal number that asked us to stop
_depth = 0  # nesting of stop_on_signals blocks


class Interrupted(Exception):
    """A stop signal arrived while the program waited for something (the graph, a drain)."""


def stop_requested() -> bool:
    return _requested is not None


def _on_signal(signum: int, _frame: Any) -> None:
    global _requested
    if _requested is not None:
        raise KeyboardInterrupt
    _requested = signum


@contextlib.contextmanager
def stop_on_signals() -> Iterator[None]:
    """SIGINT and SIGTERM request a stop (see the module note) for the duration of the block.

    Nested blocks share the outer one's flag (a bench of several runs stops them all). Off the
    main thread (a test calling a program's main) Python cannot take signals, and the block
    only manages the flag."""
    global _requested, _depth
    if _depth:
        _depth += 1
        try:
            yield
        finally:
            _depth -= 1
        return
    _requested = None
    previous = {}
    if threading.current_thread() is threading.main_thread():
        previous = {signum: signal.signal(signum, _on_signal) for signum in STOP_SIGNALS}
    _depth = 1
    try:
        yield
    finally:
        _depth = 0
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        _requested = None  # later loops in this process (tests) start unstopped


def spin_once(executor: Any, context: Any, timeout_sec: float = 0.1) -> bool:
    """Run one cycle; False once a stop was requested or `context` is shut down.

    A context shut down from elsewhere (another owner, rclpy's handlers where a caller kept
    them) can make a callback raise mid-publish ("publisher's context is invalid"): that is a
    clean stop, not a crash."""
    if stop_requested():
        return False
    try:
        executor.spin_once(timeout_sec=timeout_sec)
    except ExternalShutdownException:
        return False
    except RuntimeError:  # RCLError / InvalidHandle: a handle of the shut-down context
        if context.ok():
            raise
        return False
    return context.ok() and not stop_requested()


def spin_or_raise(executor: Any, context: Any, timeout_sec: float) -> None:
    """One cycle of a wait loop; raises Interrupted when the program should stop instead."""
    if not spin_once(executor, context, timeout_sec):
        raise Interrupted('stopped by a signal or a shutdown while waiting')


def run_node(prog: str, ros_argv: Sequence[str], make_node: Callable[[], Any],
             refusals: tuple[type[Exception], ...],
             done: Callable[[Any], bool] = lambda node: False,
             outcome: Callable[[Any], tuple[int, str]] | None = None) -> int:
    """The life of a one-node program (bridge, controller, sim): ROS up without rclpy's signal
    handlers, the node, spin until `done(node)` or a stop signal, then teardown in order.

    Returns 2 when ROS or the node refuses to start (a broken --params-file or --ros-args, or
    one of `refusals` from the node) or a lock-step driver finds another graph in its domain
    (LockstepConflict); otherwise what `outcome(node)` says once the spin ends, (exit code,
    what was lost: printed when not empty), else 0. Every reason goes to stderr as
    `prog: ...`, never as a traceback."""
    with stop_on_signals():
        try:
            rclpy.init(args=list(ros_argv), signal_handler_options=SignalHandlerOptions.NO)
        except ROS_ARGS_ERRORS as error:
            print(f'{prog}: cannot start ROS: {error}', file=sys.stderr)
            return 2
        node = None
        executor = SingleThreadedExecutor()
        try:
            node = make_node()
            executor.add_node(node)
            while not done(node) and spin_once(executor, node.context):
                pass
            code, lost = outcome(node) if outcome is not None else (0, '')
        except refusals as error:
            print(f'{prog}: refusing to start: {error}', file=sys.stderr)
            return 2
        except LockstepConflict as error:  # another graph in this domain: its numbers would mix
            print(f'{prog}: stopped: {error}', file=sys.stderr)
            return 2
        finally:
            executor.shutdown()
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
    if lost:
        print(f'{prog}: {lost}', file=sys.stderr)
    return code
