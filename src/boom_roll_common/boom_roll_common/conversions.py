"""Samples <-> boom_roll_msgs messages, both directions, for every message type (one case).

The ROS edge of the contract in samples.py: other nodes (bridge, simulator, recorder) convert
with these too. Stamps are float seconds on the message's clock (header.stamp).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time

from boom_roll_common.samples import (
    BoomSample,
    ChassisSample,
    ChassisSource,
    DamperCommandSample,
    DamperMode,
    HeightsSample,
)
from boom_roll_common.stamps import seconds_to_ns, split_ns, stamp_seconds
from boom_roll_msgs.msg import BoomHeights, BoomState, ChassisState, DamperCommand


class MessageError(ValueError):
    """A message field that has no sample equivalent (the message names field and value)."""


def stamp_to_msg(stamp: float) -> Time:
    """Float seconds -> builtin_interfaces/Time (non-finite or negative -> MessageError)."""
    if not math.isfinite(stamp) or stamp < 0.0:
        raise MessageError(f'stamp {stamp!r} s cannot be a ROS time (finite, >= 0)')
    sec, nanosec = split_ns(seconds_to_ns(stamp))
    return Time(sec=sec, nanosec=nanosec)


def stamp_from_msg(t: Time) -> float:
    """builtin_interfaces/Time -> float seconds."""
    return stamp_seconds(t)


def _scalar(x: Any, field: str) -> float:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 0:
        raise MessageError(f'{field}: a message holds one case, got shape {a.shape}')
    return float(a)


def header(msg: Any, stamp: float, frame_id: str) -> Any:
    msg.header.stamp = stamp_to_msg(stamp)
    msg.header.frame_id = frame_id
    return msg


def chassis_to_msg(s: ChassisSample, frame_id: str = '') -> ChassisState:
    msg = ChassisState(roll=_scalar(s.roll, 'roll'), roll_rate=_scalar(s.roll_rate, 'roll_rate'),
                       pitch=_scalar(s.pitch, 'pitch'), yaw_rate=_scalar(s.yaw_rate, 'yaw_rate'),
                       speed=_scalar(s.speed, 'speed'), source=int(s.source), valid=bool(s.valid))
    return header(msg, s.stamp, frame_id)


def chassis_from_msg(msg: ChassisState) -> ChassisSample:
    # An unknown source code is not a reason to drop attitude data: it is reported as UNKNOWN.
    source = ChassisSource(msg.source) if msg.source in ChassisSource._value2member_map_ else ChassisSource.UNKNOWN
    return ChassisSample(stamp=stamp_from_msg(msg.header.stamp), roll=msg.roll,
                         roll_rate=msg.roll_rate, pitch=msg.pitch, yaw_rate=msg.yaw_rate,
                         speed=msg.speed, source=source, valid=bool(msg.valid))


def boom_to_msg(s: BoomSample, frame_id: str = '') -> BoomState:
    msg = BoomState(
        roll=_scalar(s.roll, 'roll'), roll_rate=_scalar(s.roll_rate, 'roll_rate'),
        left_cylinder_extension=_scalar(s.left_cylinder_extension, 'left_cylinder_extension'),
        left_cylinder_rate=_scalar(s.left_cylinder_rate, 'left_cylinder_rate'),
        right_cylinder_extension=_scalar(s.right_cylinder_extension, 'right_cylinder_extension'),
        right_cylinder_rate=_scalar(s.right_cylinder_rate, 'right_cylinder_rate'),
        roll_valid=bool(s.roll_valid), cylinders_valid=bool(s.cylinders_valid))
    return header(msg, s.stamp, frame_id)


def boom_from_msg(msg: BoomState) -> BoomSample:
    return BoomSample(stamp=stamp_from_msg(msg.header.stamp), roll=msg.roll, roll_rate=msg.roll_rate,
                      left_cylinder_extension=msg.left_cylinder_extension,
                      left_cylinder_rate=msg.left_cylinder_rate,
                      right_cylinder_extension=msg.right_cylinder_extension,
                      right_cylinder_rate=msg.right_cylinder_rate,
                      roll_valid=bool(msg.roll_valid), cylinders_valid=bool(msg.cylinders_valid))


def heights_to_msg(s: HeightsSample, frame_id: str = '') -> BoomHeights:
    h = np.asarray(s.heights, dtype=np.float64)
    if h.ndim != 1:
        raise MessageError(f'heights: a message holds one case, got shape {h.shape}')
    msg = BoomHeights(names=list(s.names), positions=[float(p) for p in s.positions],
                      heights=[float(x) for x in h], valid=[bool(v) for v in np.asarray(s.valid)],
                      target_height=_scalar(s.target_height, 'target_height'))
    return header(msg, s.stamp, frame_id)


def heights_from_msg(msg: BoomHeights) -> HeightsSample:
    """Lengths are passed on as they are: the controller treats a mismatch as an invalid message."""
    return HeightsSample(stamp=stamp_from_msg(msg.header.stamp), names=tuple(msg.names),
                         positions=np.array(msg.positions, dtype=np.float64),
                         heights=np.array(msg.heights, dtype=np.float64),
                         valid=np.array(msg.valid, dtype=bool), target_height=msg.target_height)


def command_to_msg(s: DamperCommandSample, frame_id: str = '') -> DamperCommand:
    currents = np.asarray(s.currents, dtype=np.float64)
    if currents.shape != (4,):
        raise MessageError(f'currents: a message holds 4 dampers of one case, got shape {currents.shape}')
    msg = DamperCommand(currents=currents, damping_rate=_scalar(s.damping_rate, 'damping_rate'),
                        mode=int(np.asarray(s.mode)), trigger=str(s.trigger))
    return header(msg, s.stamp, frame_id)


def command_from_msg(msg: DamperCommand) -> DamperCommandSample:
    if msg.mode not in DamperMode._value2member_map_:
        raise MessageError(f'DamperCommand.mode = {msg.mode}: allowed 0-4 (DamperMode)')
    return DamperCommandSample(stamp=stamp_from_msg(msg.header.stamp),
                               currents=np.array(msg.currents, dtype=np.float64),
                               damping_rate=msg.damping_rate, mode=DamperMode(msg.mode),
                               trigger=msg.trigger)
