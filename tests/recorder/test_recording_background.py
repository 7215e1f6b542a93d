"""BackgroundWriter: queued writes become durable within a checkpoint period; failures stop it."""
from __future__ import annotations

import shutil
import time

import pytest
from rosbags.rosbag2 import Reader

from boom_roll_recorder import writer as writer_module
from boom_roll_recorder.background import BackgroundWriter
from boom_roll_recorder.errors import BagOpenError, BagWriteError, RecordingError
from boom_roll_recorder.typestore import MessageTypes
from boom_roll_recorder.writer import BagWriter, StorageFormat

FLOAT64 = MessageTypes().definition('std_msgs/msg/Float64')


def _cdr(i: int) -> bytes:
    return b'\x00\x01\x00\x00' + float(i).hex().encode()[:8]


def _wait(condition, timeout_s: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def _on_disk(path) -> int | None:
    try:
        with Reader(path) as reader:
            return sum(1 for _ in reader.messages())
    except Exception:  # noqa: BLE001 - caught mid-checkpoint: look again
        return None


@pytest.mark.parametrize('storage', list(StorageFormat))
def test_messages_are_on_disk_within_a_checkpoint_period(tmp_path, storage):
    writer = BackgroundWriter(
        BagWriter(tmp_path / 'bag', storage=storage, fsync=False), checkpoint_period_s=0.2
    )
    writer.start()
    tid = writer.add_topic('/value', FLOAT64)
    for i in range(500):
        assert writer.write(tid, i, _cdr(i))
    t0 = time.monotonic()
    # The checkpoint's files land on disk a moment before its count is booked: wait for both.
    assert _wait(lambda: _on_disk(tmp_path / 'bag') == 500 and writer.stats.durable == 500, 5.0)
    took = time.monotonic() - t0
    assert writer.bag.is_open
    writer.close()
    assert writer.stats == writer.stats.__class__(500, 0, 500, 500, writer.stats.queue_high_water)
    assert took < 2.0, took


def test_start_reports_an_unopenable_bag(tmp_path):
    (tmp_path / 'bag').mkdir()
    writer = BackgroundWriter(BagWriter(tmp_path / 'bag'))
    with pytest.raises(BagOpenError, match='exists already'):
        writer.start()
    assert not writer.recording
    assert writer.write(0, 0, b'') is False


def test_failure_stops_recording_and_reports_once(tmp_path, monkeypatch):
    errors: list[RecordingError] = []
    writer = BackgroundWriter(
        BagWriter(tmp_path / 'bag', fsync=False, min_free_bytes=2**20),
        checkpoint_period_s=0.05, poll_s=0.01, on_error=errors.append,
    )
    writer.start()
    tid = writer.add_topic('/value', FLOAT64)
    for i in range(20):
        writer.write(tid, i, _cdr(i))
    assert _wait(lambda: writer.stats.durable == 20)
    real = shutil.disk_usage
    monkeypatch.setattr(writer_module.shutil, 'disk_usage', lambda p: real(p)._replace(free=0))
    assert _wait(lambda: not writer.recording)
    assert len(errors) == 1 and isinstance(errors[0], BagWriteError)
    assert 'recording stopped' in str(errors[0])
    assert writer.write(tid, 99, _cdr(99)) is False
    assert writer.stats.refused == 1
    writer.close()
    assert _on_disk(tmp_path / 'bag') == 20


@pytest.mark.parametrize(
    ('kwargs', 'match'),
    [
        ({'checkpoint_period_s': 0.0}, r'checkpoint_period_s must be in \(0, 1\] s'),
        ({'checkpoint_period_s': 2.0}, r'at most 1 s may be lost\), got 2.0'),
        ({'poll_s': 0.9}, r'poll_s must be in \(0, checkpoint_period_s\], got 0.9'),
    ],
)
def test_periods_are_checked(tmp_path, kwargs, match):
    with pytest.raises(ValueError, match=match):
        BackgroundWriter(BagWriter(tmp_path / 'bag'), **kwargs)


def test_the_writer_counts_what_it_gave_the_bag_per_topic(tmp_path):
    """What the vehicle compares with what its graph published: per topic, after close, the
    messages the bag was given (two ids of one name add up; refused ones are not counted)."""
    writer = BackgroundWriter(BagWriter(tmp_path / 'bag', fsync=False), checkpoint_period_s=0.2)
    writer.start()
    a, b = writer.add_topic('/a', FLOAT64), writer.add_topic('/b', FLOAT64)
    for i in range(30):
        writer.write(a if i % 3 else b, i, _cdr(i))
    writer.close()
    assert not writer.write(a, 99, _cdr(99))  # after close: refused, not in the bag
    assert writer.written_by_topic() == {'/a': 20, '/b': 10}
    with Reader(tmp_path / 'bag') as reader:
        assert {c.topic: c.msgcount for c in reader.connections} == {'/a': 20, '/b': 10}
