"""Nodes that must refuse their parameters, constructed in a process of their own.

A test module lists its refusals as a table of `Refusal`s; `refuse_in_a_process` starts this
file once as a script for the whole table, which constructs each node on one rclpy context and
prints, per case, the exception the constructor raised (pickled) or that it constructed. The
test then raises the reported exception inside its `pytest.raises(..., match=...)`, the same
assertion as constructing the node there.

Why a process: in a long-lived pytest worker, rmw_fastrtps' participant teardown after a
refused node (the context's last node) has hung with the GIL held, where pytest-timeout cannot
fire (README, Tests). Here an observer node keeps each context's participant alive until every
case has reported, and a hang in the final teardown costs this process its alarm, not the worker.
"""
from __future__ import annotations

import base64
import gc
import importlib
import json
import os
import pickle
import signal
import subprocess
import sys
import warnings
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

# The runner's answer per case, one line each, then the end marker.
_REFUSED, _CONSTRUCTED, _DONE = 'refused ', 'constructed ', 'done'
# Once every case has reported: the seconds the context teardown gets before SIGALRM's default
# action ends the process (it ends one holding the GIL too).
_TEARDOWN_S = 20


@dataclass(frozen=True)
class Refusal:
    """One node construction that must raise. `node`: a key of NODES, a ROS node given the
    parameters `params` and node `cli_args`, or the recorder (`params`: RecorderConfig's fields);
    `context_args`: the process's own `--ros-args` (a namespace remap, say)."""

    node: str
    params: Mapping[str, Any] = field(default_factory=dict)
    cli_args: tuple[str, ...] = ()
    context_args: tuple[str, ...] = ()


class Refusals:
    """What the runner reported for each case of a table."""

    def __init__(self, reported: Mapping[str, BaseException | None], stderr: str) -> None:
        self._reported = reported
        self._stderr = stderr

    def raise_for(self, case: str) -> None:
        """Raise the exception case `case`'s constructor raised; return if it constructed."""
        if case not in self._reported:
            raise AssertionError(f'the refusal runner reported nothing for {case!r}:\n{self._stderr[-3000:]}')
        error = self._reported[case]
        if error is not None:
            raise error


def refuse_in_a_process(cases: Mapping[str, Refusal], env: Mapping[str, str],
                        timeout_s: float = 120.0) -> Refusals:
    """Run every case of `cases` in one process started with `env` (its own ROS domain)."""
    table = [{'case': name, **asdict(refusal)} for name, refusal in cases.items()]
    done = subprocess.run([sys.executable, __file__], input=json.dumps(table), env=dict(env),
                          capture_output=True, text=True, timeout=timeout_s)
    reported: dict[str, BaseException | None] = {}
    finished = False
    for line in done.stdout.splitlines():
        if line.startswith(_REFUSED):
            answer = json.loads(line[len(_REFUSED):])
            reported[answer['case']] = pickle.loads(base64.b64decode(answer['error']))
        elif line.startswith(_CONSTRUCTED):
            reported[line[len(_CONSTRUCTED):]] = None
        finished = finished or line == _DONE
    if not finished:
        raise AssertionError(f'refusal runner exit {done.returncode} before its end:\n{done.stderr[-3000:]}')
    if done.returncode == -signal.SIGALRM:
        # Every case reported; what hung is the DDS teardown after them, not what is tested.
        warnings.warn(f'refusal runner: context teardown outlasted {_TEARDOWN_S} s (README, Tests)',
                      stacklevel=2)
    elif done.returncode != 0:
        raise AssertionError(f'refusal runner exit {done.returncode}:\n{done.stderr[-3000:]}')
    return Refusals(reported, done.stderr)


def _overrides(params: Mapping[str, Any]) -> list[Any]:
    from rclpy.parameter import Parameter

    return [Parameter(name, value=value) for name, value in params.items()]


def _ros_node(module: str, name: str) -> Callable[[Refusal, Any], Any]:
    """A factory of `module`.`name` nodes, the case's parameters as overrides."""
    def make(case: Refusal, context: Any) -> Any:
        node_class = getattr(importlib.import_module(module), name)
        return node_class(context=context, start_parameter_services=False,
                          parameter_overrides=_overrides(case.params), cli_args=list(case.cli_args) or None)
    return make


def _recorder(case: Refusal, context: Any) -> Any:
    from boom_roll_recorder.node import RecorderConfig, RecorderNode

    return RecorderNode(RecorderConfig(**case.params), context=context)


NODES: dict[str, Callable[[Refusal, Any], Any]] = {
    'bridge': _ros_node('boom_roll_bridge.node', 'BridgeNode'),
    'imu_adapter': _ros_node('boom_roll_bridge.imu_adapter', 'ImuAdapterNode'),
    'controller': _ros_node('boom_roll_controller.node', 'ControllerNode'),
    'tf_broadcaster': _ros_node('boom_roll_bringup.tf_broadcaster', 'FrameBroadcaster'),
    'recorder': _recorder,
}


def _construct(case: Refusal, context: Any) -> Any:
    if case.node not in NODES:
        raise ValueError(f'unknown node {case.node!r}: allowed {", ".join(NODES)}')
    return NODES[case.node](case, context)


def _context(args: tuple[str, ...], contexts: dict[tuple[str, ...], tuple[Any, Any]]) -> Any:
    """The context of one set of process arguments, with its observer node (made once)."""
    if args not in contexts:
        import rclpy
        from rclpy.context import Context
        from rclpy.node import Node

        context = Context()
        rclpy.init(args=['refused_nodes', '--ros-args', *args] if args else None, context=context,
                   domain_id=int(os.environ['ROS_DOMAIN_ID']))
        observer = Node(f'refusal_observer_{os.getpid()}', context=context, start_parameter_services=False)
        contexts[args] = (context, observer)
    return contexts[args][0]


def _pickled(error: Exception) -> str:
    try:
        blob = pickle.dumps(error)
    except (pickle.PicklingError, TypeError, AttributeError):
        blob = pickle.dumps(RuntimeError(f'{type(error).__qualname__}: {error}'))
    return base64.b64encode(blob).decode()


def _run(table: list[dict[str, Any]]) -> None:
    contexts: dict[tuple[str, ...], tuple[Any, Any]] = {}
    for row in table:
        name = row.pop('case')
        case = Refusal(**{**row, 'cli_args': tuple(row['cli_args']),
                          'context_args': tuple(row['context_args'])})
        try:
            node = _construct(case, _context(case.context_args, contexts))
        except Exception as error:  # what the test asserts on, whatever it is
            print(_REFUSED + json.dumps({'case': name, 'error': _pickled(error)}), flush=True)
        else:
            node.destroy_node()
            print(_CONSTRUCTED + name, flush=True)
        gc.collect()  # the refused node goes while the observer holds the participant
    print(_DONE, flush=True)
    signal.alarm(_TEARDOWN_S)
    import rclpy

    for context, observer in contexts.values():
        observer.destroy_node()
        rclpy.try_shutdown(context=context)


if __name__ == '__main__':
    _run(json.loads(sys.stdin.read()))
