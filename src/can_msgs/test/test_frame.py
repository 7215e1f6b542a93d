"""CTest of can_msgs (`colcon test`): the generated Frame is upstream's can_msgs/msg/Frame field
for field, and its RIHS01 type hash is upstream's, so bags and graphs mix with ros2_socketcan's."""
from __future__ import annotations

import json
from pathlib import Path

# Upstream (ros_canopen's can_msgs, as ros-jazzy-can-msgs ships it): the fields in order, and
# the type hash rosidl computes from them.
UPSTREAM_FIELDS = {'header': 'std_msgs/Header', 'id': 'uint32', 'is_rtr': 'boolean',
                   'is_extended': 'boolean', 'is_error': 'boolean', 'dlc': 'uint8',
                   'data': 'uint8[8]'}
UPSTREAM_HASH = 'RIHS01_0cdc7d15657573ee6ff151e5cc1943888301e370d957e2c077a154f4755fd976'


def test_the_generated_frame_has_upstreams_fields() -> None:
    from can_msgs.msg import Frame

    assert Frame.get_fields_and_field_types() == UPSTREAM_FIELDS
    Frame.__class__.__import_type_support__()  # loads the C extension a publisher would need
    assert Frame._TYPE_SUPPORT is not None


def test_the_generated_type_hash_is_upstreams() -> None:
    from ament_index_python.packages import get_package_share_directory

    description = Path(get_package_share_directory('can_msgs')) / 'msg' / 'Frame.json'
    hashes = json.loads(description.read_text())['type_hashes']
    assert [h['hash_string'] for h in hashes if h['type_name'] == 'can_msgs/msg/Frame'] == [UPSTREAM_HASH]
