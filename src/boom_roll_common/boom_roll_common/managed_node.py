"""ManagedNode: the lifecycle (managed) node base of the bridge and the controller.

What both nodes share, in one place: the ``autostart`` parameter, the configure that keeps
why it failed (for a composer) instead of dying, the fail-safe on deactivate, shutdown and
error processing, and lifecycle requests that can never kill the node.

rclpy's ChangeState service and its ``trigger_*`` methods raise ``RCLError: Transition is not
registered`` for a transition the current state does not have (configure on an active node,
id 99, activate before configure); raised in the service callback, that ends the executor's
spin and with it the node, or a whole bench. Here every request is checked against the
state's transitions first: one that is not among them answers ``success: false`` (the
trigger methods return FAILURE), is logged with the transitions the state has, and leaves the
node in its state, the damper as it was.

A subclass implements four hooks: ``_configure`` (raise one of ``refusals`` to refuse),
``_activate``, ``_stop`` (the fail-safe: passive dampers, no more publishing) and
``_release`` (close what configure opened); it calls ``_autostart()`` at the end of its own
``__init__``.
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Any, ClassVar

from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn

from boom_roll_common.guard import noted
from boom_roll_common.node_params import overrides

AUTOSTART = 'autostart'
AUTOSTART_HELP = (
    f'  {AUTOSTART} (bool, default True, read-only): configure and activate at start; false: '
    'start unconfigured and wait for a lifecycle manager (services <node>/change_state, '
    '<node>/get_state; a transition the state does not have is answered success false and '
    'changes nothing)')
# The transitions a manager may request, by id, and the rclpy trigger that runs each.
REQUESTABLE = {
    Transition.TRANSITION_CONFIGURE: 'configure',
    Transition.TRANSITION_CLEANUP: 'cleanup',
    Transition.TRANSITION_ACTIVATE: 'activate',
    Transition.TRANSITION_DEACTIVATE: 'deactivate',
    Transition.TRANSITION_UNCONFIGURED_SHUTDOWN: 'shutdown',
    Transition.TRANSITION_INACTIVE_SHUTDOWN: 'shutdown',
    Transition.TRANSITION_ACTIVE_SHUTDOWN: 'shutdown',
}
_SUCCESS, _FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE


class ManagedNode(LifecycleNode):
    """A lifecycle node whose requests never raise (see the module note). ``autostart``
    (keyword; else the parameter, default true): the subclass's ``_autostart()`` configures
    and activates, raising the configure error; otherwise the node waits unconfigured."""

    refusals: ClassVar[tuple[type[Exception], ...]] = ()  # configure errors that are a refusal
    config_error: ClassVar[type[Exception]] = ValueError  # raised for a bad autostart value

    def __init__(self, node_name: str, *, autostart: bool | None = None, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self.transition_error: Exception | None = None  # why the last transition failed
        self.refused_requests = 0  # lifecycle requests for a transition the state lacks
        self._active = False
        given = overrides(self).get(AUTOSTART, True)
        if not isinstance(given, bool):
            self.destroy_node()  # the caller gets no node: its entities must leave the graph
            raise self.config_error(f'parameter {AUTOSTART!r} = {given!r} invalid: allowed true or false')
        self.declare_parameter(AUTOSTART, given, ParameterDescriptor(
            description='configure and activate at start; false: wait for a lifecycle manager',
            read_only=True))
        self.managed = not (autostart if autostart is not None else given)
        self.report_transition_errors = self.managed  # a composer reporting them sets False
        service = getattr(self, '_service_change_state', None)  # absent without the interface
        if service is not None:
            service.callback = self._on_change_state

    def _autostart(self) -> None:
        """Configure and activate unless managed; raise why either failed, the node destroyed
        first (the caller gets no node to destroy, and its entities must leave the graph)."""
        if self.managed:
            return
        for name, trigger in (('configure', self.trigger_configure), ('activate', self.trigger_activate)):
            if trigger() != _SUCCESS:
                error = self.transition_error or self.config_error(f'{self.get_name()}: {name} failed')
                self.destroy_node()
                raise error

    @property
    def active(self) -> bool:
        return self._active

    @property
    def state_label(self) -> str:
        """The lifecycle state: unconfigured, inactive, active or finalized."""
        return str(self._state_machine.current_state[1])

    # --- hooks -----------------------------------------------------------------------------
    def _configure(self) -> None:
        """Read the parameters, build what the node needs; raise one of ``refusals`` to refuse."""

    def _activate(self) -> None:
        """Start the traffic (``active`` is already true)."""

    def _stop(self) -> None:
        """The fail-safe: passive dampers, then nothing more sent or published."""
        self._active = False

    def _release(self) -> None:
        """Close what configure opened (each at most once)."""

    # --- transitions -----------------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.transition_error = None
        try:
            # A bug is kept for on_error and the composer, then rclpy's error processing
            # (on_error) takes over; a refusal is kept too, and handled here.
            with noted(self._keep_transition_error):
                self._configure()
        except self.refusals as error:  # kept for the composer; the node stays unconfigured
            self.transition_error = error
            if self.report_transition_errors:  # autostart or a composer raise it: one line
                self.get_logger().error(f'configure failed: {error}')
            self._release()
            return _FAILURE
        return _SUCCESS

    def _keep_transition_error(self, error: Exception) -> None:
        self.transition_error = error

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._active = True
        self._activate()
        return _SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._stop()
        return _SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._active = False
        self._release()
        return _SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._stop()
        self._release()
        return _SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        """A transition callback raised (a bug, rclpy kept the exception): fail safe, close
        everything, and go back to unconfigured so a manager can configure again."""
        why = f': {self.transition_error!r}' if self.transition_error is not None else ''
        self.get_logger().error(f'a lifecycle transition from {state.label} raised{why}; the '
                                'node is fail-safe and unconfigured')
        self._stop()
        self._release()
        return _SUCCESS

    # --- requests that never raise ------------------------------------------------------------
    def available_transitions(self) -> dict[int, str]:
        """Id -> label of the transitions the current state has."""
        return {int(t[0]): str(t[1]) for t in self._state_machine.available_transitions}

    def request_transition(self, transition_id: int, label: str = '') -> TransitionCallbackReturn:
        """Run a transition by id (or by ``label``, which wins, as in ChangeState) if the
        current state has it; otherwise FAILURE, logged, and nothing changes."""
        available = self.available_transitions()
        if label:
            matches = [i for i, name in available.items() if name == label]
            transition_id = matches[0] if matches else -1
        if transition_id not in available or transition_id not in REQUESTABLE:
            self.refused_requests += 1
            asked = repr(label) if label else f'id {transition_id}'
            have = ', '.join(f'{name} ({i})' for i, name in sorted(available.items())) or 'none'
            self.get_logger().warning(
                f'lifecycle request {asked} refused: state {self.state_label} has no such '
                f'transition (it has: {have}); the node stays {self.state_label}')
            return _FAILURE
        trigger: Callable[[], TransitionCallbackReturn] = getattr(
            super(), f'trigger_{REQUESTABLE[transition_id]}')
        return trigger()

    def _on_change_state(self, request: ChangeState.Request,
                         response: ChangeState.Response) -> ChangeState.Response:
        result = self.request_transition(int(request.transition.id), str(request.transition.label))
        response.success = result == _SUCCESS
        return response

    def trigger_configure(self) -> TransitionCallbackReturn:
        return self.request_transition(Transition.TRANSITION_CONFIGURE)

    def trigger_cleanup(self) -> TransitionCallbackReturn:
        return self.request_transition(Transition.TRANSITION_CLEANUP)

    def trigger_activate(self) -> TransitionCallbackReturn:
        return self.request_transition(Transition.TRANSITION_ACTIVATE)

    def trigger_deactivate(self) -> TransitionCallbackReturn:
        return self.request_transition(Transition.TRANSITION_DEACTIVATE)

    def trigger_shutdown(self) -> TransitionCallbackReturn:
        available = self.available_transitions()
        shutdown = [i for i in available if REQUESTABLE.get(i) == 'shutdown']
        return self.request_transition(shutdown[0] if shutdown else Transition.TRANSITION_ACTIVE_SHUTDOWN)
