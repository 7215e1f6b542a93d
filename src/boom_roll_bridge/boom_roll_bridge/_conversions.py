"""Samples <-> boom_roll_msgs messages for this node (private: the bridge's own converters)."""
from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time

from boom_roll_controller.samples import (
    BoomSample,
    ChassisSample,
    DamperCommandSample,
    DamperMode,
    HeightsSample,
)
from boom_roll_msgs.msg import BoomHeights, BoomState, ChassisState, DamperCommand


def time_msg(stamp: float) -> Time:
    """A float seconds stamp (e.g. a CAN frame timestamp) as builtin_interfaces/Time."""
    sec = math.floor(stamp)
    nanosec = min(int(round((stamp - sec) * 1e9)), 999_999_999)
    return Time(sec=int(sec), nanosec=nanosec)


def stamp_seconds(t: Time) -> float:
    return t.sec + t.nanosec * 1e-9


def chassis_msg(s: ChassisSample, frame_id: str = '') -> ChassisState:
    msg = ChassisState(roll=float(s.roll), roll_rate=float(s.roll_rate), pitch=float(s.pitch),
                       yaw_rate=float(s.yaw_rate), speed=float(s.speed), source=int(s.source),
                       valid=bool(s.valid))
    msg.header.stamp, msg.header.frame_id = time_msg(s.stamp), frame_id
    return msg


def boom_msg(s: BoomSample, frame_id: str = '') -> BoomState:
    msg = BoomState(roll=float(s.roll), roll_rate=float(s.roll_rate),
                    left_cylinder_extension=float(s.left_cylinder_extension),
                    left_cylinder_rate=float(s.left_cylinder_rate),
                    right_cylinder_extension=float(s.right_cylinder_extension),
                    right_cylinder_rate=float(s.right_cylinder_rate),
                    roll_valid=bool(s.roll_valid), cylinders_valid=bool(s.cylinders_valid))
    msg.header.stamp, msg.header.frame_id = time_msg(s.stamp), frame_id
    return msg


def heights_msg(s: HeightsSample, frame_id: str = '') -> BoomHeights:
    msg = BoomHeights(names=list(s.names), positions=[float(p) for p in s.positions],
                      heights=[float(h) for h in s.heights], valid=[bool(v) for v in s.valid],
                      target_height=float(s.target_height))
    msg.header.stamp, msg.header.frame_id = time_msg(s.stamp), frame_id
    return msg


def command_sample(msg: DamperCommand) -> DamperCommandSample:
    mode = DamperMode(msg.mode) if msg.mode in DamperMode._value2member_map_ else DamperMode.FAILSAFE
    return DamperCommandSample(stamp=stamp_seconds(msg.header.stamp),
                               currents=np.array(msg.currents, dtype=np.float64),
                               damping_rate=float(msg.damping_rate), mode=mode, trigger=msg.trigger)
