"""transport:=topics: the bridge behind ros2_socketcan's topics. A publisher of recorded frames
on from_can_bus gives the decoded sensor topics; damper/command goes out on to_can_bus as the
command frame; without a fresh command the bridge sends 0 A there; nothing but the command
frame (and the J1939 claim's own frames) is ever published on to_can_bus."""
from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from tests.bridge.conftest import BRIDGE_YAML

from support.refused_nodes import Refusal, refuse_in_a_process
from support.ros import subprocess_env

rclpy = pytest.importorskip('rclpy')


class Rig:
    def __init__(self, context: Any, **params: Any) -> None:
        from can_msgs.msg import Frame
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.parameter import Parameter

        from boom_roll_bridge.node import BridgeNode
        from boom_roll_msgs.msg import BoomHeights, BoomState, ChassisState, DamperCommand

        values = {'config_file': str(BRIDGE_YAML), 'transport': 'topics', 'command_timeout': 0.3, **params}
        self.bridge = BridgeNode(context=context, start_parameter_services=False,
                                 parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
        self.io = Node('socketcan_stand_in', context=context, start_parameter_services=False)
        self.player = self.io.create_publisher(Frame, '/from_can_bus', 1000)
        self.cmd_pub = self.io.create_publisher(DamperCommand, '/damper/command', 10)
        self.sent: list[Any] = []
        self.io.create_subscription(Frame, '/to_can_bus', self.sent.append, 1000)
        self.got: dict[str, list[Any]] = {'chassis': [], 'boom': [], 'heights': []}
        for key, msg_type, topic in (('chassis', ChassisState, '/chassis/state'),
                                     ('boom', BoomState, '/boom/state'), ('heights', BoomHeights, '/boom/heights')):
            self.io.create_subscription(msg_type, topic, self.got[key].append, 1000)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.bridge)
        self.executor.add_node(self.io)

    def play(self, frames: list[Any]) -> None:
        from builtin_interfaces.msg import Time
        from can_msgs.msg import Frame
        from std_msgs.msg import Header

        from boom_roll_bridge.raw_frames import to_fields

        for frame in frames:
            f = to_fields(frame, 'can0')
            self.player.publish(Frame(header=Header(stamp=Time(sec=f.stamp[0], nanosec=f.stamp[1]),
                                                    frame_id=f.frame_id), **f.as_kwargs()))

    def commands(self, sim_codec: Any) -> list[Any]:
        from boom_roll_bridge.raw_frames import from_frame

        return [c for c in (sim_codec.decode_command(from_frame(m)) for m in list(self.sent)) if c is not None]

    def close(self) -> None:
        self.executor.shutdown()
        self.bridge.destroy_node()
        self.io.destroy_node()


@pytest.fixture
def rig(ros_context: Any):
    made: list[Rig] = []

    def make(**params: Any) -> Rig:
        made.append(Rig(ros_context, **params))
        return made[-1]

    yield make
    for r in made:
        r.close()


@pytest.fixture(scope='module')
def recorded(tmp_path_factory) -> list[Any]:
    from boom_roll_bridge.replay import read_log
    from support.can_logs import write_sim_can_log

    path = tmp_path_factory.mktemp('topics') / 'drive.blf'
    assert write_sim_can_log(path, seconds=0.5) > 0
    return list(read_log(path))


def test_recorded_frames_in_sensor_topics_out_and_commands_out_as_frames(rig: Any, spin: Any, recorded: list[Any],
                                                                         sim_codec: Any) -> None:
    from boom_roll_msgs.msg import DamperCommand

    r = rig(**{'j1939.address_claim': False})
    assert r.bridge.bus is None and r.bridge.source is not None
    assert spin(r.executor, lambda: r.player.get_subscription_count() >= 1
                and r.bridge.count_subscribers('/to_can_bus') >= 1, 10.0)
    r.play(recorded)
    assert spin(r.executor, lambda: all(r.got.values()) and r.bridge.codec.stats.decoded == len(recorded), 10.0)
    assert r.bridge.codec.stats.decoded == len(recorded) and r.bridge.codec.stats.unknown_id == 0

    # before any command: the fail-safe 0 A frames
    assert spin(r.executor, lambda: r.commands(sim_codec), 10.0)
    assert np.all(r.commands(sim_codec)[0].currents == 0.0)
    msg = DamperCommand(currents=[1.25] * 4, damping_rate=1e4, mode=1)
    msg.header.stamp = r.bridge.get_clock().now().to_msg()
    r.cmd_pub.publish(msg)
    assert spin(r.executor, lambda: any(np.allclose(c.currents, 1.25) for c in r.commands(sim_codec)), 10.0)
    # then no fresh command for command_timeout: back to 0 A
    seen = len(r.sent)
    assert spin(r.executor, lambda: len(r.sent) > seen + 3 and np.all(r.commands(sim_codec)[-1].currents == 0.0),
                10.0)
    # the TX whitelist: every frame on to_can_bus is the command frame
    ids = {(m.id, m.is_extended) for m in r.sent}
    assert ids == {r.bridge.codec.command_frame_id}


def test_with_the_j1939_claim_only_the_claim_and_the_command_go_out(rig: Any, spin: Any) -> None:
    r = rig(**{'j1939.identity_number': 77, 'j1939.manufacturer_code': 1234})
    assert spin(r.executor, lambda: r.bridge.can_transmit and len(r.sent) > 5, 10.0)
    assert r.bridge.source.connection == 1  # claimed once, when the stand-in subscribed
    pgns = {(m.id >> 8) & 0x3FF00 for m in r.sent}
    assert pgns <= {0xEE00, 0xEF00}, [hex(p) for p in pgns]  # Address Claimed, the command (PDU1 EF)
    assert 0xEE00 in pgns and 0xEF00 in pgns


def test_the_placeholder_name_is_refused_behind_the_topics_too() -> None:
    from boom_roll_bridge.errors import BridgeConfigError

    # In a process of its own (support.refused_nodes): a refused node's teardown has hung a worker.
    refused = refuse_in_a_process({'placeholder': Refusal('bridge', {
        'config_file': str(BRIDGE_YAML), 'transport': 'topics'})}, subprocess_env(5))
    with pytest.raises(BridgeConfigError, match=r'J1939 NAME is the shipped placeholder'):
        refused.raise_for('placeholder')


def test_a_frame_that_is_no_can_frame_is_counted_not_fatal(rig: Any, spin: Any) -> None:
    from can_msgs.msg import Frame

    r = rig(**{'j1939.address_claim': False})
    assert spin(r.executor, lambda: r.player.get_subscription_count() >= 1, 10.0)
    r.player.publish(Frame(id=0x1, dlc=15))  # dlc beyond 8
    assert spin(r.executor, lambda: r.bridge.source.rejected == 1, 10.0)
    assert r.bridge.active
