"""The bridge's pure pipeline: a frame in gives its raw fields and the samples it completes
(the J1939 link sees it first, the log gets it); a command in gives only the whitelisted
command frame; a frame whose content breaks the codec is counted, never raised."""
from __future__ import annotations

import math

import can
import numpy as np
import pytest

from boom_roll_bridge.command import passive_command
from boom_roll_bridge.damper_ecu import EcuCodec
from boom_roll_bridge.pipeline import Pipeline, sample_dispatch
from boom_roll_common.samples import BoomSample, ChassisSample, DamperCommandSample, DamperMode


class Log(can.Listener):
    def __init__(self) -> None:
        self.frames: list[can.Message] = []

    def on_message_received(self, msg: can.Message) -> None:
        self.frames.append(msg)


def boom_frames(codec) -> list[can.Message]:
    return EcuCodec(codec).encode_samples(boom(12.5, 0.02))


def boom(stamp: float, roll: float) -> BoomSample:
    return BoomSample(stamp=stamp, roll=roll, roll_rate=math.nan, left_cylinder_extension=0.3125,
                      left_cylinder_rate=math.nan, right_cylinder_extension=0.2871,
                      right_cylinder_rate=math.nan, roll_valid=True, cylinders_valid=True)


def test_a_frame_gives_raw_fields_and_samples_and_is_logged(codec) -> None:
    log = Log()
    pipe = Pipeline(codec, channel='can0', log=log)
    frames = boom_frames(codec)
    outs = [pipe.receive(frame, publishing=True) for frame in frames]
    samples = [s for out in outs for s in out.samples]
    assert [type(s) for s in samples] == [BoomSample]
    assert samples[0].roll == pytest.approx(0.02, abs=1e-3)
    assert all(o.raw is not None and o.raw.frame_id == 'can0' and o.raw.stamp == (12, 500_000_000) for o in outs)
    assert log.frames == frames and pipe.latest_stamp == 12.5 and all(o.decode_error == '' for o in outs)


def test_inactive_no_raw_fields_but_still_decoded_and_counted(codec) -> None:
    pipe = Pipeline(codec, channel='can0')
    outs = [pipe.receive(frame, publishing=False) for frame in boom_frames(codec)]
    assert all(o.raw is None for o in outs) and sum(len(o.samples) for o in outs) == 1
    assert codec.stats.decoded == len(outs)


def test_a_frame_can_msgs_cannot_hold_is_named_not_raised(codec) -> None:
    out = Pipeline(codec, channel='can0').receive(
        can.Message(arbitration_id=1, is_fd=True, data=bytes(64)), publishing=True)
    assert out.raw is None and out.raw_error


def test_a_codec_failure_is_counted_as_undecodable(codec, monkeypatch) -> None:
    pipe = Pipeline(codec, channel='can0')
    monkeypatch.setattr(codec, 'decode_all', lambda frame: [0][1])
    out = pipe.receive(boom_frames(codec)[0], publishing=True)
    assert out.samples == [] and out.decode_error.startswith('IndexError')
    assert codec.stats.undecodable == 1


def test_only_the_command_frame_goes_out(codec, monkeypatch) -> None:
    pipe = Pipeline(codec, channel='can0')
    frame = pipe.command_frame(passive_command(1.0), now=2.0)
    assert frame is not None and codec.is_command_id(frame.arbitration_id, frame.is_extended_id)
    assert frame.timestamp == 2.0
    monkeypatch.setattr(codec, 'is_command_id', lambda *a: False)  # a codec gone wrong
    assert pipe.command_frame(passive_command(1.0), now=2.0) is None


def test_a_command_the_codec_refuses_raises_bridge_error(codec) -> None:
    from boom_roll_bridge.errors import BridgeError

    bad = DamperCommandSample(stamp=1.0, currents=np.zeros(3), damping_rate=math.nan,
                              mode=DamperMode.FAILSAFE, trigger='')
    with pytest.raises(BridgeError, match='currents must have shape'):
        Pipeline(codec, channel='can0').command_frame(bad, now=1.0)


def test_dispatch_by_sample_type() -> None:
    seen: list[str] = []
    dispatch = sample_dispatch({BoomSample: lambda s: seen.append('boom'),
                                ChassisSample: lambda s: seen.append('chassis')})
    dispatch(boom(0.0, 0.0))
    assert seen == ['boom']
    with pytest.raises(KeyError):
        dispatch(object())
