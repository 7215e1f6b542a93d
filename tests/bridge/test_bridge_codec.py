"""The codec against the repo's DBC and mapping: round trips, bad frames, special values."""
from __future__ import annotations

import math

import can
import numpy as np
import pytest

from boom_roll_bridge.codec import crc8_sae_j1850, j1939_key
from boom_roll_bridge.errors import BridgeError
from boom_roll_common.samples import (
    BoomSample,
    ChassisSample,
    ChassisSource,
    DamperCommandSample,
    DamperMode,
    HeightsSample,
)

DEG = math.pi / 180.0
NAMES = ('L2', 'L1', 'R1', 'R2')


def chassis(stamp=10.0, roll=2.5 * DEG, valid=True, **kw) -> ChassisSample:
    values = dict(roll_rate=-1.25 * DEG, pitch=0.8 * DEG, yaw_rate=3.0 * DEG, speed=5.36)
    values.update(kw)
    return ChassisSample(stamp=stamp, roll=roll, source=ChassisSource.GPS, valid=valid, **values)


def boom(stamp=10.0, roll=-1.1 * DEG) -> BoomSample:
    return BoomSample(stamp=stamp, roll=roll, roll_rate=math.nan, left_cylinder_extension=0.3125,
                      left_cylinder_rate=math.nan, right_cylinder_extension=0.2871,
                      right_cylinder_rate=math.nan, roll_valid=True, cylinders_valid=True)


def heights(stamp=10.0, values=(1.02, 0.95, 1.10, 0.87), valid=(True,) * 4) -> HeightsSample:
    return HeightsSample(stamp=stamp, names=NAMES, positions=np.array([14.0, 7.0, -7.0, -14.0]),
                         heights=np.array(values), valid=np.array(valid), target_height=1.0)


def command(currents=(0.5, 1.0, 1.5, 2.0), mode=DamperMode.TRIGGERED) -> DamperCommandSample:
    return DamperCommandSample(stamp=3.0, currents=np.array(currents, dtype=float),
                               damping_rate=64e3, mode=mode, trigger='style5')


def decode_all(codec, frames):
    out = [codec.decode(f) for f in frames]
    assert all(s is None for s in out[:-1]), 'only the completing message publishes'
    return out[-1]


# Resolution of each field on the wire (DBC scale, in SI): the round trip error bound.
@pytest.mark.parametrize('field, resolution', [
    ('roll', 0.002 * DEG), ('pitch', 0.002 * DEG), ('roll_rate', DEG / 128),
    ('yaw_rate', DEG / 128), ('speed', 1 / 256 / 3.6)])
def test_chassis_round_trip(codec, sim_codec, field, resolution):
    sample = chassis()
    out = decode_all(codec, sim_codec.encode_samples(sample))
    assert isinstance(out, ChassisSample)
    assert out.stamp == sample.stamp and out.valid and out.source is ChassisSource.GPS
    assert getattr(out, field) == pytest.approx(getattr(sample, field), abs=resolution / 2 + 1e-12)


@pytest.mark.parametrize('field, resolution', [
    ('roll', 0.001 * DEG), ('left_cylinder_extension', 1e-4), ('right_cylinder_extension', 1e-4)])
def test_boom_round_trip(codec, sim_codec, field, resolution):
    out = decode_all(codec, sim_codec.encode_samples(boom()))
    assert isinstance(out, BoomSample) and out.roll_valid and out.cylinders_valid
    assert getattr(out, field) == pytest.approx(getattr(boom(), field), abs=resolution / 2 + 1e-12)
    assert math.isnan(out.roll_rate) and math.isnan(out.left_cylinder_rate)  # not on this bus


def test_heights_round_trip(codec, sim_codec):
    out = decode_all(codec, sim_codec.encode_samples(heights()))
    assert isinstance(out, HeightsSample)
    assert out.names == NAMES and out.valid.all() and out.target_height == 1.0
    np.testing.assert_allclose(out.heights, heights().heights, atol=0.0005)
    np.testing.assert_array_equal(out.positions, [14.0, 7.0, -7.0, -14.0])


def test_command_round_trip(codec, sim_codec):
    out = sim_codec.decode_command(codec.encode_command(command()))
    assert out is not None and out.mode is DamperMode.TRIGGERED
    np.testing.assert_allclose(out.currents, [0.5, 1.0, 1.5, 2.0], atol=0.0005)


def test_other_fields_come_from_latest_frames_until_stale(codec, sim_codec):
    ari, ccvs, ssi = sim_codec.encode_samples(chassis(stamp=1.0))
    for f in (ari, ccvs):
        assert codec.decode(f) is None
    fresh = codec.decode(ssi)
    ssi.timestamp = 1.0 + codec.config.chassis.max_age_s + 0.01
    stale = codec.decode(ssi)
    assert math.isfinite(fresh.roll_rate) and math.isfinite(fresh.speed)
    assert math.isnan(stale.roll_rate) and math.isnan(stale.speed) and math.isnan(stale.yaw_rate)
    assert stale.valid, 'validity is roll and pitch only (the mapping file)'


def test_unknown_id_ignored_and_counted(codec):
    frames = [can.Message(arbitration_id=0x123, data=bytes(8), is_extended_id=False),
              can.Message(arbitration_id=0x18FEEE00, data=bytes(8), is_extended_id=True)]
    assert [codec.decode(f) for f in frames] == [None, None]
    assert codec.stats.unknown_id == 2 and codec.stats.decoded == 0


@pytest.mark.parametrize('length', [0, 1, 7])
def test_wrong_length_counted(codec, sim_codec, length):
    frame = sim_codec.encode_samples(chassis())[-1]
    short = can.Message(arbitration_id=frame.arbitration_id, data=frame.data[:length],
                        is_extended_id=True)
    assert codec.decode(short) is None
    assert codec.stats.wrong_length == 1 and codec.stats.decoded == 0


def test_error_and_remote_frames_ignored(codec):
    frames = [can.Message(arbitration_id=0x40, is_error_frame=True, data=bytes(8)),
              can.Message(arbitration_id=0x0CF01380, is_extended_id=True, is_remote_frame=True)]
    assert [codec.decode(f) for f in frames] == [None, None]
    assert codec.stats.ignored == 2


def ssi_frame(pitch_raw: int, roll_raw: int, sa: int = 0x80, stamp: float = 5.0) -> can.Message:
    data = pitch_raw.to_bytes(2, 'little') + roll_raw.to_bytes(2, 'little') + b'\xff' * 4
    return can.Message(arbitration_id=0x0CF01300 | sa, data=data, is_extended_id=True,
                       timestamp=stamp)


@pytest.mark.parametrize('raw, why', [
    (0xFFFF, 'not available'), (0xFF00, 'not available range'), (0xFE00, 'error'),
    (0xFEFF, 'error range'), (0xFB00, 'parameter specific'), (0xFC10, 'reserved')])
def test_j1939_special_raw_values_are_nan_and_invalid(codec, raw, why):
    out = codec.decode(ssi_frame(32000, raw))
    assert math.isnan(out.roll) and not out.valid, why
    assert out.pitch == pytest.approx(0.0, abs=1e-9)
    assert codec.stats.special_values >= 1


def test_valid_raw_at_top_of_range_is_a_value(codec):
    out = codec.decode(ssi_frame(32000, 0xFAFF))
    assert out.valid and out.roll == pytest.approx(64.51 * DEG)


@pytest.mark.parametrize('raw, expected, why', [
    (0xFB00, math.inf, 'OutOfRange: no echo'), (0xFB01, -math.inf, 'TooClose: below min range'),
    (0xFE00, math.nan, 'Error'), (0xFFFF, math.nan, 'NotAvailable'),
    (0xFB02, math.nan, 'other parameter specific'), (0xFC00, math.nan, 'reserved')])
def test_ultrasonic_special_raws_decode_as_rep117_never_a_height(codec, raw, expected, why):
    data = (1000).to_bytes(2, 'little') + raw.to_bytes(2, 'little') + bytes(4)
    out = codec.decode(can.Message(arbitration_id=0x18FF3052, data=data, is_extended_id=True))
    assert out.heights[0] == pytest.approx(1.0) and out.valid[0]
    assert not out.valid[1], why
    if math.isnan(expected):
        assert math.isnan(out.heights[1]), why
    else:
        assert out.heights[1] == expected, why
    assert codec.stats.special_values == 1


@pytest.mark.parametrize('height, valid, raw, back', [
    (math.inf, False, 0xFB00, math.inf), (-math.inf, False, 0xFB01, -math.inf),
    (math.nan, False, 0xFE00, math.nan), (1.5, False, 0xFE00, math.nan),
    (math.inf, True, 0xFB00, math.inf), (1.5, True, 1500, 1.5)])
def test_sim_side_encodes_rep117_heights_as_the_dbc_codes_and_back(codec, sim_codec, height, valid,
                                                                   raw, back):
    frame = sim_codec.encode_samples(heights(values=(1.0, height, 1.0, 2.0),
                                             valid=(True, valid, True, True)))[0]
    assert int.from_bytes(frame.data[2:4], 'little') == raw
    out = codec.decode(frame)
    assert out.valid[1] == math.isfinite(back)
    if math.isnan(back):
        assert math.isnan(out.heights[1]), 'a flagged-invalid height is not sent as a height'
    else:
        assert out.heights[1] == pytest.approx(back)
    np.testing.assert_array_equal(out.valid[[0, 2, 3]], [True, True, True])


def test_invalid_chassis_sample_goes_out_as_error(codec, sim_codec):
    out = decode_all(codec, sim_codec.encode_samples(chassis(valid=False)))
    assert not out.valid and math.isnan(out.roll) and math.isnan(out.pitch)


@pytest.mark.parametrize('sa, priority', [(0x80, 3), (0xE2, 3), (0x00, 6), (0xFE, 7)])
def test_j1939_other_source_address_and_priority_decode_by_pgn(codec, sa, priority):
    frame = ssi_frame(32000, 32500, sa=sa)
    frame.arbitration_id = (frame.arbitration_id & ~(0x7 << 26)) | (priority << 26)
    out = codec.decode(frame)
    assert isinstance(out, ChassisSample) and out.roll == pytest.approx(1.0 * DEG)


def test_pgn_matching_can_be_switched_off(sim_codec):
    import dataclasses

    from boom_roll_bridge.codec import Codec

    exact = Codec(dataclasses.replace(sim_codec.config, match_j1939_by_pgn=False),
                  __import__('cantools').database.load_file(str(sim_codec.config.dbc_path)))
    assert exact.decode(ssi_frame(32000, 32500, sa=0xE2)) is None
    assert exact.stats.unknown_id == 1
    assert exact.decode(ssi_frame(32000, 32500, sa=0x80)) is not None


def test_stamp_is_the_frame_timestamp(codec):
    assert codec.decode(ssi_frame(32000, 32000, stamp=1234.5678)).stamp == 1234.5678


@pytest.mark.parametrize('amps, expected_ma', [
    ((-0.5, 0.0, 2.0, 2.5), (0, 0, 2000, 2000)),
    ((math.nan, 0.0005, 1.2344, 1e9), (0, 0, 1234, 2000)),
    ((0.25, 0.75, 1.0, 1.999), (250, 750, 1000, 1999))])
def test_command_currents_clamped_to_0_2000_ma(codec, amps, expected_ma):
    frame = codec.encode_command(command(amps))
    raws = codec.config  # for the signal names
    decoded = __import__('cantools').database.load_file(str(raws.dbc_path)).decode_message(
        frame.arbitration_id, frame.data, decode_choices=False)
    got = [decoded[r.signal] for r in raws.command.currents]
    assert got == list(expected_ma)


def test_command_counter_increments_and_wraps(codec):
    counters = [codec.encode_command(command()).data[6] >> 4 for _ in range(20)]
    assert counters == [i % 16 for i in range(20)]


def test_command_checksum_verifies_and_corruption_is_rejected(codec, sim_codec):
    frame = codec.encode_command(command())
    assert crc8_sae_j1850(bytes(frame.data[:7])) == frame.data[7]
    for bit in range(56):  # every single-bit error in the payload is caught
        bad = can.Message(arbitration_id=frame.arbitration_id, is_extended_id=True,
                          data=bytearray(frame.data))
        bad.data[bit // 8] ^= 1 << (bit % 8)
        assert sim_codec.decode_command(bad) is None
    assert sim_codec.stats.commands_rejected_checksum == 56
    assert sim_codec.decode_command(frame) is not None


def test_frozen_counter_rejected_gap_counted(codec, sim_codec):
    f0, f1, f2, f3 = (codec.encode_command(command()) for _ in range(4))
    assert sim_codec.decode_command(f0) is not None
    assert sim_codec.decode_command(f0) is None  # the same frame again: a frozen sender
    assert sim_codec.stats.commands_rejected_counter == 1
    assert sim_codec.decode_command(f3) is not None  # f1, f2 lost
    assert sim_codec.stats.command_counter_gaps == 1


def test_crc8_sae_j1850_check_value():
    # The catalogued check value of CRC-8/SAE-J1850 over "123456789".
    assert crc8_sae_j1850(b'123456789') == 0x4B


def test_command_of_wrong_shape_raises(codec):
    with pytest.raises(BridgeError, match=r'currents must have shape \(4,\), got \(2, 4\)'):
        codec.encode_command(command(np.ones((2, 4))))


def test_batch_sample_cannot_be_sent_as_frames(sim_codec):
    with pytest.raises(BridgeError, match='roll must be one case'):
        sim_codec.encode_samples(chassis(roll=np.zeros(3)))


def test_receive_filters_match_only_mapped_messages(codec):
    filters = codec.receive_filters()
    def passes(arb_id):
        return any((f['can_id'] ^ arb_id) & f['can_mask'] == 0 for f in filters)
    assert passes(0x0CF013E2) and passes(0x18FF3052)
    assert not passes(0x0CEF5327), 'the bridge does not listen to its own command'
    assert not passes(0x18FEEE00)
    assert j1939_key(0x0CF01380) == j1939_key(0x18F013E2)
