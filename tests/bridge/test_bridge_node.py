"""BridgeNode in-process on a private context and a python-can virtual bus."""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import can
import numpy as np
import pytest

from boom_roll_common.samples import (
    BoomSample,
    ChassisSample,
    ChassisSource,
    DamperMode,
    HeightsSample,
)
from support.refused_nodes import Refusal, refuse_in_a_process
from support.ros import subprocess_env

REPO = Path(__file__).resolve().parents[2]
BRIDGE_YAML = REPO / 'config' / 'bridge.yaml'
CMD_ID = 0x0CEF5327


class Harness:
    def __init__(self, context, channel: str, **params) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.parameter import Parameter

        from boom_roll_bridge.node import BridgeNode
        from boom_roll_msgs.msg import BoomHeights, BoomState, ChassisState

        values = {'config_file': str(BRIDGE_YAML), 'interface': 'virtual', 'channel': channel}
        values.update(params)
        self.bridge = BridgeNode(context=context, start_parameter_services=False,
                                 parameter_overrides=[Parameter(k, value=v)
                                                      for k, v in values.items()],
                                 **getattr(self, 'node_kwargs', {}))
        self.probe = Node('probe', context=context, start_parameter_services=False)
        self.got: dict[str, list] = {'chassis': [], 'boom': [], 'heights': [], 'diag': []}
        for name, typ, topic in (('chassis', ChassisState, '/chassis/state'),
                                 ('boom', BoomState, '/boom/state'),
                                 ('heights', BoomHeights, '/boom/heights'),
                                 ('diag', DiagnosticArray, '/diagnostics')):
            self.probe.create_subscription(typ, topic, self.got[name].append, 100)
        from boom_roll_msgs.msg import DamperCommand
        self.cmd_pub = self.probe.create_publisher(DamperCommand, '/damper/command', 10)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.bridge)
        self.executor.add_node(self.probe)

    def close(self) -> None:
        self.executor.shutdown()
        self.bridge.destroy_node()
        self.probe.destroy_node()

    def diag(self, name: str):
        for array in reversed(self.got['diag']):
            for status in array.status:
                if status.name == name:
                    return status
        return None


@pytest.fixture
def harness(ros_context, channel):
    made = []

    def make(**params):
        made.append(Harness(ros_context, channel, **params))
        return made[-1]

    yield make
    for h in made:
        h.close()


@pytest.fixture
def sim(channel, sim_codec):
    from boom_roll_bridge.damper_ecu import DamperEcu, open_ecu_bus

    bus = open_ecu_bus(channel, sim_codec)
    yield DamperEcu(bus, sim_codec)
    bus.shutdown()


def stamp_s(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def wait_matched(spin, h, timeout=10.0):
    """The topics matched and the J1939 address claimed (no command frame goes out before)."""
    assert spin(h.executor, lambda: h.cmd_pub.get_subscription_count() >= 1 and all(
        p.get_subscription_count() >= 1 for p in (h.bridge._pub_chassis, h.bridge._pub_boom,
                                                  h.bridge._pub_heights))
        and h.bridge.can_transmit, timeout)


def test_frames_in_topics_out_stamped_with_frame_time(harness, sim, spin):
    h = harness()
    wait_matched(spin, h)
    t = 1_700_000_123.25
    sim.send(ChassisSample(stamp=t, roll=0.03, roll_rate=-0.01, pitch=0.004, yaw_rate=0.02,
                           speed=5.0, source=ChassisSource.GPS, valid=True))
    sim.send(BoomSample(stamp=t + 0.01, roll=-0.02, roll_rate=math.nan,
                        left_cylinder_extension=0.31, left_cylinder_rate=math.nan,
                        right_cylinder_extension=0.29, right_cylinder_rate=math.nan,
                        roll_valid=True, cylinders_valid=True))
    sim.send(HeightsSample(stamp=t + 0.02, names=('L2', 'L1', 'R1', 'R2'),
                           positions=np.zeros(4), heights=np.array([1.0, 0.9, math.nan, 1.1]),
                           valid=np.array([True, True, False, True]), target_height=1.0))
    assert spin(h.executor, lambda: all(h.got[k] for k in ('chassis', 'boom', 'heights')), 10.0)
    c, b, hh = h.got['chassis'][0], h.got['boom'][0], h.got['heights'][0]
    assert stamp_s(c) == pytest.approx(t, abs=1e-6)
    assert stamp_s(b) == pytest.approx(t + 0.01, abs=1e-6)
    assert stamp_s(hh) == pytest.approx(t + 0.02, abs=1e-6)
    assert c.roll == pytest.approx(0.03, abs=2e-5) and c.valid and c.source == 1
    assert b.left_cylinder_extension == pytest.approx(0.31, abs=1e-4) and b.roll_valid
    assert list(hh.valid) == [True, True, False, True] and math.isnan(hh.heights[2])
    assert list(hh.names) == ['L2', 'L1', 'R1', 'R2'] and hh.positions[0] == 14.0


def test_bad_frames_counted_node_survives(harness, sim, spin):
    h = harness()
    wait_matched(spin, h)
    for f in (can.Message(arbitration_id=0x0CF01380, data=b'\x01', is_extended_id=True),
              can.Message(arbitration_id=0x0CF01380, data=bytes(3), is_extended_id=True)):
        sim.bus.send(f)
    sim.send(ChassisSample(stamp=5.0, roll=0.0, roll_rate=0.0, pitch=0.0, yaw_rate=0.0,
                           speed=0.0, source=ChassisSource.GPS, valid=True))
    assert spin(h.executor, lambda: h.got['chassis'], 10.0)
    assert h.bridge.codec.stats.wrong_length == 2


def command_msg(currents, mode=DamperMode.TRIGGERED):
    from boom_roll_msgs.msg import DamperCommand

    msg = DamperCommand(currents=[float(c) for c in currents], damping_rate=64e3, mode=int(mode),
                        trigger='style5')
    return msg


def test_command_in_frames_out_clamped_then_timeout_to_zero(harness, sim, spin):
    h = harness()
    wait_matched(spin, h)
    received = []

    def pump():
        while (cmd := sim.poll_command(0.0)) is not None:
            received.append(cmd)
        return received

    h.cmd_pub.publish(command_msg([0.5, 1.0, 2.7, -1.0]))
    assert spin(h.executor, lambda: any(c.mode is DamperMode.TRIGGERED for c in pump()), 10.0)
    cmd = next(c for c in received if c.mode is DamperMode.TRIGGERED)
    np.testing.assert_allclose(cmd.currents, [0.5, 1.0, 2.0, 0.0], atol=0.0005)
    # No more commands: within the 0.2 s timeout the bridge falls back to 0 A by itself.
    n = len(received)
    assert spin(h.executor, lambda: any(c.mode is DamperMode.FAILSAFE for c in pump()[n:]), 10.0)
    tail = [c for c in received[n:] if c.mode is DamperMode.FAILSAFE]
    assert all(np.all(c.currents == 0.0) for c in tail)
    assert spin(h.executor, lambda: (s := h.diag('bridge: damper command')) is not None
                and s.level == b'\x02' and 'transmitting 0 A' in s.message, 10.0)
    assert sim.codec.stats.commands_rejected_checksum == 0
    assert sim.codec.stats.commands_rejected_counter == 0


def test_commands_repeated_at_command_rate(harness, sim, spin):
    """50 Hz repeats of the one command, each a frame with a new counter (none rejected as
    frozen). Counted against the bridge's own command ticks, not the wall clock: a repeat is
    never sooner than REPEAT_AT periods after the frame before it, and goes out at the first
    tick once due, so each gap lies within one measured tick spacing of that (a loaded machine
    spaces the ticks out, the rule holds all the same)."""
    from boom_roll_bridge.command import CommandScheduler

    h = harness(command_timeout=5.0)
    wait_matched(spin, h)
    h.cmd_pub.publish(command_msg([1.0] * 4))
    assert spin(h.executor, lambda: sim.poll_command(0.0) is not None, 10.0)
    ticks = []  # (scheduler time of a command tick, whether it sent a frame)
    on_tick = h.bridge.scheduler.on_tick

    def recorded(now):
        tx = on_tick(now)
        ticks.append((now, tx is not None))
        return tx

    h.bridge.scheduler.on_tick = recorded
    while sim.poll_command(0.0) is not None:  # frames from before the recording: not counted
        pass
    got = []
    assert spin(h.executor, lambda: (got.extend(iter(lambda: sim.poll_command(0.0), None)), len(got) >= 25)[1], 30.0)
    got.extend(iter(lambda: sim.poll_command(0.0), None))
    sent = [i for i, (_, tx) in enumerate(ticks) if tx]
    assert len(got) == len(sent)  # every repeat the ticks decided is a frame on the bus
    period = h.bridge.scheduler.period_s
    assert period == pytest.approx(1.0 / 50)  # the mapping's command rate
    due = CommandScheduler.REPEAT_AT * period
    for a, b in zip(sent, sent[1:]):
        gap = ticks[b][0] - ticks[a][0]
        spacing = ticks[b][0] - ticks[b - 1][0]  # the tick that sent it after the one before
        assert due - 1e-9 <= gap < due + spacing + 1e-9, (gap, spacing)
    assert all(np.allclose(c.currents, 1.0) for c in got)
    assert sim.codec.stats.commands_rejected_counter == 0


def test_only_command_ids_reach_the_bus(harness, sim, spin, channel):
    watcher = can.Bus(interface='virtual', channel=channel)
    try:
        h = harness()
        wait_matched(spin, h)
        for i in range(5):
            sim.send(ChassisSample(stamp=float(i), roll=0.0, roll_rate=0.0, pitch=0.0,
                                   yaw_rate=0.0, speed=0.0, source=ChassisSource.GPS, valid=True))
            h.cmd_pub.publish(command_msg([0.1 * i] * 4))
        assert spin(h.executor, lambda: h.bridge.frames_transmitted >= 20, 10.0)
        seen = list(iter(lambda: watcher.recv(0.0), None))
        from_bridge = [f for f in seen if f.arbitration_id not in
                       {fr.arbitration_id for fr in sim.codec.encode_samples(ChassisSample(
                           0.0, 0.0, 0.0, 0.0, 0.0, 0.0, ChassisSource.GPS, True))}]
        # The command frame, and the J1939 address claim's own (Address Claimed from 0x27).
        assert from_bridge and {(f.arbitration_id, f.is_extended_id) for f in from_bridge} == {
            (CMD_ID, True), (0x18EEFF27, True)}
    finally:
        watcher.shutdown()


def test_bus_going_away_diagnosed_and_reconnected(ros_context, channel, spin):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from boom_roll_bridge.node import BridgeNode

    opened = []

    def opener():
        opened.append(can.Bus(interface='virtual', channel=channel))
        return opened[-1]

    node = BridgeNode(context=ros_context, start_parameter_services=False, bus_opener=opener,
                      parameter_overrides=[Parameter('config_file', value=str(BRIDGE_YAML))])
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    try:
        opened[0].shutdown()  # the interface disappears under the node
        assert spin(executor, lambda: node.bus.stats().receive_errors >= 1, 10.0)
        assert spin(executor, lambda: len(opened) >= 2 and node.bus.connected, 10.0)
        report = node.reports()[0]
        assert report.name == 'bridge: CAN bus' and node.bus.stats().reconnects >= 1
        assert 'receive failed' in node.bus.stats().last_error
    finally:
        executor.shutdown()
        node.destroy_node()
    assert all(not b._open for b in opened)


def test_injected_bus_not_shut_down_by_node(ros_context, channel):
    from rclpy.parameter import Parameter

    from boom_roll_bridge.node import BridgeNode

    bus = can.Bus(interface='virtual', channel=channel)
    try:
        node = BridgeNode(context=ros_context, start_parameter_services=False, bus=bus,
                          parameter_overrides=[Parameter('config_file', value=str(BRIDGE_YAML))])
        assert node.bus.bus is bus
        node.destroy_node()
        assert bus._open, 'the composer owns an injected bus'
    finally:
        bus.shutdown()


def test_bad_mapping_refuses_to_start(tmp_path):
    from boom_roll_bridge.errors import BridgeConfigError

    bad = tmp_path / 'bad.yaml'
    bad.write_text(BRIDGE_YAML.read_text().replace('signal: RollAngle', 'signal: Roll')
                   .replace('dbc: boom_roll.dbc', f'dbc: {REPO / "config" / "boom_roll.dbc"}'))
    # In a process of its own (support.refused_nodes): a refused node's teardown has hung a worker.
    refused = refuse_in_a_process({'bad mapping': Refusal('bridge', {'config_file': str(bad)})}, subprocess_env(5))
    with pytest.raises(BridgeConfigError, match=r'bad\.yaml: chassis\.fields\.roll\.signal: '
                                                r'signal Roll not in message SSI'):
        refused.raise_for('bad mapping')


def test_replay_file_and_log_file(harness, sim_codec, spin, tmp_path):
    from boom_roll_bridge.replay import open_log_writer, read_log

    frames = []
    for i in range(50):
        frames += sim_codec.encode_samples(ChassisSample(
            stamp=1000.0 + 0.1 * i, roll=0.001 * i, roll_rate=0.0, pitch=0.0, yaw_rate=0.0,
            speed=1.0, source=ChassisSource.GPS, valid=True))
    log = tmp_path / 'drive.asc'
    writer = open_log_writer(log)
    for f in frames:
        writer.on_message_received(f)
    writer.stop()
    out = tmp_path / 'bridge_out.blf'
    h = harness(replay_file=str(log), replay_rate=0.0, log_file=str(out))
    assert spin(h.executor, lambda: len(h.got['chassis']) == 50, 15.0)
    assert [stamp_s(m) for m in h.got['chassis']] == pytest.approx(
        [1000.0 + 0.1 * i for i in range(50)], abs=1e-3)  # .asc: ms start time
    h.close()  # flushes the log
    h.close = lambda: None
    logged = list(read_log(out))
    assert sum(f.arbitration_id != CMD_ID for f in logged) == 150
    commands = [f for f in logged if f.arbitration_id == CMD_ID]
    assert commands, 'no /damper/command in a replay: the 0 A frames it would send are logged'
    assert all(bytes(f.data[:6]) == bytes(6) for f in commands)


def test_bridge_help_exits_zero():
    result = subprocess.run([sys.executable, '-c', 'import sys; from boom_roll_bridge.node '
                             'import main; sys.exit(main(["bridge", "--help"]))'],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert 'command_timeout' in result.stdout and 'replay_rate' in result.stdout
