"""BagWriter without ROS: round trip, checkpoints that survive SIGKILL, errors, recovery."""
from __future__ import annotations

import dataclasses
import json
import math
import shutil
import signal
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.records import Footer
from mcap.stream_reader import StreamReader
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Reader, ReaderError
from ruamel.yaml import YAML

from boom_roll_recorder import writer as writer_module
from boom_roll_recorder.errors import (
    BagOpenError,
    BagRecoverError,
    BagWriteError,
    RecordingError,
)
from boom_roll_recorder.recover import recover_bag
from boom_roll_recorder.typestore import MessageTypes
from boom_roll_recorder.writer import BagWriter, StorageFormat
from support.rosidl import installed_type_hash

NAN = float('nan')
INF = QosTime(9223372036, 854775807)
RELIABLE_LATCHED = Qos(
    QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL,
    INF, INF, QosLiveliness.AUTOMATIC, INF, False,
)
BEST_EFFORT = RELIABLE_LATCHED._replace(
    reliability=QosReliability.BEST_EFFORT, durability=QosDurability.VOLATILE, depth=5
)


@pytest.fixture(scope='module')
def types() -> MessageTypes:
    return MessageTypes()


def _messages(types: MessageTypes, n: int) -> list[tuple[str, str, object]]:
    """n messages per topic of several types, NaN where the contract allows it."""
    t = types.typestore.types
    Time = t['builtin_interfaces/msg/Time']
    Header = t['std_msgs/msg/Header']
    out: list[tuple[str, str, object]] = []
    import numpy as np

    for i in range(n):
        header = Header(stamp=Time(sec=i, nanosec=500), frame_id='base_link')
        out.append((
            '/chassis/state', 'boom_roll_msgs/msg/ChassisState',
            t['boom_roll_msgs/msg/ChassisState'](
                header=header, roll=0.01 * i, roll_rate=NAN, pitch=-0.002, yaw_rate=0.0,
                speed=5.36, source=1, valid=True,
            ),
        ))
        out.append((
            '/boom/heights', 'boom_roll_msgs/msg/BoomHeights',
            t['boom_roll_msgs/msg/BoomHeights'](
                header=header, names=['L2', 'L1', 'R1', 'R2'],
                positions=np.array([15.0, 5.0, -5.0, -15.0]),
                heights=np.array([1.0, NAN, 0.9 + 0.001 * i, NAN]),
                valid=np.array([True, False, True, False]), target_height=1.0,
            ),
        ))
        out.append((
            '/damper/command', 'boom_roll_msgs/msg/DamperCommand',
            t['boom_roll_msgs/msg/DamperCommand'](
                header=header, currents=np.array([2.0, 2.0, 1.0, 0.0]),
                damping_rate=123e3, mode=1, trigger='style5',
            ),
        ))
        out.append(('/value', 'std_msgs/msg/Float64', t['std_msgs/msg/Float64'](data=float(i))))
    return out


def _write_bag(path: Path, storage: StorageFormat, types: MessageTypes, n: int) -> dict[str, list[bytes]]:
    sent: dict[str, list[bytes]] = {}
    qos = {'/chassis/state': [BEST_EFFORT], '/boom/heights': [RELIABLE_LATCHED]}
    with BagWriter(path, storage=storage, fsync=False) as bag:
        ids: dict[str, int] = {}
        for k, (topic, msgtype, msg) in enumerate(_messages(types, n)):
            if topic not in ids:
                ids[topic] = bag.add_topic(topic, types.definition(msgtype), qos.get(topic, []))
            data = bytes(types.typestore.serialize_cdr(msg, msgtype))
            bag.write(ids[topic], 1_000_000_000 + k, data)
            sent.setdefault(topic, []).append(data)
    return sent


@pytest.mark.parametrize('storage', list(StorageFormat))
def test_bag_reads_back_complete_with_rosbags(tmp_path, types, storage):
    sent = _write_bag(tmp_path / 'bag', storage, types, n=25)
    with Reader(tmp_path / 'bag') as reader:
        assert reader.message_count == 100
        conns = {c.topic: c for c in reader.connections}
        assert {t: c.msgcount for t, c in conns.items()} == {t: 25 for t in sent}
        for conn in conns.values():
            assert conn.digest == installed_type_hash(conn.msgtype)
            assert conn.ext.serialization_format == 'cdr'
        assert conns['/chassis/state'].ext.offered_qos_profiles == [BEST_EFFORT]
        assert conns['/boom/heights'].ext.offered_qos_profiles == [RELIABLE_LATCHED]
        got: dict[str, list[bytes]] = {}
        values: dict[str, list[object]] = {}
        for conn, _, raw in reader.messages():
            got.setdefault(conn.topic, []).append(bytes(raw))
            values.setdefault(conn.topic, []).append(
                types.typestore.deserialize_cdr(raw, conn.msgtype)
            )
    assert got == sent  # stored byte for byte, never re-encoded
    chassis = values['/chassis/state']
    assert all(math.isnan(m.roll_rate) for m in chassis)
    assert [m.roll for m in chassis] == pytest.approx([0.01 * i for i in range(25)])
    heights = values['/boom/heights'][7]
    assert list(heights.names) == ['L2', 'L1', 'R1', 'R2']
    assert math.isnan(heights.heights[1]) and math.isnan(heights.heights[3])
    assert heights.heights[2] == pytest.approx(0.907)
    assert list(values['/damper/command'][3].currents) == [2.0, 2.0, 1.0, 0.0]
    assert [m.data for m in values['/value']] == [float(i) for i in range(25)]


def test_mcap_bag_reads_back_with_mcap_library(tmp_path, types):
    sent = _write_bag(tmp_path / 'bag', StorageFormat.MCAP, types, n=25)
    with (tmp_path / 'bag' / 'bag_0.mcap').open('rb') as stream:
        reader = make_reader(stream)
        got: dict[str, list[bytes]] = {}
        for schema, channel, message in reader.iter_messages():
            assert schema.encoding == 'ros2msg'
            assert channel.message_encoding == 'cdr'
            assert schema.name == next(t for tp, t, _ in _messages(types, 1) if tp == channel.topic)
            got.setdefault(channel.topic, []).append(message.data)
        summary = reader.get_summary()
    assert got == sent
    assert summary.statistics.message_count == 100
    qos_text = next(
        c.metadata['offered_qos_profiles'] for c in summary.channels.values()
        if c.topic == '/boom/heights'
    )
    assert 'transient_local' in qos_text and 'reliable' in qos_text


def test_metadata_is_what_jazzy_rosbag2_reads(tmp_path, types):
    _write_bag(tmp_path / 'bag', StorageFormat.MCAP, types, n=3)
    info = YAML(typ='safe').load((tmp_path / 'bag' / 'metadata.yaml').read_text())
    info = info['rosbag2_bagfile_information']
    assert info['version'] == 9
    assert info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['bag_0.mcap']
    assert info['message_count'] == 12
    for entry in info['topics_with_message_count']:
        meta = entry['topic_metadata']
        assert meta['type'].count('/msg/') == 1
        assert meta['serialization_format'] == 'cdr'
        assert meta['type_description_hash'] == installed_type_hash(meta['type'])
        assert isinstance(meta['offered_qos_profiles'], list)


def test_mcap_channels_carry_jazzy_topic_type_hash(tmp_path, types):
    # rosbag2 Jazzy writes (and reads back) the RIHS01 hash as channel metadata.
    _write_bag(tmp_path / 'bag', StorageFormat.MCAP, types, n=3)
    with (tmp_path / 'bag' / 'bag_0.mcap').open('rb') as stream:
        summary = make_reader(stream).get_summary()
    by_topic = {
        c.topic: (summary.schemas[c.schema_id].name, c.metadata) for c in summary.channels.values()
    }
    assert len(by_topic) == 4
    for msgtype, metadata in by_topic.values():
        assert set(metadata) == {'offered_qos_profiles', 'topic_type_hash'}
        assert metadata['topic_type_hash'] == installed_type_hash(msgtype)
        assert metadata['topic_type_hash'].startswith('RIHS01_')
    info = YAML(typ='safe').load((tmp_path / 'bag' / 'metadata.yaml').read_text())
    yaml_hashes = {
        e['topic_metadata']['name']: e['topic_metadata']['type_description_hash']
        for e in info['rosbag2_bagfile_information']['topics_with_message_count']
    }
    assert yaml_hashes == {topic: m['topic_type_hash'] for topic, (_, m) in by_topic.items()}
    with Reader(tmp_path / 'bag') as reader:
        assert {c.topic: c.digest for c in reader.connections} == yaml_hashes


@pytest.mark.parametrize('storage', list(StorageFormat))
def test_metadata_says_ros_distro_jazzy_in_yaml_and_storage(tmp_path, types, storage):
    bag = BagWriter(tmp_path / 'bag', storage=storage, fsync=False)
    bag.open()
    tid = bag.add_topic('/value', types.definition('std_msgs/msg/Float64'))
    bag.write(tid, 1, b'\x00\x01\x00\x00' + bytes(8))
    yaml = YAML(typ='safe')

    def distros() -> tuple[str, str]:
        from_yaml = yaml.load((tmp_path / 'bag' / 'metadata.yaml').read_text())
        if storage is StorageFormat.MCAP:
            with (tmp_path / 'bag' / 'bag_0.mcap').open('rb') as stream:
                inner = next(make_reader(stream).iter_metadata()).metadata['serialized_metadata']
        else:
            with sqlite3.connect(tmp_path / 'bag' / 'bag_0.db3') as conn:
                (inner,) = conn.execute('SELECT metadata FROM metadata').fetchone()
        return (from_yaml['rosbag2_bagfile_information']['ros_distro'],
                yaml.load(inner)['ros_distro'])

    bag.checkpoint()
    assert distros() == ('jazzy', 'jazzy')
    bag.close()
    assert distros() == ('jazzy', 'jazzy')
    with Reader(tmp_path / 'bag') as reader:
        assert reader.message_count == 1


@pytest.mark.parametrize(
    ('text', 'expected'),
    [
        ('a: 1\nros_distro: rosbags\nversion: 9', 'a: 1\nros_distro: jazzy\nversion: 9'),
        ('custom_data:\n  ros_distro: x\nros_distro: rosbags', 'custom_data:\n  ros_distro: x\nros_distro: jazzy'),
    ],
)
def test_jazzy_metadata_replaces_only_the_top_level_ros_distro(text, expected):
    assert writer_module.jazzy_metadata(text) == expected


@pytest.mark.parametrize('storage', list(StorageFormat))
def test_checkpoint_metadata_equals_close_metadata(tmp_path, types, storage):
    bag = BagWriter(tmp_path / 'bag', storage=storage, fsync=False)
    bag.open()
    tid = bag.add_topic('/value', types.definition('std_msgs/msg/Float64'), [BEST_EFFORT])
    for i in range(10):
        bag.write(tid, 10 + i, bytes(types.typestore.serialize_cdr(
            types.typestore.types['std_msgs/msg/Float64'](data=float(i)), 'std_msgs/msg/Float64')))
    bag.checkpoint()
    yaml = YAML(typ='safe')
    at_checkpoint = yaml.load((tmp_path / 'bag' / 'metadata.yaml').read_text())
    if storage is StorageFormat.MCAP:
        # The text written early (just after the MCAP write) says the same as rosbags' own.
        with (tmp_path / 'bag' / 'bag_0.mcap').open('rb') as stream:
            inner = next(make_reader(stream).iter_metadata()).metadata['serialized_metadata']
        assert yaml.load(writer_module.metadata_yaml_text(inner)) == at_checkpoint
    bag.close()
    assert yaml.load((tmp_path / 'bag' / 'metadata.yaml').read_text()) == at_checkpoint
    assert bag.durable_count == 10


def test_mcap_file_has_one_footer_after_many_checkpoints(tmp_path, types):
    bag = BagWriter(tmp_path / 'bag', fsync=False)
    bag.open()
    tid = bag.add_topic('/value', types.definition('std_msgs/msg/Float64'))
    for i in range(60):
        bag.write(tid, i, b'\x00\x01\x00\x00' + bytes(8))
        if i % 10 == 9:
            bag.checkpoint()
            with (tmp_path / 'bag' / 'bag_0.mcap').open('rb') as stream:
                records = list(StreamReader(stream).records)
            assert sum(isinstance(r, Footer) for r in records) == 1
            with Reader(tmp_path / 'bag') as reader:
                assert reader.message_count == i + 1
    bag.close()


# A child that writes, checkpoints, writes more and then dies by SIGKILL: the bag on disk
# must open as it was at the checkpoint.
_KILLED_WRITER = textwrap.dedent('''
    import os, signal, sys
    from boom_roll_recorder.typestore import MessageTypes
    from boom_roll_recorder.writer import BagWriter, StorageFormat
    types = MessageTypes()
    bag = BagWriter(sys.argv[1], storage=StorageFormat(sys.argv[2]))
    bag.open()
    first = bag.add_topic('/first', types.definition('std_msgs/msg/Float64'))
    for i in range(300):
        bag.write(first, i, b'\\x00\\x01\\x00\\x00' + i.to_bytes(8, 'little'))
    bag.checkpoint()
    second = bag.add_topic('/second', types.definition('std_msgs/msg/Float64'))
    for i in range(200):
        bag.write(second, 1000 + i, b'\\x00\\x01\\x00\\x00' + i.to_bytes(8, 'little'))
        bag.write(first, 1000 + i, b'\\x00\\x01\\x00\\x00' + i.to_bytes(8, 'little'))
    os.kill(os.getpid(), signal.SIGKILL)
''')


@pytest.mark.parametrize('storage', list(StorageFormat))
def test_bag_opens_after_sigkill_with_last_checkpoint(tmp_path, storage):
    proc = subprocess.run(
        [sys.executable, '-c', _KILLED_WRITER, str(tmp_path / 'bag'), storage.value],
        capture_output=True, timeout=60,
    )
    assert proc.returncode == -signal.SIGKILL, proc.stderr.decode()
    with Reader(tmp_path / 'bag') as reader:
        assert reader.message_count == 300
        assert [c.topic for c in reader.connections] == ['/first']
        stamps = [t for _, t, _ in reader.messages()]
    assert stamps == list(range(300))


# A child whose file size limit (RLIMIT_FSIZE) runs out mid-recording, like a full disk.
_FULL_DISK_WRITER = textwrap.dedent('''
    import json, resource, signal, sys
    from boom_roll_recorder.errors import BagWriteError
    from boom_roll_recorder.typestore import MessageTypes
    from boom_roll_recorder.writer import BagWriter, StorageFormat
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # EFBIG instead of death
    types = MessageTypes()
    bag = BagWriter(sys.argv[1], storage=StorageFormat(sys.argv[2]), min_free_bytes=0)
    bag.open()
    tid = bag.add_topic('/value', types.definition('std_msgs/msg/Float64'))
    resource.setrlimit(resource.RLIMIT_FSIZE, (200_000, 200_000))
    error = ''
    try:
        for i in range(100_000):
            bag.write(tid, i, b'\\x00\\x01\\x00\\x00' + i.to_bytes(8, 'little') + bytes(100))
            if i % 100 == 99:
                bag.checkpoint()
    except BagWriteError as err:
        error = str(err)
    print(json.dumps({'error': error, 'durable': bag.durable_count, 'open': bag.is_open}))
''')


@pytest.mark.parametrize('storage', list(StorageFormat))
def test_write_failure_stops_cleanly_keeping_what_was_written(tmp_path, storage):
    proc = subprocess.run(
        [sys.executable, '-c', _FULL_DISK_WRITER, str(tmp_path / 'bag'), storage.value],
        capture_output=True, timeout=120, text=True,
    )
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert 'recording stopped' in result['error'] and str(tmp_path / 'bag') in result['error']
    assert result['open'] is False
    assert result['durable'] > 0
    with Reader(tmp_path / 'bag') as reader:
        assert reader.message_count == result['durable']
        stamps = [t for _, t, _ in reader.messages()]
    assert stamps == list(range(result['durable']))


@pytest.mark.parametrize('cut_from_end', [1, 37, 200, 'half', 'after_header'])
def test_recover_truncated_mcap_keeps_complete_chunks(tmp_path, types, cut_from_end):
    bag = BagWriter(tmp_path / 'bag', fsync=False)
    bag.open()
    tid = bag.add_topic('/value', types.definition('std_msgs/msg/Float64'))
    for i in range(100):
        bag.write(tid, i, b'\x00\x01\x00\x00' + float(i).hex().encode()[:8])
        if i % 10 == 9:
            bag.checkpoint()
    bag.close()
    mcap = tmp_path / 'bag' / 'bag_0.mcap'
    data = mcap.read_bytes()
    cut = {'half': len(data) // 2, 'after_header': 40}.get(cut_from_end, None)
    mcap.write_bytes(data[: cut if cut is not None else len(data) - int(cut_from_end)])
    with pytest.raises(ReaderError):
        Reader(tmp_path / 'bag').open()
    count = recover_bag(tmp_path / 'bag')
    assert (tmp_path / 'bag' / 'bag_0.mcap.damaged').exists()
    with Reader(tmp_path / 'bag') as reader:
        stamps = [t for _, t, _ in reader.messages()]
        assert reader.message_count == count
        if count:
            assert reader.connections[0].digest == installed_type_hash('std_msgs/msg/Float64')
    assert stamps == list(range(count))  # a prefix: whole chunks of 10
    assert count % 10 == 0
    if cut is None:
        assert count == 100  # only the summary was damaged


def test_recover_keeps_the_channel_type_hash_without_metadata_yaml(tmp_path, types):
    # A hash the installed type does not have: recovery must take it from the channel.
    foreign = 'RIHS01_' + 'ab' * 32
    definition = dataclasses.replace(types.definition('std_msgs/msg/Float64'), rihs01=foreign)
    with BagWriter(tmp_path / 'bag', fsync=False) as bag:
        tid = bag.add_topic('/value', definition)
        for i in range(20):
            bag.write(tid, i, b'\x00\x01\x00\x00' + bytes(8))
            if i % 10 == 9:
                bag.checkpoint()
    mcap = tmp_path / 'bag' / 'bag_0.mcap'
    mcap.write_bytes(mcap.read_bytes()[:-1])
    (tmp_path / 'bag' / 'metadata.yaml').unlink()
    assert recover_bag(tmp_path / 'bag') == 20
    with Reader(tmp_path / 'bag') as reader:
        assert [c.digest for c in reader.connections] == [foreign]
    with mcap.open('rb') as stream:
        channels = make_reader(stream).get_summary().channels.values()
        assert [c.metadata['topic_type_hash'] for c in channels] == [foreign]


def test_recover_leaves_a_good_bag_alone(tmp_path, types):
    _write_bag(tmp_path / 'bag', StorageFormat.MCAP, types, n=5)
    before = (tmp_path / 'bag' / 'bag_0.mcap').read_bytes()
    assert recover_bag(tmp_path / 'bag') == 20
    assert (tmp_path / 'bag' / 'bag_0.mcap').read_bytes() == before
    assert not (tmp_path / 'bag' / 'bag_0.mcap.damaged').exists()


def test_recover_refuses_what_it_cannot_repair(tmp_path):
    (tmp_path / 'notabag').mkdir()
    with pytest.raises(BagRecoverError, match='notabag.*one .mcap file'):
        recover_bag(tmp_path / 'notabag')


def test_open_refuses_existing_path(tmp_path):
    (tmp_path / 'bag').mkdir()
    with pytest.raises(BagOpenError, match=f'{tmp_path / "bag"}: exists already'):
        BagWriter(tmp_path / 'bag').open()


def test_open_refuses_path_below_a_file(tmp_path):
    (tmp_path / 'file').write_text('x')
    with pytest.raises(BagOpenError, match=f'{tmp_path / "file"} is not a directory'):
        BagWriter(tmp_path / 'file' / 'bag').open()
    assert (tmp_path / 'file').read_text() == 'x'


def test_open_refuses_unwritable_file_system():
    with pytest.raises(BagOpenError, match='/proc/boom_roll_bag: cannot create it'):
        BagWriter('/proc/boom_roll_bag', min_free_bytes=0).open()


def test_open_refuses_a_disk_without_room(tmp_path):
    with pytest.raises(BagOpenError, match=r'bag .*/bag: only .* MiB free on .*need at least'):
        BagWriter(tmp_path / 'bag', min_free_bytes=2**62).open()
    assert not (tmp_path / 'bag').exists()


def test_low_disk_space_closes_the_bag_with_everything(tmp_path, types, monkeypatch):
    bag = BagWriter(tmp_path / 'bag', fsync=False, min_free_bytes=2**20)
    bag.open()
    tid = bag.add_topic('/value', types.definition('std_msgs/msg/Float64'))
    for i in range(50):
        bag.write(tid, i, b'\x00\x01\x00\x00' + bytes(8))
    real = shutil.disk_usage
    monkeypatch.setattr(
        writer_module.shutil, 'disk_usage', lambda p: real(p)._replace(free=2**19)
    )
    with pytest.raises(BagWriteError, match=r'only 0\.5 MiB left.*bag is closed with 50 messages'):
        bag.checkpoint()
    assert not bag.is_open
    with Reader(tmp_path / 'bag') as reader:
        assert reader.message_count == 50


@pytest.mark.parametrize(
    ('action', 'match'),
    [
        ('write_closed', 'bag .*: closed'),
        ('write_unopened', 'bag .*: not open'),
        ('unknown_id', 'unknown topic id 7'),
        ('open_twice', r'open\(\) called twice'),
        ('duplicate_topic', "topic '/value'.*only be added once"),
    ],
)
def test_misuse_is_a_recording_error(tmp_path, types, action, match):
    bag = BagWriter(tmp_path / 'bag', fsync=False)
    definition = types.definition('std_msgs/msg/Float64')
    with pytest.raises(RecordingError, match=match):
        if action == 'write_unopened':
            bag.write(0, 0, b'')
        bag.open()
        tid = bag.add_topic('/value', definition)
        if action == 'write_closed':
            bag.close()
            bag.write(tid, 0, b'')
        elif action == 'unknown_id':
            bag.write(7, 0, b'')
        elif action == 'open_twice':
            bag.open()
        elif action == 'duplicate_topic':
            bag.add_topic('/value', definition)
    bag.close()


def test_negative_reserve_is_rejected(tmp_path):
    with pytest.raises(ValueError, match='min_free_bytes must be >= 0, got -1'):
        BagWriter(tmp_path / 'bag', min_free_bytes=-1)


@pytest.mark.parametrize('storage', list(StorageFormat))
def test_closed_bag_leaves_no_journal_or_temporary_files(tmp_path, types, storage):
    _write_bag(tmp_path / 'bag', storage, types, n=1)
    suffix = 'mcap' if storage is StorageFormat.MCAP else 'db3'
    assert sorted(p.name for p in (tmp_path / 'bag').iterdir()) == [f'bag_0.{suffix}', 'metadata.yaml']


# A child that dies inside a sqlite transaction whose pages already reached the database
# file (cache spill forced), leaving a hot journal: what a crash inside a commit leaves.
_HOT_JOURNAL = textwrap.dedent('''
    import os, signal, sqlite3, sys
    conn = sqlite3.connect(sys.argv[1])
    conn.execute('PRAGMA cache_size=1')
    conn.execute('DELETE FROM messages')
    conn.execute('INSERT INTO messages (topic_id, timestamp, data) VALUES (1, 5, zeroblob(100000))')
    os.kill(os.getpid(), signal.SIGKILL)
''')


def test_recover_rolls_back_a_hot_sqlite_journal(tmp_path, types):
    _write_bag(tmp_path / 'bag', StorageFormat.SQLITE3, types, n=200)
    database = tmp_path / 'bag' / 'bag_0.db3'
    proc = subprocess.run([sys.executable, '-c', _HOT_JOURNAL, str(database)], timeout=60)
    assert proc.returncode == -signal.SIGKILL
    assert (tmp_path / 'bag' / 'bag_0.db3-journal').exists()
    try:  # what rosbags' immutable reader makes of it before the repair
        with Reader(tmp_path / 'bag') as reader:
            before = sum(1 for _ in reader.messages())
    except Exception:
        before = None
    assert before != 800
    assert recover_bag(tmp_path / 'bag') == 800
    with Reader(tmp_path / 'bag') as reader:
        assert sum(1 for _ in reader.messages()) == 800
