"""Types come from the installed .msg files; their RIHS01 hashes equal rosidl's own."""
from __future__ import annotations

from pathlib import Path

import pytest
from ament_index_python.packages import get_package_share_directory

from boom_roll_recorder.errors import TypeNotFoundError
from boom_roll_recorder.typestore import (
    DEFAULT_PACKAGES,
    MessageTypes,
    normalize_msgtype,
)
from support.rosidl import installed_type_hash

BOOM_ROLL_TYPES = sorted(
    f'boom_roll_msgs/msg/{p.stem}'
    for p in (Path(get_package_share_directory('boom_roll_msgs')) / 'msg').glob('*.msg')
)


@pytest.fixture(scope='module')
def types() -> MessageTypes:
    return MessageTypes()


def test_every_installed_boom_roll_type_is_registered(types):
    assert len(BOOM_ROLL_TYPES) >= 6
    assert set(BOOM_ROLL_TYPES) <= set(types.names)


@pytest.mark.parametrize('msgtype', BOOM_ROLL_TYPES)
def test_boom_roll_hash_matches_generated_interface(types, msgtype):
    assert types.definition(msgtype).rihs01 == installed_type_hash(msgtype)


@pytest.mark.parametrize('package', DEFAULT_PACKAGES[1:])
def test_dependency_package_hashes_match_generated_interfaces(types, package):
    names = [n for n in types.names if n.startswith(f'{package}/')]
    assert names
    assert {n: types.definition(n).rihs01 for n in names} == {
        n: installed_type_hash(n) for n in names
    }


# The hash of upstream's can_msgs/msg/Frame (ros_canopen, ros2_socketcan's type) in ROS 2
# Jazzy, the value that graphs and bags with ros-jazzy-can-msgs carry. If ours differs, the
# workspace's can_msgs no longer stands in for upstream's (src/can_msgs/README.md).
UPSTREAM_FRAME_RIHS01 = 'RIHS01_0cdc7d15657573ee6ff151e5cc1943888301e370d957e2c077a154f4755fd976'


def test_raw_can_frames_are_registered_with_upstreams_hash(types):
    assert 'can_msgs/msg/Frame' in types
    definition = types.definition('can_msgs/msg/Frame')
    assert definition.rihs01 == installed_type_hash('can_msgs/msg/Frame') == UPSTREAM_FRAME_RIHS01
    assert definition.has_header  # --stamp header logs a frame at its bus time


def test_char_fields_hash_as_rosidl_uint8(types):
    # rosbags' .msg parser keeps 'char'; rosidl maps it to uint8 and hashes that.
    assert types.typestore.fielddefs['std_msgs/msg/Char'][1][0][1][1][0] == 'uint8'
    assert types.definition('std_msgs/msg/Char').rihs01 == installed_type_hash('std_msgs/msg/Char')


def test_type_of_another_package_is_loaded_with_its_dependencies():
    types = MessageTypes(())
    assert 'sensor_msgs/msg/Imu' not in types
    types.add('sensor_msgs/Imu')
    assert {'sensor_msgs/msg/Imu', 'std_msgs/msg/Header', 'geometry_msgs/msg/Quaternion',
            'builtin_interfaces/msg/Time'} <= set(types.names)
    assert types.definition('sensor_msgs/msg/Imu').rihs01 == installed_type_hash('sensor_msgs/msg/Imu')


def test_definition_text_carries_dependencies_in_rosbag2_layout(types):
    definition = types.definition('boom_roll_msgs/msg/DamperCommand')
    own = definition.msgdef.split('=' * 80)[0]
    assert 'std_msgs/Header header\nfloat64[4] currents\nfloat64 damping_rate\n' in own
    assert '\nMSG: std_msgs/Header\n' in definition.msgdef
    assert '\nMSG: builtin_interfaces/Time\n' in definition.msgdef
    assert 'uint8 MODE_FAILSAFE=4' in definition.msgdef


@pytest.mark.parametrize(
    ('msgtype', 'has_header'),
    [('boom_roll_msgs/msg/ChassisState', True), ('std_msgs/msg/Float64', False),
     ('rosgraph_msgs/msg/Clock', False), ('diagnostic_msgs/msg/DiagnosticArray', True)],
)
def test_header_detection(types, msgtype, has_header):
    assert types.definition(msgtype).has_header is has_header


@pytest.mark.parametrize(
    ('msgtype', 'match'),
    [
        ('no_such_pkg/msg/Thing', "package 'no_such_pkg' is not in the ament index"),
        ('std_msgs/msg/NoSuchType', r'std_msgs/msg/NoSuchType.*NoSuchType\.msg does not exist'),
        ('example_interfaces/srv/AddTwoInts', r'expected <package>/msg/<Type>'),
        ('Float64', r'expected <package>/msg/<Type>'),
    ],
)
def test_unknown_types_name_the_type(msgtype, match):
    with pytest.raises(TypeNotFoundError, match=match):
        MessageTypes(()).add(msgtype)


def test_unknown_package_is_refused():
    with pytest.raises(TypeNotFoundError, match="interface package 'nope_msgs' is not in"):
        MessageTypes(('nope_msgs',))


@pytest.mark.parametrize(
    ('name', 'normal'),
    [('std_msgs/Float64', 'std_msgs/msg/Float64'), ('std_msgs/msg/Float64', 'std_msgs/msg/Float64')],
)
def test_normalize_msgtype(name, normal):
    assert normalize_msgtype(name) == normal
