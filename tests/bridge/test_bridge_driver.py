"""BridgeNode as a ROS 2 driver: relative names under a namespace, frame ids, the latest command
only (depth 1), stale commands not sent, optional sensor_msgs/Range output, qos_overrides and
one-line parameter refusals. Frames are fed with BridgeNode.feed and read off a watcher bus."""
from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import Any

import can
import cantools
import pytest

from boom_roll_bridge.errors import BridgeConfigError
from boom_roll_common.samples import DamperMode
from support.refused_nodes import Refusal, Refusals, refuse_in_a_process
from support.ros import subprocess_env

REPO = Path(__file__).resolve().parents[2]
BRIDGE_YAML = REPO / 'config' / 'bridge.yaml'
# Other test processes on this machine may share the domain: a namespace of our own keeps their
# damper/command out of the command tests (what namespaces are for).
OWN_NS = f'/bridge_test_{os.getpid()}'
DB = cantools.database.load_file(str(REPO / 'config' / 'boom_roll.dbc'))
NOT_AVAILABLE = 0xFFFF


class Rig:
    def __init__(self, context: Any, channel: str, ns: str = OWN_NS, **params: Any) -> None:
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.parameter import Parameter

        from boom_roll_bridge.node import BridgeNode
        from boom_roll_msgs.msg import BoomHeights, ChassisState, DamperCommand
        values = {'config_file': str(BRIDGE_YAML), 'interface': 'virtual', 'channel': channel, **params}
        self.watcher = can.Bus(interface='virtual', channel=channel)
        self.bridge = BridgeNode(context=context, namespace=ns, start_parameter_services=False,
                                 parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
        self.probe = Node('probe', namespace=ns, context=context, start_parameter_services=False)
        self.chassis: list[Any] = []
        self.heights: list[Any] = []
        self.probe.create_subscription(ChassisState, 'chassis/state', self.chassis.append, 50)
        self.probe.create_subscription(BoomHeights, 'boom/heights', self.heights.append, 50)
        self.cmd_pub = self.probe.create_publisher(DamperCommand, 'damper/command', 10)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.bridge)
        self.executor.add_node(self.probe)
        self.frames: list[dict] = []

    def command_frames(self) -> list[dict]:
        cmd_id = DB.get_message_by_name('DCMD').frame_id
        while (f := self.watcher.recv(0.0)) is not None:
            if f.arbitration_id == cmd_id:
                self.frames.append(DB.decode_message(cmd_id, f.data, decode_choices=False))
        return self.frames

    def command(self, current: float, age_s: float = 0.0) -> Any:
        from boom_roll_msgs.msg import DamperCommand
        msg = DamperCommand(currents=[current] * 4, damping_rate=64e3, mode=int(DamperMode.TRIGGERED),
                            trigger='style5')
        now_ns = self.bridge.get_clock().now().nanoseconds - int(age_s * 1e9)
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(now_ns, 1_000_000_000)
        return msg

    def close(self) -> None:
        self.executor.shutdown()
        self.bridge.destroy_node()
        self.probe.destroy_node()
        self.watcher.shutdown()


@pytest.fixture
def rig(ros_context: Any, channel: str) -> Any:
    made: list[Rig] = []

    def make(**kw: Any) -> Rig:
        made.append(Rig(ros_context, channel, **kw))
        return made[-1]
    yield make
    for r in made:
        r.close()


def ush_frame(heights_mm: list[int]) -> can.Message:
    msg = DB.get_message_by_name('USH')
    data = msg.encode(dict(zip(('HeightL2', 'HeightL1', 'HeightR1', 'HeightR2'), heights_mm, strict=True)),
                      strict=False)
    return can.Message(arbitration_id=msg.frame_id, data=data, is_extended_id=True, timestamp=time.time())


def test_namespace_moves_the_topics_frames_are_rep105(rig: Any, spin: Any) -> None:
    r = rig(ns='/sprayer1')
    topics = {name for name, _ in r.bridge.get_publisher_names_and_types_by_node('bridge', '/sprayer1')}
    assert {'/sprayer1/chassis/state', '/sprayer1/boom/state', '/sprayer1/boom/heights', '/diagnostics'} <= topics
    assert r.bridge._sub_command.topic_name == '/sprayer1/damper/command'
    assert spin(r.executor, lambda: r.bridge._pub_heights.get_subscription_count() >= 1, 10.0)
    r.bridge.feed(ush_frame([1000, 900, 800, 700]))
    assert spin(r.executor, lambda: bool(r.heights), 10.0)
    assert r.heights[-1].header.frame_id == 'boom_link'
    assert r.bridge._chassis_frame == 'base_link'
    assert not [n for n in topics if '/range/' in n]  # Range output is off by default
    from diagnostic_msgs.msg import DiagnosticArray
    diag: list[Any] = []
    r.probe.create_subscription(DiagnosticArray, '/diagnostics', diag.append, 10)
    assert spin(r.executor, lambda: any(st.name == 'sprayer1/bridge: damper command'
                                        for a in diag for st in a.status), 10.0)


def test_only_the_latest_queued_command_is_sent(rig: Any, spin: Any) -> None:
    r = rig(command_timeout=5.0)
    assert r.bridge._sub_command.qos_profile.depth == 1
    assert spin(r.executor, lambda: r.cmd_pub.get_subscription_count() >= 1, 10.0)
    for i in range(1, 6):  # a backlog while the bridge's executor is busy elsewhere
        r.cmd_pub.publish(r.command(0.1 * i))
    # DDS delivers the five into the reader's history while the executor does not spin: wait
    # until the bridge's reader acknowledged all of them (with depth 10 all five go out as
    # frames: checked when the depth was chosen).
    from rclpy.duration import Duration

    assert r.cmd_pub.wait_for_all_acked(Duration(seconds=10))
    assert spin(r.executor, lambda: any(f['Mode'] == DamperMode.TRIGGERED for f in r.command_frames()), 10.0)
    spin(r.executor, lambda: False, 0.2)
    sent = {f['CurrentLeftOuter'] for f in r.command_frames() if f['Mode'] == DamperMode.TRIGGERED}
    assert sent == {500}  # mA: the newest only, none of the backlog


def test_a_command_older_than_the_timeout_is_not_sent(rig: Any, spin: Any) -> None:
    r = rig()  # the mapping's timeout, 0.2 s
    assert spin(r.executor, lambda: r.cmd_pub.get_subscription_count() >= 1, 10.0)
    r.cmd_pub.publish(r.command(1.5, age_s=1.0))
    assert spin(r.executor, lambda: r.bridge.commands_stale == 1 and len(r.command_frames()) > 5, 10.0)
    assert all(f['Mode'] == DamperMode.FAILSAFE and f['CurrentLeftOuter'] == 0 for f in r.command_frames()), r.frames
    r.cmd_pub.publish(r.command(1.5, age_s=0.05))  # fresh enough: forwarded
    assert spin(r.executor, lambda: any(f['Mode'] == DamperMode.TRIGGERED for f in r.command_frames()), 10.0)
    assert r.frames[-1]['CurrentLeftOuter'] == 1500 and r.bridge.commands_stale == 1


def test_range_output_per_ultrasonic_sensor(rig: Any, spin: Any) -> None:
    from sensor_msgs.msg import Range
    r = rig(publish_range=True, ns='/sprayer1')
    got: dict[str, list[Any]] = {n: [] for n in ('L2', 'L1', 'R1', 'R2')}
    for name, sink in got.items():
        r.probe.create_subscription(Range, f'boom/range/{name}', sink.append, 10)
    assert spin(r.executor, lambda: all(p.get_subscription_count() >= 1 for p, _ in r.bridge._ranges), 10.0)
    r.bridge.feed(ush_frame([1000, 0xFB01, 0xFB00, NOT_AVAILABLE]))  # ok, TooClose, OutOfRange, n/a
    assert spin(r.executor, lambda: all(got.values()) and bool(r.heights), 10.0)
    for name in got:
        m = got[name][-1]
        assert m.header.frame_id == f'{name}_link'
        # the sensors' measuring range (bridge.yaml heights.sensor_range_m), not the DBC scale
        assert m.radiation_type == Range.ULTRASOUND and m.min_range == pytest.approx(0.25)
        assert m.max_range == pytest.approx(2.5) and m.field_of_view == pytest.approx(0.35)
    assert got['L2'][-1].range == pytest.approx(1.0)
    # REP 117, the same values as boom/heights: -inf too close, +inf no echo, NaN invalid
    assert got['L1'][-1].range == -math.inf and got['R1'][-1].range == math.inf
    assert math.isnan(got['R2'][-1].range)
    h = r.heights[-1]
    assert list(h.heights[1:3]) == [-math.inf, math.inf] and math.isnan(h.heights[3])
    assert list(h.valid) == [True, False, False, False]
    assert got['L2'][-1].header.stamp == r.heights[-1].header.stamp


def test_qos_overrides_honoured(rig: Any) -> None:
    from rclpy.qos import ReliabilityPolicy
    r = rig(ns='/', **{'qos_overrides./chassis/state.publisher.reliability': 'best_effort',
                       'qos_overrides./damper/command.subscription.depth': 2})
    assert r.bridge._pub_chassis.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
    assert r.bridge._sub_command.qos_profile.depth == 2


BAD_PARAMETERS = [
    ('replay_rate', -1.0, r"parameter 'replay_rate' = -1.0 invalid: allowed \[0, 1000\]"),
    ('command_timeout', 'x', r"parameter 'command_timeout' = 'x' invalid: allowed \[0, 10\]"),
    ('bitrate', 9_000_000, r"parameter 'bitrate' = 9000000 invalid: allowed an integer in \[0, 8000000\]"),
    ('publish_range', 1, r"parameter 'publish_range' = 1 invalid: allowed true or false"),
    ('boom_frame_id', '', r"parameter 'boom_frame_id' = '' invalid: allowed a non-empty tf2 frame"),
    ('qos_overrides./damper/command.subscription.deph', 1,
     r"parameter 'qos_overrides./damper/command.subscription.deph' overrides no QoS of node /bridge"),
]


@pytest.fixture(scope='module')
def refused() -> Refusals:
    """Each bad parameter's bridge, constructed in one process of its own (support.refused_nodes)."""
    base = {'config_file': str(BRIDGE_YAML), 'interface': 'virtual', 'channel': 'refusals'}
    return refuse_in_a_process({name: Refusal('bridge', {**base, name: value}) for name, value, _ in BAD_PARAMETERS},
                               subprocess_env(5))


@pytest.mark.parametrize('name,value,match', BAD_PARAMETERS)
def test_bad_parameters_refused_in_one_line(refused: Refusals, name: str, value: Any, match: str) -> None:
    with pytest.raises(BridgeConfigError, match=match) as info:
        refused.raise_for(name)
    assert '\n' not in str(info.value)
