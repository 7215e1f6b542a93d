"""Bags as rosbag2 and its tools lay them out: <bag>_0.mcap / <bag>_0.db3, Zstd MCAP chunks,
and docs/recording.md's reader example on a bag that holds /rosout."""
from __future__ import annotations

from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader
from ruamel.yaml import YAML

from boom_roll_recorder.typestore import MessageTypes
from boom_roll_recorder.writer import BagWriter, StorageFormat, storage_file_name


def _rosout_bag(path: Path, storage: StorageFormat = StorageFormat.MCAP) -> None:
    types = MessageTypes(('rcl_interfaces', 'builtin_interfaces'))
    Log = types.typestore.types['rcl_interfaces/msg/Log']
    Time = types.typestore.types['builtin_interfaces/msg/Time']
    with BagWriter(path, storage=storage, fsync=False) as bag:
        topic = bag.add_topic('/rosout', types.definition('rcl_interfaces/msg/Log'))
        for k in range(3):
            msg = Log(stamp=Time(sec=k, nanosec=0), level=20, name='controller', msg=f'line {k}',
                      file='node.py', function='tick', line=k)
            bag.write(topic, k, bytes(types.typestore.serialize_cdr(msg, 'rcl_interfaces/msg/Log')))


@pytest.mark.parametrize('storage', list(StorageFormat))
def test_the_storage_file_is_named_as_rosbag2_names_it(tmp_path: Path, storage: StorageFormat) -> None:
    _rosout_bag(tmp_path / 'run1', storage)
    name = storage_file_name(tmp_path / 'run1', storage)
    assert name == f'run1_0.{"mcap" if storage is StorageFormat.MCAP else "db3"}'
    assert sorted(p.name for p in (tmp_path / 'run1').iterdir()) == sorted([name, 'metadata.yaml'])
    info = YAML(typ='safe').load((tmp_path / 'run1' / 'metadata.yaml').read_text())
    assert info['rosbag2_bagfile_information']['relative_file_paths'] == [name]
    assert info['rosbag2_bagfile_information']['files'][0]['path'] == name


def test_mcap_chunks_are_zstd(tmp_path: Path) -> None:
    from mcap.reader import make_reader
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    _rosout_bag(tmp_path / 'run1')
    with (tmp_path / 'run1' / 'run1_0.mcap').open('rb') as stream:
        chunks = [r for r in StreamReader(stream, emit_chunks=True).records if isinstance(r, Chunk)]
    assert chunks and {c.compression for c in chunks} == {'zstd'}
    with (tmp_path / 'run1' / 'run1_0.mcap').open('rb') as stream:  # the mcap library decompresses
        assert [m.log_time for _, _, m in make_reader(stream).iter_messages()] == [0, 1, 2]


def test_the_docs_reader_example_reads_a_bag_with_rosout(tmp_path: Path) -> None:
    _rosout_bag(tmp_path / 'run1')
    types = MessageTypes()  # the installed boom_roll_msgs and friends, as the example makes it
    with Reader(tmp_path / 'run1') as reader:
        got = [types.deserialize(raw, c.msgtype).msg for c, _, raw in reader.messages()]  # type: ignore[attr-defined]
        # The typestore alone knows only the packages it was made with.
        raw = next(iter(reader.messages()))[2]
        with pytest.raises(KeyError, match='rcl_interfaces/msg/Log'):
            MessageTypes().typestore.deserialize_cdr(raw, 'rcl_interfaces/msg/Log')
    assert got == ['line 0', 'line 1', 'line 2']
