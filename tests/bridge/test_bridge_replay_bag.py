"""A rosbag2 bag replays like a CAN log: the can_msgs/Frame messages of its can/rx topic, in
bag order, through the same read_log/ReplaySource as a log file. Bags are written here with
the recorder's writer; the bad inputs (no raw-frame topic, corrupt messages) are named."""
from __future__ import annotations

from pathlib import Path

import can
import pytest

from boom_roll_bridge.errors import ReplayError
from boom_roll_bridge.replay import ReplayReport, ReplaySource, read_log

T0 = 1_700_000_000.0
FRAME = 'can_msgs/msg/Frame'


def frames(n: int = 30) -> list[can.Message]:
    return [can.Message(timestamp=T0 + 0.01 * (i // 3), arbitration_id=0x100 + i % 3,
                        is_extended_id=bool(i % 2), data=bytes([i % 256] * (i % 9)), channel='can0')
            for i in range(n)]


def frame_msg(types, frame: can.Message, **changes):
    from boom_roll_bridge.raw_frames import to_fields

    t = types.typestore.types
    f = to_fields(frame, 'can0')
    values = {**f.as_kwargs(), **changes}
    import numpy as np

    values['data'] = np.array(values['data'], dtype=np.uint8)
    return t[FRAME](header=t['std_msgs/msg/Header'](
        stamp=t['builtin_interfaces/msg/Time'](sec=f.stamp[0], nanosec=f.stamp[1]),
        frame_id=f.frame_id), **values)


def write_bag(path: Path, topics: dict[str, list], storage: str = 'mcap') -> None:
    """`topics`: name -> messages (rosbags objects of FRAME, or raw bytes for a torn one)."""
    from boom_roll_recorder.typestore import MessageTypes
    from boom_roll_recorder.writer import BagWriter, StorageFormat

    types = MessageTypes()
    with BagWriter(path, storage=StorageFormat(storage), fsync=False) as bag:
        k = 0
        for topic, msgs in topics.items():
            msgtype = 'std_msgs/msg/Float64' if topic.endswith('value') else FRAME
            topic_id = bag.add_topic(topic, types.definition(msgtype))
            for msg in msgs:
                data = msg if isinstance(msg, bytes) else bytes(
                    types.typestore.serialize_cdr(msg, msgtype))
                k += 1
                bag.write(topic_id, 1_000 + k, data)  # log time: the order written


@pytest.fixture(scope='module')
def types():
    from boom_roll_recorder.typestore import MessageTypes

    return MessageTypes()


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_a_bags_raw_frames_replay_as_they_were_received(tmp_path, types, storage):
    sent = frames()
    write_bag(tmp_path / 'bag', {'/can/rx': [frame_msg(types, f) for f in sent],
                                 '/can/tx': [frame_msg(types, sent[0])]}, storage)
    report = ReplayReport(tmp_path / 'bag')
    got = list(read_log(tmp_path / 'bag', report))
    assert [g.equals(s, timestamp_delta=0) for g, s in zip(got, sent, strict=True)] == [True] * len(sent)
    assert report.frames == len(sent) and not report.lost
    storage_file = next((tmp_path / 'bag').glob('*.mcap' if storage == 'mcap' else '*.db3'))
    assert len(list(read_log(storage_file))) == len(sent)  # the storage file alone works too


def test_the_can_rx_of_a_namespace_is_found_and_two_need_replay_topic(tmp_path, types):
    sent = frames(6)
    write_bag(tmp_path / 'one', {'/sprayer1/can/rx': [frame_msg(types, f) for f in sent]})
    assert len(list(read_log(tmp_path / 'one'))) == 6
    write_bag(tmp_path / 'two', {'/sprayer1/can/rx': [frame_msg(types, f) for f in sent],
                                 '/sprayer2/can/rx': [frame_msg(types, sent[0])]})
    with pytest.raises(ReplayError, match=r'two: 2 raw-frame topics \(/sprayer1/can/rx, '
                                          r'/sprayer2/can/rx\): name one with the bridge parameter replay_topic'):
        list(read_log(tmp_path / 'two'))
    assert len(list(read_log(tmp_path / 'two', topic='/sprayer2/can/rx'))) == 1


def test_a_bag_without_raw_frames_is_refused_naming_bag_and_topic(tmp_path, types):
    t = types.typestore.types
    write_bag(tmp_path / 'bag', {'/value': [t['std_msgs/msg/Float64'](data=1.0)]})
    expected = (rf'^bag {tmp_path / "bag"}: no raw CAN frames to replay: no topic can/rx \(any namespace\) '
                r'of type can_msgs/msg/Frame \(the bag has /value \[std_msgs/msg/Float64\]\); record '
                r'the bridge with publish_raw_frames true$')
    with pytest.raises(ReplayError, match=expected):
        ReplaySource(tmp_path / 'bag', 0.0, lambda f: None)  # at configure, before any thread
    with pytest.raises(ReplayError, match=r'no topic /x/can/rx of type'):
        list(read_log(tmp_path / 'bag', topic='/x/can/rx'))


def test_corrupt_frames_are_counted_skipped_and_named(tmp_path, types):
    sent = frames(10)
    msgs: list = [frame_msg(types, f) for f in sent]
    msgs[3] = frame_msg(types, sent[3], dlc=12)
    msgs[6] = bytes(msgs_raw := types.typestore.serialize_cdr(msgs[6], FRAME))[:len(msgs_raw) // 2]
    write_bag(tmp_path / 'bag', {'/can/rx': msgs})
    report = ReplayReport(tmp_path / 'bag')
    got = list(read_log(tmp_path / 'bag', report))
    assert [g.arbitration_id for g in got] == [f.arbitration_id for i, f in enumerate(sent) if i not in (3, 6)]
    assert [where for where, _ in report.bad] == ['/can/rx message 4', '/can/rx message 7']
    assert 'dlc 12: allowed 0..8' in report.bad[0][1]
    assert report.lost
    assert f'replay {tmp_path / "bag"}: 8 frames read' in report.summary()
    assert '2 bad (/can/rx message 4: FrameError: dlc 12: allowed 0..8; /can/rx message 7: ' in report.summary()


@pytest.mark.parametrize('make, match', [
    (lambda p: p.mkdir(), r'neither a CAN log file nor a rosbag2 bag \(a directory without metadata\.yaml\)'),
    (lambda p: None, r'rosbag2 bag not found'),
    (lambda p: p.write_bytes(b'not an mcap file at all'), r'cannot open rosbag2 bag: '),
])
def test_what_is_no_bag_is_named(tmp_path, make, match):
    path = tmp_path / ('logs' if 'directory' in match else 'drive.mcap')
    make(path)
    with pytest.raises(ReplayError, match=rf'^{path}: {match}'):
        list(read_log(path))


def test_a_replay_source_feeds_a_bags_frames_at_recorded_timing(tmp_path, types):
    import threading
    import time

    sent = frames(30)  # 0.09 s of frames
    write_bag(tmp_path / 'bag', {'/can/rx': [frame_msg(types, f) for f in sent]})
    got: list[can.Message] = []
    done = threading.Event()
    source = ReplaySource(tmp_path / 'bag', 1.0, got.append, on_done=done.set)
    start = time.monotonic()
    source.start()
    assert done.wait(10.0)
    assert len(got) == 30 and source.error is None
    assert time.monotonic() - start >= 0.085
