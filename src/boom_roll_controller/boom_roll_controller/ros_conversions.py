"""The controller's own messages: a control tick -> ControllerStatus and its /diagnostics entry,
params -> ROS parameters.

The sensor and command conversions every package shares are in boom_roll_common.conversions.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.parameter import Parameter

from boom_roll_common.conversions import header as _header
from boom_roll_common.samples import DamperMode
from boom_roll_controller.core import ControlOutput
from boom_roll_controller.params import PARAMETERS, ControllerParams
from boom_roll_msgs.msg import ControllerStatus


def status_msg(out: ControlOutput, style: str, i: int = 0, frame_id: str = '') -> ControllerStatus:
    """ControllerStatus for case `i` of a control tick."""
    def f(a: Sequence[float]) -> float:
        return float(a[i])

    def est(a: Sequence[float] | None) -> float:
        return math.nan if a is None else float(a[i])

    def u32(a: Sequence[int]) -> int:
        return int(min(max(int(a[i]), 0), 2**32 - 1))

    msg = ControllerStatus(
        mode=int(out.mode[i]), style=style, active_trigger=out.trigger[i],
        failsafe=bool(out.failsafe[i]), failsafe_reason=out.failsafe_reason[i],
        terrain_severity=f(out.terrain_severity), severity_gate_open=bool(out.gate_open[i]),
        chassis_roll_rate_filtered=f(out.chassis_rate_filtered),
        boom_rate_to_ground_filtered=f(out.boom_rate_to_ground_filtered),
        current=f(out.current), duty_cycle=f(out.duty_cycle),
        trigger_count=u32(out.trigger_count), failsafe_count=u32(out.failsafe_count),
        messages_received=u32(out.messages_received), messages_rejected=u32(out.messages_rejected),
        est_chassis_roll=est(out.est_chassis_roll), est_chassis_roll_rate=est(out.est_chassis_rate),
        est_boom_angle_to_ground=est(out.est_boom_angle_to_ground),
        est_boom_rate_to_ground=est(out.est_boom_rate_to_ground),
        est_mode_gate_open=out.est_mode_gate_open is not None and bool(out.est_mode_gate_open[i]))
    return _header(msg, out.stamp, frame_id)


DIAGNOSTICS_PERIOD_S = 1.0  # /diagnostics at least this often, and at once on a change


def output_key(out: ControlOutput) -> tuple[int, bool, str, str, float]:
    """What of case 0's output a change is judged by: mode, fail-safe, trigger, reason, current."""
    return (int(out.mode[0]), bool(out.failsafe[0]), out.trigger[0], out.failsafe_reason[0],
            round(float(out.current[0]), 6))


def diagnostics_due(key: tuple[int, bool, str, str, float], last_key: tuple[object, ...] | None,
                    now_ns: int, last_ns: int) -> bool:
    """/diagnostics now: the mode, fail-safe, trigger or reason changed, a period passed since
    the last one (`last_ns`), or the clock went back."""
    changed = key[:4] != (last_key or (None,) * 4)[:4]
    return changed or now_ns - last_ns >= DIAGNOSTICS_PERIOD_S * 1e9 or now_ns < last_ns


class DiagnosticsEntry(NamedTuple):
    """The controller's /diagnostics status for case 0 of a tick, as plain values."""

    level: int  # DiagnosticStatus.OK (0) or WARN (1)
    name: str
    message: str
    hardware_id: str
    values: dict[str, str]


def diagnostics_entry(out: ControlOutput, style: str, node_name: str, dropped: int) -> DiagnosticsEntry:
    """The controller's /diagnostics entry for case 0 of a tick; `node_name` its fully qualified
    name, `dropped` the messages it could not use."""
    fs = bool(out.failsafe[0])
    mode = DamperMode(int(out.mode[0]))
    vals = {
        'style': style, 'mode': mode.name,
        'current_A': f'{float(out.current[0]):.3f}', 'trigger': out.trigger[0],
        'failsafe_reason': out.failsafe_reason[0],
        'terrain_severity_deg_s': f'{float(out.terrain_severity[0]) * 57.29577951308232:.3f}',
        'duty_cycle': f'{float(out.duty_cycle[0]):.3f}',
        'trigger_count': str(int(out.trigger_count[0])),
        'failsafe_count': str(int(out.failsafe_count[0])),
        'messages_received': str(int(out.messages_received[0])),
        'messages_rejected': str(int(out.messages_rejected[0])),
        'messages_dropped': str(dropped),
    }
    return DiagnosticsEntry(
        level=1 if fs else 0, name=f'{node_name.lstrip("/")}: boom roll damper control',
        message=('fail-safe: ' + out.failsafe_reason[0]) if fs else
        f'{mode.name.lower()} {float(out.current[0]):.2f} A', hardware_id='mr_dampers', values=vals)


def diagnostics_msg(out: ControlOutput, style: str, node_name: str, dropped: int,
                    stamp: Time) -> DiagnosticArray:
    """The controller's /diagnostics message for case 0 of a tick (diagnostics_entry)."""
    entry = diagnostics_entry(out, style, node_name, dropped)
    st = DiagnosticStatus(level=bytes([entry.level]), name=entry.name, hardware_id=entry.hardware_id,
                          message=entry.message)
    st.values = [KeyValue(key=k, value=v) for k, v in entry.values.items()]
    arr = DiagnosticArray(status=[st])
    arr.header.stamp = stamp
    return arr


def params_to_ros(params: ControllerParams) -> list[Parameter]:
    """ControllerParams -> the controller node's ROS parameters (parameter_overrides)."""
    return [Parameter(spec.name, value=params.value(spec.name)) for spec in PARAMETERS]
