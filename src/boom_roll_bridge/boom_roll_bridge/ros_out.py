"""The bridge's ROS messages built from pure values: can_msgs/Frame from raw frame fields,
sensor_msgs/Range per ultrasonic sensor, diagnostic_msgs/DiagnosticArray from status reports."""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from builtin_interfaces.msg import Time
from can_msgs.msg import Frame
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import Range
from std_msgs.msg import Header

from boom_roll_bridge.diagnostics import HARDWARE_ID, StatusReport
from boom_roll_bridge.mapping import BridgeConfig
from boom_roll_bridge.raw_frames import FrameFields


def frame_msg(fields: FrameFields) -> Frame:
    sec, nanosec = fields.stamp
    return Frame(header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=fields.frame_id),
                 **fields.as_kwargs())


def range_templates(config: BridgeConfig, db: Any, field_of_view: float) -> list[tuple[str, Range]]:
    """(sensor name, Range template) per ultrasonic sensor of the mapping; the limits are the
    sensor's measuring range from the mapping (``heights.sensor_range_m``, or the sensor's own
    ``range_m``), else the DBC signal's minimum and maximum in metres (its full scale)."""
    spec = config.heights
    out: list[tuple[str, Range]] = []
    for sensor in spec.sensors if spec is not None else ():
        signal = db.get_message_by_name(sensor.ref.message).get_signal_by_name(sensor.ref.signal)
        if sensor.range_m is not None:
            lo, hi = sensor.range_m
        elif signal.minimum is not None and signal.maximum is not None:
            lo, hi = sorted(abs(sensor.ref.to_si) * float(v) for v in (signal.minimum, signal.maximum))
        else:
            lo, hi = 0.0, float('inf')
        template = Range(radiation_type=Range.ULTRASOUND, field_of_view=float(field_of_view),
                         min_range=float(lo), max_range=float(hi))
        template.header.frame_id = f'{sensor.name}_link'
        out.append((sensor.name, template))
    return out


def range_msg(template: Range, stamp: Any, height: float, valid: bool) -> Range:
    """One sensor's Range: REP 117, as boom/heights carries it: +inf no echo, -inf too close,
    NaN invalid."""
    h = float(height)
    return Range(header=Header(stamp=stamp, frame_id=template.header.frame_id),
                 radiation_type=template.radiation_type, field_of_view=template.field_of_view,
                 min_range=template.min_range, max_range=template.max_range,
                 range=h if valid or not math.isfinite(h) else math.nan)


def diagnostics_msg(reports: Sequence[StatusReport], prefix: str, stamp: Any) -> DiagnosticArray:
    array = DiagnosticArray()
    array.header.stamp = stamp
    array.status = [DiagnosticStatus(
        level=bytes([int(r.level)]), name=prefix + r.name, message=r.message, hardware_id=HARDWARE_ID,
        values=[KeyValue(key=k, value=v) for k, v in r.values]) for r in reports]
    return array
