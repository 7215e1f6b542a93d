"""ControllerNode: the ROS edge of the controller core.

Sensor topics in (header stamps are the sample times), one Controller.step per control tick
on the node clock (sim time with use_sim_time), /damper/command and /controller/status out
each tick, plus at once when a sample changes the command (a peek that leaves the periodic
tick sequence untouched), /diagnostics at 1 Hz or on a change.
"""
from __future__ import annotations

import sys
from typing import Any, Optional, Sequence

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy

from boom_roll_msgs.msg import BoomHeights, BoomState, ChassisState, ControllerStatus, DamperCommand

from boom_roll_common import conversions as conv
from boom_roll_controller.ros_conversions import status_msg
from .core import Controller, ControlOutput
from .errors import ParameterError
from .params import PARAMETERS, ROS_OWN_PARAMETERS, ParamSpec, check_value, params_from_mapping
from boom_roll_common.samples import DamperMode
from boom_roll_common.program import run_node

NODE_NAME = 'controller'
USAGE = """usage: controller [--help] [--ros-args --params-file FILE -p NAME:=VALUE ...]

Boom roll MR damper controller. Subscribes /chassis/state, /boom/state, /boom/heights;
publishes /damper/command and /controller/status at control_rate, /diagnostics at 1 Hz.
Presets: share/boom_roll_controller/config/controller_*.yaml. Parameters:
"""
_ROS_TYPES = {bool: ParameterType.PARAMETER_BOOL, float: ParameterType.PARAMETER_DOUBLE,
              str: ParameterType.PARAMETER_STRING}
_DIAG_PERIOD_S = 1.0


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """The ParameterDescriptor of one parameter spec (description with unit, range, read-only)."""
    unit = f' [{spec.unit}]' if spec.unit else ''
    d = ParameterDescriptor(name=spec.name, type=_ROS_TYPES[spec.type],
                            description=spec.description + unit, read_only=spec.read_only)
    if spec.type is float:
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.min), to_value=float(spec.max), step=0.0)]
    if spec.choices:
        d.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    return d


def usage() -> str:
    lines = [f'  {s.name} ({s.type.__name__}, default {s.default!r}, {s.allowed()}'
             f'{", read-only" if s.read_only else ""}): {s.description}' for s in PARAMETERS]
    return USAGE + '\n'.join(lines) + '\n'


class ControllerNode(Node):
    """The `controller` node. Raises ParameterError (naming parameter and range) on bad parameters."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        overrides = {p.name: p.value for p in getattr(self, '_parameter_overrides', {}).values()}
        known = {s.name for s in PARAMETERS} | set(ROS_OWN_PARAMETERS)
        unknown = sorted(n for n in overrides if n not in known and not n.startswith('qos_overrides.'))
        if unknown:  # rclpy would ignore them silently; a typo in a preset must not pass
            raise ParameterError(f'unknown parameter {unknown[0]!r}; known: {", ".join(s.name for s in PARAMETERS)}')
        values = {}
        for spec in PARAMETERS:
            if spec.name in overrides:
                value = overrides[spec.name]
                check_value(spec.name, value)  # our message names the range; rclpy's does not
                if spec.type is float and isinstance(value, int) and not isinstance(value, bool):
                    raise ParameterError(f'parameter {spec.name!r} = {value!r} is an integer; ROS needs '
                                         f'a double: write {float(value)!r} ({spec.allowed()})')
            try:
                values[spec.name] = self.declare_parameter(spec.name, spec.default, descriptor(spec)).value
            except Exception as e:  # rclpy's own range/type checks, should ours have missed a case
                raise ParameterError(f'parameter {spec.name!r}: {e} (allowed {spec.allowed()})') from None
        self._params = params_from_mapping(values, 'parameters')
        self._ctl = Controller(self._params)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self._pending = self._params

        qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        self._pub_cmd = self.create_publisher(DamperCommand, '/damper/command', 10)
        self._pub_status = self.create_publisher(ControllerStatus, '/controller/status', 10)
        self._pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._inputs = []
        for msg_type, topic, convert, feed in (
                (ChassisState, '/chassis/state', conv.chassis_from_msg, self._ctl.on_chassis),
                (BoomState, '/boom/state', conv.boom_from_msg, self._ctl.on_boom),
                (BoomHeights, '/boom/heights', conv.heights_from_msg, self._ctl.on_heights)):
            sub = self.create_subscription(
                msg_type, topic, lambda m, c=convert, f=feed: self._on_msg(m, c, f), qos)
            self._inputs.append((sub, convert, feed))
        self._last_key: Optional[tuple] = None
        self._last_diag_ns = -1
        self._errors = 0
        # On sim time the clock moves only in /clock steps, so a command published at once on a
        # sample cannot come sooner than the tick's; it would only give a lock-step driver (the
        # bench, a replay) two commands for one stamp. Live, it cuts the latency of a change.
        self._sim_time = bool(self.get_parameter('use_sim_time').value)
        self.create_timer(self._ctl.control_period, self._tick)
        self.get_logger().info(
            f'style {self._params.style!r}, {self._params.control_rate:g} Hz, '
            f'default {self._params.default_current:g} A, triggered {self._params.triggered_current:g} A')

    @property
    def controller(self) -> Controller:
        return self._ctl

    # ------------------------------------------------------------ parameters
    def _validate_parameters(self, changes: Sequence[Parameter]) -> SetParametersResult:
        try:
            self._pending = self._params.replace(**{p.name: p.value for p in changes if p.name in
                                                    {s.name for s in PARAMETERS}})
        except ParameterError as e:
            return SetParametersResult(successful=False, reason=str(e))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, changes: Sequence[Parameter]) -> None:
        self._params = self._pending
        self._ctl.set_params(self._params)
        self.get_logger().info('parameters changed: ' + ', '.join(f'{p.name}={p.value!r}' for p in changes))

    # ------------------------------------------------------------ samples and ticks
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_msg(self, msg: Any, convert: Any, feed: Any, publish_change: bool = True) -> None:
        try:
            feed(convert(msg))
            if not publish_change or self._sim_time:
                return
            out = self._ctl.peek(self._now())
        except Exception as e:  # a bad message never kills the node
            self._errors += 1
            self.get_logger().warning(f'{type(msg).__name__} dropped: {e}', throttle_duration_sec=5.0)
            return
        if self._key(out) != self._last_key:
            try:
                self._publish(out)
            except Exception:
                if self.context.ok():
                    raise

    def _take_pending(self) -> None:
        """Feed every sample already delivered but not yet handed to a callback, in stamp order.

        The executor hands a subscription one message per wait cycle and runs ready timers
        first, so a tick could otherwise miss samples stamped before it that sit in the queue
        (two 100 Hz pot samples per 50 Hz tick); on sim time that would make a run depend on
        scheduling instead of stamps."""
        pending = []
        for sub, convert, feed in self._inputs:
            try:
                with sub.handle:
                    while True:
                        taken = sub.handle.take_message(sub.msg_type, False)
                        if taken is None:
                            break
                        pending.append((conv.stamp_from_msg(taken[0].header.stamp), taken[0], convert, feed))
            except Exception:  # destroyed while shutting down, or an rclpy without this API
                continue
        pending.sort(key=lambda item: item[0])
        for _, msg, convert, feed in pending:
            self._on_msg(msg, convert, feed, publish_change=False)

    def _tick(self) -> None:
        self._take_pending()
        try:
            self._publish(self._ctl.step(self._now()))
        except Exception as e:
            if not self.context.ok():  # shutting down (Ctrl-C) between the tick and its publish
                return
            self.get_logger().error(f'control tick failed: {e}', throttle_duration_sec=5.0)

    @staticmethod
    def _key(out: ControlOutput) -> tuple:
        return (int(out.mode[0]), bool(out.failsafe[0]), out.trigger[0], out.failsafe_reason[0],
                round(float(out.current[0]), 6))

    def _publish(self, out: ControlOutput) -> None:
        self._pub_cmd.publish(conv.command_to_msg(out.command(0)))
        self._pub_status.publish(status_msg(out, self._params.style))
        key = self._key(out)
        now_ns = self.get_clock().now().nanoseconds
        if key[:4] != (self._last_key or (None,) * 4)[:4] or now_ns - self._last_diag_ns >= _DIAG_PERIOD_S * 1e9 \
                or now_ns < self._last_diag_ns:
            self._pub_diag.publish(self._diagnostics(out))
            self._last_diag_ns = now_ns
        self._last_key = key

    def _diagnostics(self, out: ControlOutput) -> DiagnosticArray:
        fs = bool(out.failsafe[0])
        st = DiagnosticStatus(
            level=DiagnosticStatus.WARN if fs else DiagnosticStatus.OK,
            name=f'{self.get_name()}: boom roll damper control', hardware_id='mr_dampers',
            message=('fail-safe: ' + out.failsafe_reason[0]) if fs else
            f'{DamperMode(int(out.mode[0])).name.lower()} {float(out.current[0]):.2f} A')
        vals = {
            'style': self._params.style, 'mode': DamperMode(int(out.mode[0])).name,
            'current_A': f'{float(out.current[0]):.3f}', 'trigger': out.trigger[0],
            'failsafe_reason': out.failsafe_reason[0],
            'terrain_severity_deg_s': f'{float(out.terrain_severity[0]) * 57.29577951308232:.3f}',
            'duty_cycle': f'{float(out.duty_cycle[0]):.3f}',
            'trigger_count': str(int(out.trigger_count[0])),
            'failsafe_count': str(int(out.failsafe_count[0])),
            'messages_received': str(int(out.messages_received[0])),
            'messages_rejected': str(int(out.messages_rejected[0])),
            'messages_dropped': str(self._errors),
        }
        st.values = [KeyValue(key=k, value=v) for k, v in vals.items()]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = self.get_clock().now().to_msg()
        return arr


def main(args: Optional[list[str]] = None) -> int:
    argv = sys.argv[1:] if args is None else list(args)
    user_args = argv[:argv.index('--ros-args')] if '--ros-args' in argv else argv
    if '-h' in user_args or '--help' in user_args:
        sys.stdout.write(usage())
        return 0
    if user_args:
        sys.stderr.write(f'controller: unknown arguments {user_args}\n' + usage())
        return 2
    return run_node('controller', ['controller', *argv], ControllerNode, (ParameterError,))


if __name__ == '__main__':
    sys.exit(main())
