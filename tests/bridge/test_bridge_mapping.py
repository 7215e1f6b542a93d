"""Malformed DBC or mapping files: refused with the file, message and signal named."""
from __future__ import annotations

import math
from pathlib import Path

import can
import numpy as np
import pytest
import yaml

from boom_roll_bridge.codec import Codec
from boom_roll_bridge.errors import BridgeConfigError
from boom_roll_bridge.mapping import load_bridge_config
from boom_roll_common.samples import ChassisSource

REPO = Path(__file__).resolve().parents[2]
FILES = Path(__file__).resolve().parent / 'files'
BRIDGE_YAML = REPO / 'config' / 'bridge.yaml'


@pytest.mark.parametrize('dbc, match', [
    ('overlapping_signals.dbc', r'overlapping_signals\.dbc: malformed DBC.*RollAngle and '
                                r'PitchAngle are overlapping in message SSI'),
    ('signal_outside_frame.dbc', r'signal_outside_frame\.dbc: malformed DBC.*HeightR2 does not '
                                 r'fit in message USH'),
    ('syntax_error.dbc', r'syntax_error\.dbc: malformed DBC.*line 28'),
    ('missing.dbc', r'missing\.dbc: DBC file not found'),
])
def test_malformed_dbc_refused(dbc, match):
    with pytest.raises(BridgeConfigError, match=match):
        load_bridge_config(BRIDGE_YAML, FILES / dbc)


def edited(tmp_path: Path, edit) -> Path:
    data = yaml.safe_load(BRIDGE_YAML.read_text())
    data['dbc'] = str(REPO / 'config' / 'boom_roll.dbc')
    edit(data)
    path = tmp_path / 'bad_bridge.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def _set(*keys_value):
    *keys, value = keys_value

    def edit(data):
        node = data
        for key in keys[:-1]:
            node = node[key]
        if value is _DELETE:
            del node[keys[-1]]
        else:
            node[keys[-1]] = value
    return edit


_DELETE = object()

CASES = [
    (_set('chassis', 'fields', 'roll', 'signal', 'RollAngel'),
     r'chassis\.fields\.roll\.signal: signal RollAngel not in message SSI of .*boom_roll\.dbc'),
    (_set('chassis', 'fields', 'roll', 'message', 'SSI2'),
     r'chassis\.fields\.roll\.message: message SSI2 not in .*boom_roll\.dbc'),
    (_set('chassis', 'fields', 'roll', 'unit', 'rad'),
     r"chassis\.fields\.roll\.unit: unit 'rad' differs from the DBC unit 'deg' of SSI\.RollAngle"),
    (_set('boom', 'fields', 'roll', 'unit', 'furlong'),
     r"boom\.fields\.roll\.unit: unit 'furlong' of BRP\.BoomRollAngle unknown"),
    (_set('chassis', 'fields', 'rol', {'message': 'SSI', 'signal': 'RollAngle', 'unit': 'deg'}),
     r'chassis\.fields\.rol: unknown field; allowed: roll, roll_rate'),
    (_set('chassis', 'fields', 'roll', _DELETE), r'chassis\.fields\.roll: missing'),
    (_set('chassis', 'publish_on', 'USH'), r'chassis\.publish_on: message USH feeds none'),
    (_set('chassis', 'valid', 'valid', ['roll', 'heading']), r"chassis\.valid\.valid: must list "
     r"mapped fields"),
    (_set('heights', 'sensors', 1, 'signal', 'HeightL9'),
     r'heights\.sensors\[1\]\.signal: signal HeightL9 not in message USH'),
    (_set('heights', 'sensors', 1, 'name', 'L2'), r'heights\.sensors: sensor names must be unique'),
    (_set('command', 'currents', 2, 'signal', 'Mode'),
     r'command\.currents: signal DCMD\.Mode cannot hold max_current_a 2\.0 A'),
    (_set('command', 'counter', 'Counter'), r'command\.counter: signal Counter not in message DCMD'),
    (_set('command', 'checksum', 'signal', 'Mode'),
     r'command\.checksum\.signal: signal DCMD\.Mode must be one whole byte'),
    (_set('command', 'checksum', 'algorithm', 'md5'), r"command\.checksum\.algorithm: 'md5' not one"),
    (_set('command', 'timeout_s', -1), r'command\.timeout_s: must be a number in \[0\.01, 10\.0\]'),
    (_set('command', 'currents', [{'signal': 'CurrentLeftOuter', 'unit': 'mA'}]),
     r'command\.currents: must list 4 signals'),
    (_set('bus', 'receive_filters', 'some'), r'bus\.receive_filters: must be auto or none'),
    (_set('bus', 'receive_queue_size', 0), r'bus\.receive_queue_size: must be a number in \[1'),
    (_set('chassis', 'source', 'radar'), r"chassis\.source: 'RADAR' not one of UNKNOWN, GPS, IMU"),
    (_set('bogus', 1), r'bogus: unknown key'),
]


@pytest.mark.parametrize('edit, match', CASES)
def test_malformed_mapping_refused_naming_file_message_signal(tmp_path, edit, match):
    path = edited(tmp_path, edit)
    with pytest.raises(BridgeConfigError, match=r'bad_bridge\.yaml: ' + match):
        load_bridge_config(path)


def test_non_utf8_mapping_refused(tmp_path):
    path = tmp_path / 'binary.yaml'
    path.write_bytes(b'\x89PNG\r\n')
    with pytest.raises(BridgeConfigError, match=r'binary\.yaml: not a UTF-8 text file \(byte 0\)'):
        load_bridge_config(path)


def test_malformed_yaml_refused(tmp_path):
    path = tmp_path / 'broken.yaml'
    path.write_text('chassis: [unclosed\n')
    with pytest.raises(BridgeConfigError, match=r'broken\.yaml: malformed YAML'):
        load_bridge_config(path)


def test_another_sprayer_is_configuration_only():
    config, db = load_bridge_config(FILES / 'other_sprayer.yaml')
    codec = Codec(config, db)
    imu = db.get_message_by_name('ImuAttitude').encode({'Roll': 0.02, 'RollRate': 0.1, 'Speed': 4})
    out = codec.decode(can.Message(arbitration_id=256, data=imu, is_extended_id=False))
    assert out.source is ChassisSource.IMU and out.roll == pytest.approx(0.02)
    assert out.roll_rate == pytest.approx(-0.1), 'sign: -1 in the mapping'
    assert math.isnan(out.pitch), 'unmapped: NaN'
    boom = db.get_message_by_name('BoomSensors').encode(
        {'BoomAngle': 1.5, 'CylL': 300, 'CylR': 310, 'HeightLeft': 80, 'HeightRight': 255})
    samples = codec.decode_all(can.Message(arbitration_id=512, data=boom, is_extended_id=False))
    assert [type(s).__name__ for s in samples] == ['BoomSample', 'HeightsSample']
    assert samples[0].roll == pytest.approx(math.radians(1.5))
    np.testing.assert_array_equal(samples[1].valid, [True, False])
    assert samples[1].heights[0] == pytest.approx(0.8)
    frame = codec.encode_command(codec_command())
    assert frame.arbitration_id == 768 and not frame.is_extended_id
    assert sum(frame.data[:7]) & 0xFF == frame.data[7]


def codec_command():
    from boom_roll_common.samples import DamperCommandSample, DamperMode

    return DamperCommandSample(stamp=0.0, currents=np.array([3.0, 1.0, 0.0, 0.5]),
                               damping_rate=0.0, mode=DamperMode.DEFAULT, trigger='')


def _with_heights(tmp_path, **changes):
    import yaml

    config = yaml.safe_load(BRIDGE_YAML.read_text())
    config['dbc'] = str((BRIDGE_YAML.parent / config['dbc']).resolve())
    for key, value in changes.items():
        if key == 'sensor0':
            config['heights']['sensors'][0].update(value)
        elif value is None:
            config['heights'].pop(key, None)
        else:
            config['heights'][key] = value
    path = tmp_path / 'bridge.yaml'
    path.write_text(yaml.safe_dump(config))
    return path


def test_range_limits_come_from_the_sensor_range_not_the_dbc_scale(tmp_path):
    from boom_roll_bridge.mapping import load_bridge_config
    from boom_roll_bridge.ros_out import range_templates

    config, db = load_bridge_config(BRIDGE_YAML)
    assert {(t.min_range, t.max_range) for _, t in range_templates(config, db, 0.35)} == {(0.25, 2.5)}
    path = _with_heights(tmp_path, sensor0={'range_m': [0.3, 6.0]})
    config, db = load_bridge_config(path)
    limits = {name: (t.min_range, t.max_range) for name, t in range_templates(config, db, 0.35)}
    assert limits['L2'] == pytest.approx((0.3, 6.0)) and limits['R2'] == pytest.approx((0.25, 2.5))
    config, db = load_bridge_config(_with_heights(tmp_path, sensor_range_m=None))
    assert [t.max_range for _, t in range_templates(config, db, 0.35)] == pytest.approx([64.255] * 4)


@pytest.mark.parametrize('value', [[2.5, 0.25], [0.1], 'far', [0.0, float('nan')], [-1.0, 2.0]])
def test_a_bad_sensor_range_is_refused_naming_the_key(tmp_path, value):
    from boom_roll_bridge.mapping import load_bridge_config

    with pytest.raises(BridgeConfigError, match=r'heights\.sensor_range_m: must be \[min, max\] in metres'):
        load_bridge_config(_with_heights(tmp_path, sensor_range_m=value))
