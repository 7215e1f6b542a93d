"""ControllerNode: the ROS edge of the controller core.

Sensor topics in (header stamps are the sample times), one Controller.step per control tick
on the node clock (sim time with use_sim_time), damper/command and controller/status out
each tick, plus at once when a sample changes the command (a peek that leaves the periodic
tick sequence untouched), /diagnostics at 1 Hz or on a change.

Configuring builds the core and, on the compiled path, runs its kernels once on made-up input
(core_warmup) before the subscriptions exist, so numba's compile or cache load never stalls
the first sample's callback, in any program that runs the node.

Topic names are relative (a namespace, `-r __ns:=/sprayer1`, moves them; /diagnostics and
/clock stay absolute). Live, sensor subscriptions are best effort, so reliable and best-effort
(`qos_profile_sensor_data`) publishers both reach them; on sim time they are reliable, as a
lock-step driver needs (ros_qos.LOCKSTEP_SENSOR_SUB_QOS); `qos_overrides.*` parameters apply.
A params file passed on the command line must hold an entry for this node's fully qualified
name (`/**/controller:` fits any namespace): a file that does not is refused, never ignored.
"""
from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.parameter import Parameter

from boom_roll_common import conversions as conv
from boom_roll_common.guard import contained
from boom_roll_common.managed_node import AUTOSTART, AUTOSTART_HELP, ManagedNode
from boom_roll_common.node_params import descriptor
from boom_roll_common.param_specs import ParamSpecError, check_params_files, params_files, refuse_unknown
from boom_roll_common.program import run_node
from boom_roll_common.ros_qos import (
    QosOverrideError,
    check_frame_id,
    check_qos_overrides,
    frame_descriptor,
    publisher,
    sensor_sub_qos,
    subscription,
)
from boom_roll_common.samples import DamperCommandSample, DamperMode
from boom_roll_controller.ros_conversions import diagnostics_due, diagnostics_msg, output_key, status_msg
from boom_roll_msgs.msg import BoomHeights, BoomState, ChassisState, ControllerStatus, DamperCommand

from . import compiled
from .core import Controller, ControlOutput
from .core_warmup import warm_up
from .errors import ParameterError
from .params import (
    PARAMETERS,
    check_value,
    params_from_mapping,
)

NODE_NAME = 'controller'
USAGE = """usage: controller [--help] [--ros-args --params-file FILE -p NAME:=VALUE -r __ns:=/NS ...]

Boom roll MR damper controller. Subscribes chassis/state, boom/state, boom/heights (relative
names; best effort live, reliable on sim time); publishes damper/command and controller/status at control_rate,
/diagnostics at 1 Hz. Presets: share/boom_roll_controller/config/controller_*.yaml, keyed
/**/controller (any namespace). QoS: qos_overrides.<topic>.<publisher|subscription>.<history|
depth|reliability>. Parameters:
"""
N_DAMPERS = 4
# Node parameters beyond the controller core's: REP 105 frames of what the node publishes.
FRAME_PARAMETERS = {
    'command_frame_id': ('boom_link', 'header.frame_id of damper/command and controller/status'),
}
# Where a program that hands the controller a preset's values as overrides (bench, vehicle) says
# they came from: named on the start line, so a bag's /rosout (and report) names the preset.
PRESET = 'preset'
PRESET_HELP = ('the params file the values came from, when a program passes them as overrides '
               "(bench, vehicle); named on the start line (so in a bag's /rosout); informational")


def usage() -> str:
    lines = [f'  {s.name} ({s.type.__name__}, default {s.default!r}, {s.allowed()}'
             f'{", read-only" if s.read_only else ""}): {s.description}' for s in PARAMETERS]
    lines += [f'  {name} (str, default {default!r}, read-only): {text}'
              for name, (default, text) in (*FRAME_PARAMETERS.items(), (PRESET, ('', PRESET_HELP)))]
    lines.append(AUTOSTART_HELP)
    return USAGE + '\n'.join(lines) + '\n'


class ControllerNode(ManagedNode):
    """The `controller` node, a managed (lifecycle) node (boom_roll_common.managed_node).
    Raises ParameterError (naming parameter and range) on bad parameters.

    configure checks the parameters and builds the core; activate starts the ticks and the
    publishing; deactivate publishes one fail-safe command (0 A) and stops. With ``autostart``
    (parameter, default true; the keyword wins) the constructor configures and activates;
    otherwise the node waits, unconfigured, for a manager. A lifecycle request for a
    transition the state does not have is answered success false and changes nothing.

    ``params_files``: the --params-file paths of the process's global ROS arguments (rclpy
    does not expose them; main() passes them); those of ``cli_args`` are found here. Each must
    have an entry for this node, so a preset is never silently replaced by the defaults."""

    refusals = (ParameterError,)
    config_error = ParameterError

    def __init__(self, *, params_files: Sequence[str] = (), autostart: bool | None = None,
                 **kwargs: Any) -> None:
        super().__init__(NODE_NAME, autostart=autostart, **kwargs)
        self._files, self._kwargs = [*params_files, *_cli_params_files(kwargs)], kwargs
        self._made = False
        self._autostart()

    def _configure(self) -> None:
        if not self._made:  # parameters, core, publishers and the timer: once (read-only
            self._make()  # parameters: a re-configure would build the same)

    def _stop(self) -> None:
        """One fail-safe command (0 A, passive dampers) and no more ticks or publishing."""
        if not self._active:
            return
        self._active = False
        now = self._now()
        command = DamperCommandSample(stamp=now, currents=np.zeros(N_DAMPERS), damping_rate=math.nan,
                                      mode=DamperMode.FAILSAFE, trigger='')
        self._pub_cmd.publish(conv.command_to_msg(command, self._frame_id))

    def _make(self) -> None:
        kwargs = self._kwargs
        overrides = {p.name: p.value for p in getattr(self, '_parameter_overrides', {}).values()}
        self._source = self._check_params_files(self._files, kwargs)
        try:  # rclpy would ignore unknown names silently; a typo in a preset must not pass
            refuse_unknown(self.get_fully_qualified_name(), overrides,
                           [*(s.name for s in PARAMETERS), *FRAME_PARAMETERS, PRESET, AUTOSTART], ('qos_overrides.',))
        except ParamSpecError as e:
            raise ParameterError(str(e)) from None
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
            except ParameterException as e:  # rclpy's own range/type checks, should ours have missed a case
                raise ParameterError(f'parameter {spec.name!r}: {e} (allowed {spec.allowed()})') from None
        self._params = params_from_mapping(values, 'parameters')
        frames = {}
        for name, (default, text) in FRAME_PARAMETERS.items():
            try:
                frames[name] = check_frame_id(name, overrides.get(name, default))
            except ValueError as e:
                raise ParameterError(str(e)) from None
            self.declare_parameter(name, frames[name], frame_descriptor(text))
        self._frame_id = frames['command_frame_id']
        self._ctl = Controller(self._params)
        if compiled.resolve_backend() == 'compiled':  # before any subscription can take a sample
            warm_up(self._params)

        self._inputs = []
        sim_time = bool(self.get_parameter('use_sim_time').value)
        try:
            self._pub_cmd = publisher(self, DamperCommand, 'damper/command', 10)
            self._pub_status = publisher(self, ControllerStatus, 'controller/status', 10)
            self._pub_diag = publisher(self, DiagnosticArray, '/diagnostics', 10)
            for msg_type, topic, convert, feed in (
                    (ChassisState, 'chassis/state', conv.chassis_from_msg, self._ctl.on_chassis),
                    (BoomState, 'boom/state', conv.boom_from_msg, self._ctl.on_boom),
                    (BoomHeights, 'boom/heights', conv.heights_from_msg, self._ctl.on_heights)):
                sub = subscription(self, msg_type, topic,
                                   lambda m, c=convert, f=feed: self._on_msg(m, c, f), sensor_sub_qos(sim_time))
                self._inputs.append((sub, convert, feed))
            check_qos_overrides(self, overrides)
        except QosOverrideError as e:
            raise ParameterError(str(e)) from None
        # After the QoS parameters are declared: their declaration is not a change to apply.
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self._pending = self._params
        self._last_key: tuple | None = None
        self._last_diag_ns = -1
        self._errors = 0
        # On sim time the clock moves only in /clock steps, so a command published at once on a
        # sample cannot come sooner than the tick's; it would only give a lock-step driver (the
        # bench, a replay) two commands for one stamp. Live, it cuts the latency of a change.
        self._sim_time = bool(self.get_parameter('use_sim_time').value)
        self.create_timer(self._ctl.control_period, self._tick)
        self._made = True
        p = self._params
        self.get_logger().info(
            # starts with 'style': programs and tests wait for '[<ns.>controller]: style'
            f'style {p.style!r}, {p.control_rate:g} Hz, '
            f'default {p.default_current:g} A ({p.default_rate / 1e3:g} kN*s/m), '
            f'triggered {p.triggered_current:g} A ({p.triggered_rate / 1e3:g} kN*s/m), '
            f'hold {p.hold_time:g} s, ramp {p.ramp_time:g} s; from {self._source}')

    def _check_params_files(self, files: Sequence[str], kwargs: dict[str, Any]) -> str:
        """Refuse a params file with no entry for this node; return where the values came from."""
        try:
            sources = check_params_files(files, self.get_fully_qualified_name())
        except ParamSpecError as e:
            raise ParameterError(str(e)) from None
        try:
            preset = self.declare_parameter(PRESET, '', ParameterDescriptor(
                description=PRESET_HELP, read_only=True)).value
        except ParameterException as e:
            raise ParameterError(f'parameter {PRESET!r}: {e} (allowed a string)') from None
        if preset:
            sources.insert(0, f'preset {preset}')
        given = [p.name for p in kwargs.get('parameter_overrides') or () if p.name != PRESET]
        if given:
            sources.append('overrides ' + ', '.join(given))
        return '; '.join(sources) or 'defaults (no params file, no overrides)'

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
        out = None
        # A bad message, whatever it breaks, is counted and dropped: it never kills the node.
        with contained(lambda error: self._dropped(msg, error)):
            feed(convert(msg))
            if publish_change and not self._sim_time:
                out = self._ctl.peek(self._now())
        if out is None:
            return
        if self._key(out) != self._last_key:
            try:
                self._publish(out)
            except RuntimeError:  # rclpy's RCLError / InvalidHandle: the context shut down
                if self.context.ok():
                    raise

    def _dropped(self, msg: Any, error: Exception) -> None:
        self._errors += 1
        self.get_logger().warning(f'{type(msg).__name__} dropped: {error}', throttle_duration_sec=5.0)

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
            except (RuntimeError, AttributeError):  # destroyed while shutting down (RCLError,
                # InvalidHandle), or an rclpy without this API
                continue
        pending.sort(key=lambda item: item[0])
        for _, msg, convert, feed in pending:
            self._on_msg(msg, convert, feed, publish_change=False)

    def _tick(self) -> None:
        if not self._active:  # unconfigured or inactive: no step, no command
            return
        self._take_pending()
        # A failed tick is logged and the next one runs: never fatal.
        with contained(self._tick_failed):
            self._publish(self._ctl.step(self._now()))

    def _tick_failed(self, error: Exception) -> None:
        if self.context.ok():  # else shutting down (Ctrl-C) between the tick and its publish
            self.get_logger().error(f'control tick failed: {error}', throttle_duration_sec=5.0)

    @staticmethod
    def _key(out: ControlOutput) -> tuple:
        return output_key(out)

    def _publish(self, out: ControlOutput) -> None:
        if not self._active:
            return
        self._pub_cmd.publish(conv.command_to_msg(out.command(0), self._frame_id))
        self._pub_status.publish(status_msg(out, self._params.style, frame_id=self._frame_id))
        key = self._key(out)
        now_ns = self.get_clock().now().nanoseconds
        if diagnostics_due(key, self._last_key, now_ns, self._last_diag_ns):
            self._pub_diag.publish(diagnostics_msg(
                out, self._params.style, self.get_fully_qualified_name(), self._errors,
                self.get_clock().now().to_msg()))
            self._last_diag_ns = now_ns
        self._last_key = key


def main(args: list[str] | None = None) -> int:
    argv = sys.argv[1:] if args is None else list(args)
    user_args = argv[:argv.index('--ros-args')] if '--ros-args' in argv else argv
    if '-h' in user_args or '--help' in user_args:
        sys.stdout.write(usage())
        return 0
    if user_args:
        sys.stderr.write(f'controller: unknown arguments {user_args}\n' + usage())
        return 2
    files = params_files(argv)
    return run_node('controller', ['controller', *argv], lambda: ControllerNode(params_files=files),
                    (ParameterError,))


def _cli_params_files(kwargs: dict[str, Any]) -> list[str]:
    return params_files(kwargs.get('cli_args') or [])


if __name__ == '__main__':
    sys.exit(main())
