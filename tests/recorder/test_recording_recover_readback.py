"""`record --recover` says a bag is recovered only when it reads back, every message of it."""
from __future__ import annotations

import struct
from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader

from boom_roll_recorder import recover
from boom_roll_recorder.cli import main
from boom_roll_recorder.typestore import MessageTypes
from boom_roll_recorder.writer import BagWriter

MCAP_CHUNK = 0x06


def _bag_of_three_chunks(path: Path) -> Path:
    with BagWriter(path, fsync=False) as bag:
        tid = bag.add_topic('/v', MessageTypes().definition('std_msgs/msg/Float64'))
        for i in range(30):
            bag.write(tid, i, b'\x00\x01\x00\x00' + bytes(8))
            if i % 10 == 9:
                bag.checkpoint()
    return path / f'{path.name}_0.mcap'


def _corrupt_chunk(mcap: Path, index: int) -> None:
    """Overwrite the body of the index-th chunk record; the summary stays intact."""
    data = bytearray(mcap.read_bytes())
    pos, chunks = 8, []
    while pos < len(data) and data[pos] != 0x0F:  # 0x0f: data end
        length = struct.unpack_from('<Q', data, pos + 1)[0]
        if data[pos] == MCAP_CHUNK:
            chunks.append((pos, length))
        pos += 9 + length
    start, length = chunks[index]
    data[start + 9 + 36:start + 9 + length] = b'\xff' * (length - 36)  # after the chunk's fixed fields
    mcap.write_bytes(bytes(data))


def test_a_bag_that_opens_but_does_not_read_back_is_repaired_not_passed(tmp_path, capsys):
    mcap = _bag_of_three_chunks(tmp_path / 'bag')
    _corrupt_chunk(mcap, 1)
    with Reader(tmp_path / 'bag') as reader:  # the summary still opens and promises 30
        assert reader.message_count == 30
    assert main(['--recover', str(tmp_path / 'bag')]) == 0
    assert capsys.readouterr().out.strip() == f'{tmp_path / "bag"}: 10 messages'
    with Reader(tmp_path / 'bag') as reader:  # what it said: read back, every message
        assert [t for _, t, _ in reader.messages()] == list(range(10))
    assert (tmp_path / 'bag' / 'bag_0.mcap.damaged').exists()


def test_a_rewritten_bag_that_still_does_not_read_back_is_rc_1(tmp_path, capsys, monkeypatch):
    mcap = _bag_of_three_chunks(tmp_path / 'bag')
    mcap.write_bytes(mcap.read_bytes()[:-10])
    monkeypatch.setattr(recover, '_bag_opens', lambda path: None)  # the read-back fails
    assert main(['--recover', str(tmp_path / 'bag')]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert 'bag_0.mcap.damaged but it still does not read back (30 messages written)' in err[0]


def test_recover_of_a_good_bag_reads_it_through(tmp_path):
    _bag_of_three_chunks(tmp_path / 'bag')
    assert recover.recover_bag(tmp_path / 'bag') == 30
    assert not (tmp_path / 'bag' / 'bag_0.mcap.damaged').exists()


@pytest.mark.parametrize('index', [0, 2])
def test_any_corrupt_chunk_gives_a_prefix_that_reads_back(tmp_path, index):
    mcap = _bag_of_three_chunks(tmp_path / 'bag')
    _corrupt_chunk(mcap, index)
    count = recover.recover_bag(tmp_path / 'bag')
    assert count == 10 * index
    with Reader(tmp_path / 'bag') as reader:
        assert sum(1 for _ in reader.messages()) == count
