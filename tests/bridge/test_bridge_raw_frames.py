"""The bridge publishes every frame it receives on can/rx and every frame it sends on can/tx
(can_msgs/Frame: the frame's own time, frame_id the channel); publish_raw_frames false
makes neither topic."""
from __future__ import annotations

import can
import pytest

from boom_roll_common.samples import ChassisSample, ChassisSource

from .test_bridge_node import command_msg, wait_matched
from .test_bridge_node import harness as harness  # noqa: F401  (fixture)
from .test_bridge_node import sim as sim  # noqa: F401  (fixture)


def listen(h):
    from can_msgs.msg import Frame

    got: dict[str, list] = {'rx': [], 'tx': []}
    for name in got:
        h.probe.create_subscription(Frame, f'/can/{name}', got[name].append, 1000)
    return got


def test_received_frames_are_published_raw_with_their_time_and_channel(harness, sim, spin, channel):  # noqa: F811
    from boom_roll_bridge.raw_frames import from_frame

    h = harness()
    got = listen(h)
    wait_matched(spin, h)
    assert spin(h.executor, lambda: h.bridge.raw_frame_publishers[0].get_subscription_count() >= 1, 10.0)
    sent = []
    for i in range(5):
        sample = ChassisSample(stamp=1_700_000_000.5 + 0.01 * i, roll=0.01 * i, roll_rate=0.0, pitch=0.0,
                               yaw_rate=0.0, speed=2.0, source=ChassisSource.GPS, valid=True)
        for frame in sim.codec.encode_samples(sample):
            frame.timestamp = sample.stamp  # the virtual bus keeps the sender's stamp
            sim.bus.send(frame)
            sent.append(frame)
    assert spin(h.executor, lambda: len(got['rx']) >= len(sent), 10.0)
    spin(h.executor, lambda: False, 0.2)  # nothing more
    rx = got['rx']
    assert [m.header.frame_id for m in rx] == [channel] * len(sent)
    back = [from_frame(m) for m in rx]
    assert [b.equals(s, timestamp_delta=1e-9, check_channel=False) for b, s in zip(back, sent, strict=True)] == \
        [True] * len(sent)
    assert [m.header.stamp.sec for m in rx] == [1_700_000_000] * len(sent)
    assert len(h.got['chassis']) == 5


def test_frames_the_codec_cannot_decode_are_published_raw_too(harness, sim, spin):  # noqa: F811
    h = harness()
    got = listen(h)
    wait_matched(spin, h)
    assert spin(h.executor, lambda: h.bridge.raw_frame_publishers[0].get_subscription_count() >= 1, 10.0)
    torn = can.Message(arbitration_id=0x0CF01380, data=b'\x01', is_extended_id=True)  # wrong length
    sim.bus.send(torn)
    assert spin(h.executor, lambda: got['rx'], 10.0)
    assert (got['rx'][0].id, got['rx'][0].dlc) == (0x0CF01380, 1) and h.bridge.codec.stats.wrong_length == 1


def test_sent_frames_are_published_raw(harness, sim, spin, channel):  # noqa: F811
    h = harness(command_timeout=5.0)
    got = listen(h)
    wait_matched(spin, h)
    h.cmd_pub.publish(command_msg([1.0] * 4))
    assert spin(h.executor, lambda: h.bridge.frames_transmitted >= 5 and len(got['tx']) >= 5, 10.0)
    cmd_id, extended = h.bridge.codec.command_frame_id
    assert {(m.id, m.is_extended, m.header.frame_id) for m in got['tx']} == {(cmd_id, extended, channel)}
    decoded = []
    from boom_roll_bridge.raw_frames import from_frame

    for m in got['tx']:
        command = sim.codec.decode_command(from_frame(m))
        if command is not None:
            decoded.append(command)
    assert decoded and all(c.currents[0] == pytest.approx(1.0, abs=1e-3) for c in decoded[1:])
    assert got['rx'] == []  # the bridge does not hear its own frames


def test_publish_raw_frames_false_makes_no_raw_topic(harness, spin):  # noqa: F811
    h = harness(publish_raw_frames=False)
    assert h.bridge.raw_frame_publishers == []
    names = {n for n, _ in h.bridge.get_topic_names_and_types()}
    assert not names & {'/can/rx', '/can/tx'}


def test_deactivate_publishes_its_0_A_frame_and_a_frame_frame_cannot_hold_is_counted(harness, sim, spin):  # noqa: F811
    from rclpy.lifecycle import TransitionCallbackReturn

    from boom_roll_bridge.raw_frames import from_frame

    h = harness(command_timeout=5.0)
    got = listen(h)
    wait_matched(spin, h)
    h.bridge._publish_raw(h.bridge._pub_rx, can.Message(arbitration_id=1, is_fd=True, data=bytes(64)))
    h.bridge._publish_raw(h.bridge._pub_rx, can.Message(timestamp=float('nan'), arbitration_id=2))
    assert h.bridge.raw_unpublishable == 2
    h.cmd_pub.publish(command_msg([1.0] * 4))
    assert spin(h.executor, lambda: len(got['tx']) >= 3, 10.0)
    assert h.bridge.trigger_deactivate() == TransitionCallbackReturn.SUCCESS
    sent = h.bridge.frames_transmitted
    assert spin(h.executor, lambda: len(got['tx']) == sent, 10.0)
    last = sim.codec.decode_command(from_frame(got['tx'][-1]))
    assert last is not None and all(c == 0.0 for c in last.currents)
    assert got['rx'] == []
