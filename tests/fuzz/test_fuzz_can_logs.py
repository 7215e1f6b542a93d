"""Fuzz the replay reader with random and damaged CAN logs of every supported format: it yields
frames on a valid ROS time base and fills its report, or raises ReplayError (a ValueError)
naming the file; never another exception. Derandomized: the same examples on every run."""
from __future__ import annotations

import functools

import can
import pytest
from hypothesis import given
from hypothesis import strategies as st
from tests.fuzz.strategies import FUZZ, assert_named, fresh_file, random_bytes

from boom_roll_bridge.errors import ReplayError
from boom_roll_bridge.replay import LOG_SUFFIXES, ROS_TIME_END_S, ReplayReport, open_log_writer, read_log

# Stamps below 1e-4 s (repr '1e-05') crash python-can 4.3.1's ASCWriter (Ubuntu 24.04's) on the
# first frame; the reader, not the writer, is what this test damages and replays.
frames = st.lists(st.builds(
    lambda t, ident, ext, data: can.Message(timestamp=t, arbitration_id=ident & (0x1FFFFFFF if ext else 0x7FF),
                                            is_extended_id=ext, data=data),
    st.just(0.0) | st.floats(1e-4, 5e9), st.integers(0, 0x1FFFFFFF), st.booleans(), st.binary(max_size=8)), max_size=12)


def _log_bytes(suffix: str, messages: list[can.Message]) -> bytes:
    with fresh_file(suffix, b'') as path:
        writer = open_log_writer(path)
        for m in sorted(messages, key=lambda m: m.timestamp):
            writer.on_message_received(m)
        writer.stop()
        return path.read_bytes()


BAD_LINES = [b'\n', b'\nnot a frame\n', b'\n (1.5) can0 123#ZZ\n', b'\n0.5 1 7FFx Rx d 9 00\n',
             b'\n1,0x1,1,0,0,99,@@\n', b'\n(nan) can0 123#00\n', b'\n  1) 1.0 Rx 0001 8 00\n', b'\xff\xfe\x00',
             b'\n1e400,0x1,1,0,0,0,\n', b'\n(99999999999) can0 123#00\n']


@st.composite
def damaged_log(draw, suffix: str) -> bytes:
    return _damage(draw, _log_bytes(suffix, draw(frames)))


def _damage(draw, data: bytes) -> bytes:
    """`data` intact, truncated, overwritten, with a bad line inserted, or random bytes."""
    kind = draw(st.sampled_from(['intact', 'truncate', 'overwrite', 'insert', 'random']))
    # A share of the length, not an index: the .asc header carries the wall-clock date, so the
    # log's length may differ between replays of one example (hypothesis: flaky strategy).
    at = draw(st.integers(0, 1000)) * len(data) // 1000
    if kind == 'truncate':
        return data[:at]
    if kind == 'overwrite':
        return data[:at] + draw(st.binary(min_size=1, max_size=32)) + data[at + 32:]
    if kind == 'insert':
        return data[:at] + draw(st.sampled_from(BAD_LINES)) + data[at:]
    if kind == 'random':
        return draw(random_bytes())
    return data


def _holds_the_contract(suffix: str, content: bytes) -> None:
    with fresh_file(suffix, content) as path:
        report = ReplayReport(path)
        try:
            got = list(read_log(path, report))
        except ReplayError as error:
            assert_named(error, path)
            return
        # Anything but ReplayError failed above; what came out is on a valid ROS time base.
        assert report.finished and report.frames == len(got)
        assert all(0 <= m.timestamp < ROS_TIME_END_S for m in got)
        assert report.summary().startswith(f'replay {path}: {len(got)} frames read')


@pytest.mark.parametrize('suffix', LOG_SUFFIXES)
@FUZZ
@given(data=st.data())
def test_damaged_logs_give_frames_and_a_report_or_a_named_error(suffix, data):
    _holds_the_contract(suffix, data.draw(damaged_log(suffix)))


@pytest.mark.parametrize('suffix', LOG_SUFFIXES)
@FUZZ
@given(content=random_bytes())
def test_random_bytes_give_a_report_or_a_named_error(suffix, content):
    _holds_the_contract(suffix, content)


@functools.cache
def _types():
    from boom_roll_recorder.typestore import MessageTypes

    return MessageTypes()


def _bag_bytes(storage: str, messages: list[can.Message]) -> bytes:
    """The storage file of a bag whose /can/rx holds `messages` (as the bridge publishes them)."""
    import tempfile
    from pathlib import Path

    import numpy as np

    from boom_roll_bridge.raw_frames import to_fields
    from boom_roll_recorder.writer import BagWriter, StorageFormat

    types = _types()
    t = types.typestore.types
    with tempfile.TemporaryDirectory(prefix='fuzz_bag_') as d:
        with BagWriter(Path(d) / 'bag', storage=StorageFormat(storage), fsync=False) as bag:
            topic = bag.add_topic('/can/rx', types.definition('can_msgs/msg/Frame'))
            for k, m in enumerate(sorted(messages, key=lambda m: m.timestamp)):
                f = to_fields(m, 'can0')
                msg = t['can_msgs/msg/Frame'](header=t['std_msgs/msg/Header'](
                    stamp=t['builtin_interfaces/msg/Time'](sec=f.stamp[0], nanosec=f.stamp[1]),
                    frame_id=f.frame_id), **{**f.as_kwargs(), 'data': np.frombuffer(f.data, np.uint8)})
                bag.write(topic, k + 1, bytes(types.typestore.serialize_cdr(msg, 'can_msgs/msg/Frame')))
        return next((Path(d) / 'bag').glob('*.mcap' if storage == 'mcap' else '*.db3')).read_bytes()


@st.composite
def damaged_bag(draw, storage: str) -> bytes:
    return _damage(draw, _bag_bytes(storage, draw(frames.map(
        lambda ms: [m for m in ms if m.timestamp < 2**31]))))  # a bag holds ROS times only


@pytest.mark.parametrize('storage, suffix', [('mcap', '.mcap'), ('sqlite3', '.db3')])
@FUZZ
@given(data=st.data())
def test_damaged_bags_give_frames_and_a_report_or_a_named_error(storage, suffix, data):
    _holds_the_contract(suffix, data.draw(damaged_bag(storage)))


@FUZZ
@given(stamps=st.lists(st.floats(1.0, 30.0), min_size=1, max_size=60), dup=st.integers(0, 5))
def test_reordered_and_duplicated_frames_come_out_in_time_order_or_are_counted(stamps, dup):
    """Every frame is replayed in time order (sorted, within the window) or counted as out of
    order: none is dropped without a count, none goes out before an earlier one."""
    stamps = stamps + stamps[:dup]  # duplicated frames (same stamp, same content)
    text = ''.join(f'({t:.6f}) can0 {0x100 + i % 5:03X}#{i % 256:02X}\n' for i, t in enumerate(stamps))
    with fresh_file('.log', text.encode()) as path:
        report = ReplayReport(path)
        got = [m.timestamp for m in read_log(path, report)]
    assert got == sorted(got)
    assert len(got) + report.out_of_order == len(stamps)
    assert report.lost == (report.out_of_order > 0)
    assert report.losses()['out_of_order'] == report.out_of_order
