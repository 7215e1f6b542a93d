"""Messages written many at a time (mcap_records, BagWriter.write_many): the same MCAP file as
rosbags' own McapWriter.write and close_chunk, byte for byte, and the same bag as write()."""
from __future__ import annotations

from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import StoragePlugin

from boom_roll_recorder import mcap_records
from boom_roll_recorder.errors import RecordingError
from boom_roll_recorder.typestore import MessageTypes
from boom_roll_recorder.writer import BagWriter, StorageFormat

TOPICS = (('/a', 'std_msgs/msg/String'), ('/b', 'std_msgs/msg/Float64'), ('/c', 'std_msgs/msg/String'))


@pytest.fixture(scope='module')
def types() -> MessageTypes:
    return MessageTypes()


def _messages(types: MessageTypes, n: int) -> list[tuple[int, int, bytes]]:
    """(topic index, log time ns, CDR) of three topics interleaved, stamps not all in order,
    several messages at one time, payloads of every length mod 8."""
    store = types.typestore
    out = []
    for i in range(n):
        topic = i % 3
        t_ns = 1_700_000_000_000_000_000 + (i // 4) * 20_000_000 - (5 if i % 7 == 0 else 0)
        msgtype = TOPICS[topic][1]
        cls = store.types[msgtype]
        msg = cls(data=float(i)) if msgtype.endswith('Float64') else cls(data='x' * (i % 11))
        out.append((topic, t_ns, bytes(store.serialize_cdr(msg, msgtype))))
    return out


def _rosbags_writer(types: MessageTypes, path: Path) -> tuple[Writer, list]:
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    connections = [writer.add_connection(topic, msgtype, typestore=types.typestore)
                   for topic, msgtype in TOPICS]
    return writer, connections


def test_appended_records_and_indexes_are_rosbags_bytes(types: MessageTypes, tmp_path: Path) -> None:
    batches = [_messages(types, 500), _messages(types, 37)]
    # the same bag name, which the summary's metadata holds
    reference, ref_conns = _rosbags_writer(types, tmp_path / 'reference' / 'bag')
    batched, conns = _rosbags_writer(types, tmp_path / 'batched' / 'bag')
    storage = batched.storage
    assert storage is not None
    storage.close_chunk = lambda: mcap_records.close_chunk(storage)  # type: ignore[method-assign]
    for batch in batches:  # a chunk per batch: the second chunk's index follows the first's
        for topic, t_ns, data in batch:
            reference.write(ref_conns[topic], t_ns, data)
        reference.storage.close_chunk()  # type: ignore[union-attr]
        mcap_records.append_messages(storage, [c.id for c in conns], batch)
        for topic, t_ns, _ in batch:  # what Writer.write counts besides the storage
            batched.counts[conns[topic].id] += 1
            batched.min_timestamp = min(batched.min_timestamp, t_ns)
            batched.max_timestamp = max(batched.max_timestamp, t_ns)
        storage.close_chunk()
    reference.close()
    batched.close()
    ours = (tmp_path / 'batched' / 'bag' / 'bag.mcap').read_bytes()
    assert ours == (tmp_path / 'reference' / 'bag' / 'bag.mcap').read_bytes()
    assert len(ours) > 10_000


def _read(bag: Path) -> list[tuple[str, int, bytes]]:
    with AnyReader([bag]) as reader:
        return [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]


@pytest.mark.parametrize('storage', list(StorageFormat))
def test_write_many_makes_the_bag_write_makes(types: MessageTypes, tmp_path: Path,
                                              storage: StorageFormat) -> None:
    messages = _messages(types, 30_000)  # several checkpoints' worth of MCAP chunks
    bags = {}
    for name in ('one_by_one', 'many'):
        bags[name] = tmp_path / name
        with BagWriter(bags[name], storage=storage, fsync=False) as bag:
            ids = [bag.add_topic(topic, types.definition(msgtype)) for topic, msgtype in TOPICS]
            if name == 'many':
                for start in range(0, len(messages), 4096):
                    bag.write_many([(ids[t], ns, d) for t, ns, d in messages[start:start + 4096]])
            else:
                for t, ns, d in messages:
                    bag.write(ids[t], ns, d)
            assert bag.message_count == len(messages)
    assert _read(bags['many']) == _read(bags['one_by_one'])
    assert len(_read(bags['many'])) == len(messages)
    ref_meta = (bags['one_by_one'] / 'metadata.yaml').read_text()
    many_meta = (bags['many'] / 'metadata.yaml').read_text()
    for key in ('message_count: 30000', 'message_count: 10000', 'starting_time', 'duration'):
        assert key in many_meta
    assert _meta_values(many_meta) == _meta_values(ref_meta)


def _meta_values(text: str) -> list[str]:
    """metadata.yaml without what names the bag's own file (its directory differs)."""
    return [line for line in text.splitlines() if 'one_by_one' not in line and 'many' not in line]


def test_write_many_refuses_an_unknown_topic_id(types: MessageTypes, tmp_path: Path) -> None:
    with BagWriter(tmp_path / 'bag', fsync=False) as bag:
        topic = bag.add_topic('/a', types.definition('std_msgs/msg/String'))
        with pytest.raises(RecordingError, match=r'bag .*/bag: unknown topic id 3$'):
            bag.write_many([(topic, 1, b'\0\1\0\0\1\0\0\0\0'), (3, 2, b'')])
        assert bag.message_count == 0
