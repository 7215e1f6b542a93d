"""The controller's own messages: a control tick -> ControllerStatus, params -> ROS parameters.

The sensor and command conversions every package shares are in boom_roll_common.conversions.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

from rclpy.parameter import Parameter

from boom_roll_common.conversions import header as _header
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


def params_to_ros(params: ControllerParams) -> list[Parameter]:
    """ControllerParams -> the controller node's ROS parameters (parameter_overrides)."""
    values = dataclasses.asdict(params)
    return [Parameter(spec.name, value=values[spec.name]) for spec in PARAMETERS
            if spec.name in values]
