"""A field bag replays like the CAN log it was made from: `vehicle --replay LOG --bag B1`
records the raw frames (can/rx), `vehicle --replay B1 --bag B2` replays them, and B2 holds the
same decoded topics, the same commands and the same raw frames as B1, message for message
(lock-step, rate 0). A bag without raw frames is refused in one line (exit 2); a corrupt frame
in a bag is counted, named and skipped like a bad log line (exit 1)."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from boom_roll_bringup.vehicle import main

pytestmark = pytest.mark.slow

COMPARED = ('/chassis/state', '/boom/state', '/boom/heights', '/damper/command', '/controller/status',
            '/can/rx')


def messages(bag: Path) -> dict[str, list[bytes]]:
    """Every message's CDR bytes per topic, in bag order."""
    from rosbags.highlevel import AnyReader

    out: dict[str, list[bytes]] = {}
    with AnyReader([bag]) as reader:
        for conn, _, raw in reader.messages():
            out.setdefault(conn.topic, []).append(bytes(raw))
    return out


def vehicle(env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    from ament_index_python.packages import get_package_prefix

    exe = Path(get_package_prefix('boom_roll_bringup')) / 'lib' / 'boom_roll_bringup' / 'vehicle'
    return subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=120, env=env)


@pytest.fixture(scope='module')
def field_bag(tmp_path_factory: pytest.TempPathFactory, sim_can_log: Path) -> Path:
    """The bag of a lock-step replay of the sim's log, style wing (the trigger fires)."""
    bag = tmp_path_factory.mktemp('field') / 'b1'
    assert main(['--replay', str(sim_can_log), '--replay-rate', '0', '--set', 'style=wing',
                 '--bag', str(bag)]) == 0
    return bag


def test_the_raw_frames_of_a_bag_replay_to_the_same_bag(field_bag: Path, sim_can_log: Path,
                                                        tmp_path: Path) -> None:
    import can

    b1 = messages(field_bag)
    with can.LogReader(str(sim_can_log)) as log:
        assert len(b1['/can/rx']) == len(list(log)), 'every frame of the log in the bag'
    replayed = tmp_path / 'b2'
    assert main(['--replay', str(field_bag), '--replay-rate', '0', '--set', 'style=wing',
                 '--bag', str(replayed)]) == 0
    b2 = messages(replayed)
    for topic in COMPARED:
        assert len(b2[topic]) == len(b1[topic]) > 0, topic
        assert b2[topic] == b1[topic], f'{topic}: differs'


def test_a_bag_without_raw_frames_is_refused_in_one_line(tmp_path: Path, ros_subprocess_env) -> None:
    from boom_roll_recorder.typestore import MessageTypes
    from boom_roll_recorder.writer import BagWriter

    types = MessageTypes()
    bag = tmp_path / 'no_frames'
    with BagWriter(bag, fsync=False) as writer:
        msg = types.typestore.types['std_msgs/msg/Float64'](data=1.0)
        topic = writer.add_topic('/value', types.definition('std_msgs/msg/Float64'))
        writer.write(topic, 1, bytes(types.typestore.serialize_cdr(msg, 'std_msgs/msg/Float64')))
    done = vehicle(ros_subprocess_env(1), '--replay', str(bag), '--replay-rate', '0')
    assert done.returncode == 2, done.stderr[-3000:]
    lines = [x for x in done.stderr.splitlines() if x.startswith('vehicle:')]
    assert lines == [f'vehicle: refusing to start: bag {bag}: no raw CAN frames to replay: no topic '
                     'can/rx (any namespace) of type can_msgs/msg/Frame (the bag has /value '
                     '[std_msgs/msg/Float64]); record the bridge with publish_raw_frames true']
    assert 'Traceback' not in done.stderr


def test_a_corrupt_frame_in_a_bag_is_named_and_skipped(field_bag: Path, tmp_path: Path,
                                                      ros_subprocess_env) -> None:
    from rosbags.highlevel import AnyReader

    from boom_roll_recorder.typestore import MessageTypes
    from boom_roll_recorder.writer import BagWriter

    types = MessageTypes()
    damaged = tmp_path / 'damaged'
    with AnyReader([field_bag]) as reader, BagWriter(damaged, fsync=False) as writer:
        conn = next(c for c in reader.connections if c.topic == '/can/rx')
        topic = writer.add_topic('/can/rx', types.definition(conn.msgtype))
        for k, (_, t, raw) in enumerate(reader.messages(connections=[conn])):
            if k == 100:
                msg = reader.deserialize(raw, conn.msgtype)
                msg.dlc = 15  # no CAN 2.0 frame
                raw = types.typestore.serialize_cdr(msg, conn.msgtype)
            writer.write(topic, t, bytes(raw))
        frames = k + 1
    done = vehicle(ros_subprocess_env(2), '--replay', str(damaged), '--replay-rate', '0',
                   '--bag', str(tmp_path / 'again'))
    assert done.returncode == 1, done.stderr[-3000:]
    assert f'replay {damaged}: {frames - 1} frames read' in done.stderr
    assert '1 bad (/can/rx message 101: FrameError: dlc 15: allowed 0..8)' in done.stderr
    assert 'Traceback' not in done.stderr
    assert len(messages(tmp_path / 'again')['/can/rx']) == frames - 1
