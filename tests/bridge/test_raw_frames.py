"""python-can frames <-> can_msgs/Frame fields (boom_roll_bridge.raw_frames), no ROS: round
trips of every kind of classic frame, and the refusals that make a corrupt bag message a
counted bad message instead of a wrong frame."""
from __future__ import annotations

from types import SimpleNamespace

import can
import pytest
from hypothesis import given
from hypothesis import strategies as st

from boom_roll_bridge.raw_frames import DATA_BYTES, FrameError, from_frame, to_fields


def as_msg(fields, **changes):
    """A can_msgs/Frame-like object (what rosbags deserializes) of `fields`, with `changes`."""
    sec, nanosec = fields.stamp
    values = {'header': SimpleNamespace(stamp=SimpleNamespace(sec=sec, nanosec=nanosec),
                                        frame_id=fields.frame_id), **fields.as_kwargs()}
    values.update(changes)
    return SimpleNamespace(**values)


frames = st.builds(
    lambda extended, ident, rtr, payload, t: can.Message(
        timestamp=t, arbitration_id=ident if extended else ident & 0x7FF, is_extended_id=extended,
        is_remote_frame=rtr, data=b'' if rtr else payload, dlc=len(payload), channel='can0'),
    st.booleans(), st.integers(0, 0x1FFFFFFF), st.booleans(), st.binary(max_size=8),
    st.one_of(st.floats(0, 2**31 - 1, allow_nan=False), st.sampled_from([1.7e9 + 0.123456, 0.0])))


@given(frames)
def test_a_frame_survives_the_round_trip(frame: can.Message) -> None:
    fields = to_fields(frame, 'unused')
    back = from_frame(as_msg(fields))
    assert back.equals(frame, timestamp_delta=None)
    # Exactly the same stamp in ns again: replayed samples carry the stamps of the first run.
    assert to_fields(back, 'unused').stamp == fields.stamp
    assert len(fields.data) == DATA_BYTES and fields.data[:len(frame.data)] == bytes(frame.data)


def test_a_log_near_1_7e9_s_keeps_its_float_stamp_exactly() -> None:
    for k in range(2000):
        t = 1_700_000_000.0 + k * 0.0123457
        frame = can.Message(timestamp=t, arbitration_id=1, data=b'\1')
        assert from_frame(as_msg(to_fields(frame, 'c'))).timestamp == t


def test_frame_id_is_the_frames_channel_else_the_bus_channel() -> None:
    assert to_fields(can.Message(channel='can1'), 'can0').frame_id == 'can1'
    assert to_fields(can.Message(channel=2), 'can0').frame_id == 'can0'  # a log's channel number
    assert to_fields(can.Message(), 'can0').frame_id == 'can0'
    assert from_frame(as_msg(to_fields(can.Message(), 'can3'))).channel == 'can3'


def test_error_and_remote_frames_keep_their_flags() -> None:
    # python-can gives an error frame's class bits without SocketCAN's CAN_ERR_FLAG.
    error = to_fields(can.Message(is_error_frame=True, arbitration_id=0x4, is_extended_id=True,
                                  data=b'\0\0\x04\0\0\0\0\0'), 'can0')
    assert error.is_error and from_frame(as_msg(error)).is_error_frame
    rtr = to_fields(can.Message(arbitration_id=0x123, is_extended_id=False, is_remote_frame=True,
                                dlc=4), 'can0')
    assert (rtr.is_rtr, rtr.dlc, rtr.data) == (True, 4, bytes(8))
    back = from_frame(as_msg(rtr))
    assert back.is_remote_frame and back.dlc == 4 and bytes(back.data) == b''


def test_a_can_fd_frame_is_refused_by_name() -> None:
    with pytest.raises(FrameError, match=r'frame 0x123: 12 data bytes; can_msgs/Frame holds at most 8'):
        to_fields(can.Message(arbitration_id=0x123, is_fd=True, data=bytes(12)), 'can0')


GOOD = to_fields(can.Message(arbitration_id=0x18FF0A2A, is_extended_id=True, data=b'\1\2\3'), 'can0')


@pytest.mark.parametrize('changes, match', [
    ({'dlc': 9}, r'^dlc 9: allowed 0\.\.8$'),
    ({'dlc': 255}, r'^dlc 255: allowed 0\.\.8$'),
    ({'data': [0] * 7}, r'^data has 7 bytes: can_msgs/Frame\.data has 8$'),
    ({'id': 0x20000000}, r'^id 0x20000000: an extended id is 0\.\.0x1fffffff$'),
    ({'is_extended': False}, r'^id 0x18ff0a2a: a standard id is 0\.\.0x7ff$'),
])
def test_a_frame_no_bus_carries_is_refused_naming_the_field(changes, match) -> None:
    with pytest.raises(FrameError, match=match):
        from_frame(as_msg(GOOD, **changes))


def test_dlc_below_eight_takes_only_its_bytes() -> None:
    frame = from_frame(as_msg(GOOD, data=[1, 2, 3, 9, 9, 9, 9, 9]))
    assert bytes(frame.data) == b'\1\2\3' and frame.dlc == 3


@pytest.mark.parametrize('frame, match', [
    # rclpy publishes these without an error, cast to 32 bits: the bag would hold another value.
    (can.Message(timestamp=2459565876.0, arbitration_id=0x123, is_extended_id=False),
     r"frame 0x123: stamp 2459565876.0 s is outside ROS time's int32 seconds"),
    (can.Message(timestamp=-2.0**31 - 1, arbitration_id=0x123, is_extended_id=False),
     r"outside ROS time's int32 seconds"),
    (can.Message(timestamp=float('nan'), arbitration_id=0x123, is_extended_id=False),
     r'frame 0x123: stamp nan s is not a finite time'),
    (can.Message(arbitration_id=0x800, is_extended_id=False, check=False),
     r'^id 0x800: a standard id is 0\.\.0x7ff$'),
    (can.Message(arbitration_id=0x20000000, is_extended_id=True, check=False),
     r'^id 0x20000000: an extended id is 0\.\.0x1fffffff$'),
])
def test_a_frame_the_message_would_silently_cast_is_refused(frame, match) -> None:
    with pytest.raises(FrameError, match=match):
        to_fields(frame, 'can0')


def test_the_last_second_of_int32_time_is_kept() -> None:
    fields = to_fields(can.Message(timestamp=2.0**31 - 0.5, arbitration_id=0x1), 'can0')
    assert fields.stamp == (2**31 - 1, 500_000_000)
