"""The bridge's ROS parameters, one `ParamSpec` each (boom_roll_common.param_specs), and the
``--help`` text made from them. No rclpy here: boom_roll_common.node_params declares them.
The J1939 parameters, whose defaults come from the mapping file, are in j1939_params."""
from __future__ import annotations

from boom_roll_common.param_specs import ParamSpec

FRAME_PARAMETERS = ('chassis_frame_id', 'boom_frame_id')
TRANSPORTS = ('bus', 'topics')


def _ro(name: str, type_: type, default: object, description: str, lo: float | None = None,
        hi: float | None = None, unit: str = '', choices: tuple[str, ...] = ()) -> ParamSpec:
    return ParamSpec(name, type_, default, lo, hi, unit, description, choices, read_only=True)


PARAMETERS: tuple[ParamSpec, ...] = (
    _ro('config_file', str, '', 'mapping file (bridge.yaml); empty: '
        'share/boom_roll_bridge/config/bridge.yaml'),
    _ro('dbc_file', str, '', 'DBC file; empty: the one the mapping file names'),
    _ro('transport', str, 'bus', 'where live frames come from and go to: bus (open the CAN '
        'interface below), topics (can_msgs/Frame on from_can_bus / to_can_bus, behind '
        'ros2_socketcan\'s receiver and sender nodes; same codec, timeout and TX whitelist)',
        choices=TRANSPORTS),
    _ro('interface', str, '', 'python-can interface (socketcan, virtual, pcan, ...); empty: '
        'the mapping file\'s'),
    _ro('channel', str, '', 'CAN channel (can0, ...); empty: the mapping file\'s'),
    _ro('bitrate', int, 0, 'bit/s for interfaces that set it; 0: the mapping file\'s', 0, 8_000_000),
    _ro('replay_file', str, '', 'CAN log (.asc .blf .log .trc .csv) or rosbag2 bag (directory, '
        '.mcap, .db3: its can/rx frames) to replay instead of a bus; empty: live bus'),
    _ro('replay_topic', str, '', 'a bag\'s can_msgs/Frame topic to replay; empty: its one can/rx '
        '(any namespace)'),
    _ro('replay_rate', float, 1.0, 'replay speed: 1.0 recorded timing, 2.0 twice as fast, 0.0 '
        'as fast as possible (a double: write 0.0, not 0)', 0.0, 1000.0),
    _ro('log_file', str, '', 'write every received and transmitted frame to this CAN log; '
        'empty: no log'),
    _ro('command_rate', float, 0.0, 'command frame rate; 0.0: the mapping file\'s (50 Hz)',
        0.0, 1000.0, 'Hz'),
    _ro('command_timeout', float, 0.0, 'without a fresh damper/command this long, 0 A is sent; '
        'also the oldest command stamp forwarded; 0.0: the mapping file\'s (0.2 s)', 0.0, 10.0, 's'),
    _ro('chassis_frame_id', str, 'base_link', 'header.frame_id of chassis/state (REP 105)'),
    _ro('boom_frame_id', str, 'boom_link', 'header.frame_id of boom/state and boom/heights'),
    _ro('publish_range', bool, False, 'also publish sensor_msgs/Range per ultrasonic sensor on '
        'boom/range/<name> (frame <name>_link), for RViz/Foxglove'),
    _ro('range_field_of_view', float, 0.35, 'Range.field_of_view of the ultrasonic sensors',
        0.0, 3.14159, 'rad'),
    _ro('publish_raw_frames', bool, True, 'publish every frame received on can/rx and every '
        'frame sent on can/tx (can_msgs/Frame, stamped with the frame time, frame_id the '
        'channel)'),
)
SPECS = {spec.name: spec for spec in PARAMETERS}
