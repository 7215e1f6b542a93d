"""Raw CAN frames as ``can_msgs/msg/Frame`` (ros2_socketcan's type) and back, without rclpy.

A field bag holds what came off the bus, so a decoding bug can be replayed after the fact:
the bridge publishes every frame it receives on ``can/rx`` and every frame it sends on
``can/tx``. The fields are those of can_msgs/Frame; ``from_frame`` takes any object with
them (an rclpy message, or one that rosbags deserialized from a bag) and refuses what no CAN
2.0 bus carries, so a corrupt bag message is counted and skipped like a bad log line.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import can

from boom_roll_common.stamps import NS_PER_S, ns_to_seconds, seconds_to_ns, stamp_ns

RX_TOPIC = 'can/rx'
TX_TOPIC = 'can/tx'
FRAME_TYPE = 'can_msgs/msg/Frame'
DATA_BYTES = 8  # can_msgs/Frame.data is uint8[8]: classic CAN only (no CAN FD)
STANDARD_ID_MAX = 0x7FF
EXTENDED_ID_MAX = 0x1FFFFFFF
# builtin_interfaces/Time.sec is int32. rclpy publishes a larger value without an error, cast
# to 32 bits: a wrong stamp in the bag, so such a frame is refused here instead.
STAMP_SEC_MIN = -(2**31)
STAMP_SEC_MAX = 2**31 - 1


class FrameError(ValueError):
    """A can_msgs/Frame that no CAN 2.0 bus carries (the field and its allowed range named)."""


@dataclass(frozen=True)
class FrameFields:
    """The fields of one can_msgs/Frame; ``stamp`` is (sec, nanosec) of header.stamp."""

    stamp: tuple[int, int]
    frame_id: str
    id: int
    is_rtr: bool
    is_extended: bool
    is_error: bool
    dlc: int
    data: bytes  # always DATA_BYTES long, zero-padded past dlc

    def as_kwargs(self) -> dict[str, Any]:
        """The fields other than the header, as keyword arguments of the message class."""
        return {'id': self.id, 'is_rtr': self.is_rtr, 'is_extended': self.is_extended,
                'is_error': self.is_error, 'dlc': self.dlc, 'data': list(self.data)}


def _check_id(arbitration_id: int, is_extended: bool) -> None:
    limit = EXTENDED_ID_MAX if is_extended else STANDARD_ID_MAX
    if not 0 <= arbitration_id <= limit:
        kind = 'an extended' if is_extended else 'a standard'
        raise FrameError(f'id {arbitration_id:#x}: {kind} id is 0..{limit:#x}')


def to_fields(frame: can.Message, channel: str) -> FrameFields:
    """A python-can frame as can_msgs/Frame fields. The stamp is the frame's own time
    (``timestamp``: the bus driver's receive time, a log's recorded time, or the bridge's
    wall clock when it built a frame to send), the same time its decoded samples carry;
    frame_id the frame's channel where python-can names one, else ``channel``. FrameError
    for a frame that Frame cannot hold: CAN FD with more than 8 bytes, an id beyond its
    format's range, a stamp that is not finite or outside int32 seconds. rclpy would publish
    the last two without an error, cast to the field's width."""
    sec, nanosec, frame_id, can_id, is_rtr, is_extended, is_error, dlc, data = frame_row(
        frame, channel)
    return FrameFields(stamp=(sec, nanosec), frame_id=frame_id, id=can_id, is_rtr=is_rtr,
                       is_extended=is_extended, is_error=is_error, dlc=dlc, data=data)


FrameRow = tuple[int, int, str, int, bool, bool, bool, int, bytes]


def frame_row(frame: can.Message, channel: str, stamp_ns: int | None = None) -> FrameRow:
    """``to_fields`` as a plain tuple, in can_msgs/Frame's field order: header stamp sec and
    nanosec, frame_id, id, is_rtr, is_extended, is_error, dlc, data (8 bytes). `stamp_ns`:
    the frame's time in ns where the caller has it already (else from ``timestamp``)."""
    payload = bytes(frame.data or b'')
    if frame.dlc > DATA_BYTES or len(payload) > DATA_BYTES:
        raise FrameError(f'frame {frame.arbitration_id:#x}: {max(frame.dlc, len(payload))} data '
                         f'bytes; can_msgs/Frame holds at most {DATA_BYTES} (no CAN FD)')
    arbitration_id, is_extended = int(frame.arbitration_id), bool(frame.is_extended_id)
    if not 0 <= arbitration_id <= (EXTENDED_ID_MAX if is_extended else STANDARD_ID_MAX):
        _check_id(arbitration_id, is_extended)  # raises, naming the range
    if stamp_ns is None:
        try:
            stamp_ns = seconds_to_ns(frame.timestamp)
        except ValueError as exc:
            raise FrameError(f'frame {frame.arbitration_id:#x}: {exc}') from exc
    sec, nanosec = divmod(stamp_ns, NS_PER_S)
    if not STAMP_SEC_MIN <= sec <= STAMP_SEC_MAX:
        raise FrameError(f'frame {frame.arbitration_id:#x}: stamp {frame.timestamp!r} s is '
                         f'outside ROS time\'s int32 seconds ({STAMP_SEC_MIN}..{STAMP_SEC_MAX})')
    own = frame.channel if isinstance(frame.channel, str) and frame.channel else channel
    return (sec, nanosec, own, arbitration_id, bool(frame.is_remote_frame), is_extended,
            bool(frame.is_error_frame), int(frame.dlc), payload.ljust(DATA_BYTES, b'\0'))


def from_frame(msg: Any, channel: str | None = None) -> can.Message:
    """A can_msgs/Frame-like object -> python-can frame stamped with header.stamp (float s),
    ``channel`` defaulting to header.frame_id. FrameError names the bad field and its range."""
    dlc = int(msg.dlc)
    if not 0 <= dlc <= DATA_BYTES:
        raise FrameError(f'dlc {dlc}: allowed 0..{DATA_BYTES}')
    data = bytes(bytearray(msg.data))
    if len(data) != DATA_BYTES:
        raise FrameError(f'data has {len(data)} bytes: can_msgs/Frame.data has {DATA_BYTES}')
    is_extended = bool(msg.is_extended)
    arbitration_id = int(msg.id)
    _check_id(arbitration_id, is_extended)
    is_rtr = bool(msg.is_rtr)
    return can.Message(
        timestamp=ns_to_seconds(stamp_ns(msg.header.stamp)), arbitration_id=arbitration_id,
        is_extended_id=is_extended, is_remote_frame=is_rtr, is_error_frame=bool(msg.is_error),
        dlc=dlc, data=b'' if is_rtr else data[:dlc],
        channel=channel if channel is not None else (msg.header.frame_id or None),
        check=False)
