"""The offline replay's messages as CDR bytes, packed straight from samples and control ticks
with precompiled ``struct`` layouts. No rclpy here.

The bag holds what rclpy would serialize, field for field: the layouts follow the ``.msg``
files (the bridge's can_msgs/Frame, chassis/boom/heights messages, /clock, the controller's
DamperCommand, ControllerStatus and DiagnosticArray) with CDR's little-endian encapsulation
and alignment (each primitive at a multiple of its size from the start of the body), and zero
padding, as DDS and rosbags write it (rclpy's ``serialize_message`` leaves the padding bytes as it finds
them in memory). tests/bringup/test_replay_cdr.py holds every layout byte for byte equal to
rosbags' serializer and to what rclpy reads back.

A layout depends on the lengths of a message's strings and sequences, so one ``struct.Struct``
is compiled per shape and kept (a replay has a handful: one frame id per topic, a few trigger
and fail-safe texts).
"""
from __future__ import annotations

import math
import struct
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from boom_roll_common.stamps import seconds_to_ns, split_ns

if TYPE_CHECKING:
    from boom_roll_common.samples import BoomSample, ChassisSample, HeightsSample
    from boom_roll_controller.output import ControlOutput

ENCAPSULATION = b'\x00\x01\x00\x00'  # CDR, little endian, no options
_U32_MAX = 2**32 - 1


class _Layout:
    """A struct format built field by field in .msg order, each primitive aligned to its size
    counted from the body's start (after the 4-byte encapsulation)."""

    def __init__(self) -> None:
        self._format = ['<4s']
        self._pos = 0

    def _put(self, code: str, size: int, count: int = 1) -> _Layout:
        pad = -self._pos % size
        if pad:
            self._format.append(f'{pad}x')
        self._format.append(f'{count}{code}')
        self._pos += pad + size * count
        return self

    def i32(self) -> _Layout:
        return self._put('i', 4)

    def f64(self, count: int = 1) -> _Layout:
        return self._put('d', 8, count)

    def u32(self, count: int = 1) -> _Layout:
        return self._put('I', 4, count)

    def u8(self, count: int = 1) -> _Layout:
        return self._put('B', 1, count)

    def flag(self, count: int = 1) -> _Layout:
        return self._put('?', 1, count)

    def octets(self, count: int) -> _Layout:
        """uint8[count] as one bytes value."""
        self._format.append(f'{count}s')
        self._pos += count
        return self

    def string(self, n_bytes: int) -> _Layout:
        """A string of `n_bytes` UTF-8 bytes: its length with the NUL (uint32), the bytes,
        the NUL (struct pads the value with zeros)."""
        return self.u32().octets(n_bytes + 1)

    def header(self, frame_id_bytes: int) -> _Layout:
        """std_msgs/Header: stamp sec (int32), nanosec (uint32), frame_id."""
        return self.i32().u32().string(frame_id_bytes)

    def compile(self) -> struct.Struct:
        return struct.Struct(''.join(self._format))


def stamp(t: float) -> tuple[int, int]:
    """(sec, nanosec) of float seconds, as the message conversions stamp a header
    (ValueError for a time a ROS stamp cannot hold: not finite or negative)."""
    if not math.isfinite(t) or t < 0.0:
        raise ValueError(f'stamp {t!r} s cannot be a ROS time (finite, >= 0)')
    return split_ns(seconds_to_ns(t))


class ReplayPacker:
    """CDR bytes of the replay's messages, headers stamped (sec, nanosec): the bridge's sensor
    messages with its frame ids (`boom_frame` for boom/state and boom/heights), the
    controller's command and status with `command_frame`, can/rx with each frame's own,
    /diagnostics with none."""

    def __init__(self, chassis_frame: str, boom_frame: str, command_frame: str) -> None:
        self._chassis_id, self._boom_id = chassis_frame.encode(), boom_frame.encode()
        self._command_id = command_frame.encode()
        self._chassis = _Layout().header(len(self._chassis_id)).f64(5).u8().flag().compile()
        self._boom = _Layout().header(len(self._boom_id)).f64(6).flag(2).compile()
        self._clock = _Layout().i32().u32().compile()
        self._frames: dict[str, tuple[struct.Struct, bytes]] = {}  # by frame_id
        self._heights: dict[tuple[tuple[str, ...], int], tuple[struct.Struct, tuple[object, ...]]] = {}
        self._controls: dict[tuple[str, str, str], _ControlShape] = {}

    def frame(self, sec: int, nanosec: int, frame_id: str, can_id: int, is_rtr: bool,
              is_extended: bool, is_error: bool, dlc: int, data: bytes) -> bytes:
        """can_msgs/Frame; `data` the 8 payload bytes."""
        cached = self._frames.get(frame_id)
        if cached is None:
            fid = frame_id.encode()
            cached = self._frames[frame_id] = (
                _Layout().header(len(fid)).u32().flag(3).u8().octets(8).compile(), fid)
        layout, fid = cached
        return layout.pack(ENCAPSULATION, sec, nanosec, len(fid) + 1, fid, can_id, is_rtr,
                           is_extended, is_error, dlc, data)

    def chassis(self, s: ChassisSample, sec: int, nanosec: int) -> bytes:
        fid = self._chassis_id
        return self._chassis.pack(ENCAPSULATION, sec, nanosec, len(fid) + 1, fid, s.roll,
                                  s.roll_rate, s.pitch, s.yaw_rate, s.speed, int(s.source),
                                  s.valid)

    def boom(self, s: BoomSample, sec: int, nanosec: int) -> bytes:
        fid = self._boom_id
        return self._boom.pack(ENCAPSULATION, sec, nanosec, len(fid) + 1, fid, s.roll,
                               s.roll_rate, s.left_cylinder_extension, s.left_cylinder_rate,
                               s.right_cylinder_extension, s.right_cylinder_rate, s.roll_valid,
                               s.cylinders_valid)

    def heights(self, s: HeightsSample, sec: int, nanosec: int) -> bytes:
        n = len(s.heights)
        key = (s.names, n)
        cached = self._heights.get(key)
        if cached is None:
            cached = self._heights[key] = self._heights_layout(s.names, n)
        layout, names = cached
        fid = self._boom_id
        return layout.pack(ENCAPSULATION, sec, nanosec, len(fid) + 1, fid, *names,
                           n, *s.positions.tolist(), n, *s.heights.tolist(), n, *s.valid.tolist(),
                           s.target_height)

    def _heights_layout(self, names: tuple[str, ...], n: int) -> tuple[struct.Struct, tuple[object, ...]]:
        layout = _Layout().header(len(self._boom_id)).u32()
        values: list[object] = [len(names)]
        for name in names:
            raw = name.encode()
            layout.string(len(raw))
            values += [len(raw) + 1, raw]
        layout.u32().f64(n).u32().f64(n).u32().flag(n).f64()
        return layout.compile(), tuple(values)

    def clock(self, t_ns: int) -> bytes:
        sec, nanosec = split_ns(t_ns)
        return self._clock.pack(ENCAPSULATION, sec, nanosec)

    def command(self, out: ControlOutput, sec: int, nanosec: int) -> bytes:
        """boom_roll_msgs/DamperCommand of case 0: its current on all four dampers."""
        return self.control(out, '', sec, nanosec)[0]

    def status(self, out: ControlOutput, style: str, sec: int, nanosec: int) -> bytes:
        """boom_roll_msgs/ControllerStatus of case 0 (counters clamped to uint32, the
        estimator's values NaN where no law adds them)."""
        return self.control(out, style, sec, nanosec)[1]

    def control(self, out: ControlOutput, style: str, sec: int, nanosec: int) -> tuple[bytes, bytes]:
        """(DamperCommand, ControllerStatus) of case 0 of a tick, its values read once."""
        texts = (style, out.trigger[0], out.failsafe_reason[0])
        shape = self._controls.get(texts)
        if shape is None:
            shape = self._controls[texts] = _ControlShape(self._command_id, *texts)
        fid = self._command_id
        mode, current = out.mode.item(0), out.current.item(0)
        est = out.law_values  # what ControlOutput's attributes read, without their look-up
        gate = est.get('est_mode_gate_open')
        command = shape.command.pack(
            ENCAPSULATION, sec, nanosec, len(fid) + 1, fid, current, current, current, current,
            out.damping_rate.item(0), mode, *shape.trigger)
        status = shape.status.pack(
            ENCAPSULATION, sec, nanosec, len(fid) + 1, fid, mode, *shape.style, *shape.trigger,
            out.failsafe.item(0), *shape.reason,
            out.terrain_severity.item(0), out.gate_open.item(0),
            out.chassis_rate_filtered.item(0), out.boom_rate_to_ground_filtered.item(0),
            current, out.duty_cycle.item(0),
            _u32(out.trigger_count.item(0)), _u32(out.failsafe_count.item(0)),
            _u32(out.messages_received.item(0)), _u32(out.messages_rejected.item(0)),
            _estimate(est.get('est_chassis_roll')), _estimate(est.get('est_chassis_rate')),
            _estimate(est.get('est_boom_angle_to_ground')), _estimate(est.get('est_boom_rate_to_ground')),
            gate is not None and bool(gate[0]))
        return command, status

    def diagnostics(self, level: int, name: str, message: str, hardware_id: str,
                    values: Mapping[str, str], sec: int, nanosec: int) -> bytes:
        """diagnostic_msgs/DiagnosticArray of one status (header frame_id empty)."""
        buf = bytearray(ENCAPSULATION)
        buf += _STAMP.pack(sec, nanosec)
        _put_string(buf, '')
        _put_u32(buf, 1)
        buf.append(level)
        for text in (name, message, hardware_id):
            _put_string(buf, text)
        _put_u32(buf, len(values))
        for key, value in values.items():
            _put_string(buf, key)
            _put_string(buf, value)
        return bytes(buf)


_STAMP = struct.Struct('<iI')


class _ControlShape:
    """The command's and the status's layout for one (style, trigger, fail-safe reason), and
    those texts as CDR strings' (length with the NUL, UTF-8 bytes)."""

    def __init__(self, command_frame: bytes, style: str, trigger: str, reason: str) -> None:
        self.style, self.trigger, self.reason = (
            (len(raw) + 1, raw) for raw in (style.encode(), trigger.encode(), reason.encode()))
        n = len(command_frame)
        self.command = (_Layout().header(n).f64(4).f64().u8().string(len(self.trigger[1]))
                        .compile())
        self.status = (_Layout().header(n).u8().string(len(self.style[1]))
                       .string(len(self.trigger[1])).flag().string(len(self.reason[1])).f64()
                       .flag().f64(4).u32(4).f64(4).flag().compile())


def _put_u32(buf: bytearray, n: int) -> None:
    buf += bytes(-(len(buf) - len(ENCAPSULATION)) % 4)
    buf += n.to_bytes(4, 'little')


def _put_string(buf: bytearray, text: str) -> None:
    raw = text.encode()
    _put_u32(buf, len(raw) + 1)
    buf += raw
    buf.append(0)


def _u32(x: int) -> int:
    return min(max(x, 0), _U32_MAX)


def _estimate(values: Any) -> float:
    return math.nan if values is None else float(values[0])
