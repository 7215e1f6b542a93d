"""Replay from CAN log files written here with python-can's writers; pacing on a fake clock."""
from __future__ import annotations

import time

import pytest

from boom_roll_bridge.errors import ReplayError
from boom_roll_bridge.replay import ReplaySource, open_log_writer, paced, read_log

T0 = 1_700_000_000.0


def recorded(sim_codec, n: int = 20):
    """n slope frames 10 ms apart, as a GPS-less test log (extended IDs, 8 bytes)."""
    from boom_roll_common.samples import ChassisSample, ChassisSource

    frames = []
    for i in range(n):
        sample = ChassisSample(stamp=T0 + 0.01 * i, roll=0.001 * i, roll_rate=0.0, pitch=0.0,
                               yaw_rate=0.0, speed=1.0, source=ChassisSource.GPS, valid=True)
        frames.append(sim_codec.encode_samples(sample)[-1])
    return frames


def write_log(path, frames) -> None:
    writer = open_log_writer(path)
    for f in frames:
        writer.on_message_received(f)
    writer.stop()


@pytest.mark.parametrize('suffix', ['.asc', '.blf', '.log', '.trc'])
def test_log_round_trip_decodes_as_recorded(tmp_path, codec, sim_codec, suffix):
    frames = recorded(sim_codec)
    path = tmp_path / f'drive{suffix}'
    write_log(path, frames)
    replayed = list(read_log(path))
    assert [f.arbitration_id for f in replayed] == [f.arbitration_id for f in frames]
    assert [bytes(f.data) for f in replayed] == [bytes(f.data) for f in frames]
    gaps = [b.timestamp - a.timestamp for a, b in zip(replayed, replayed[1:], strict=False)]
    assert gaps == pytest.approx([0.01] * (len(frames) - 1), abs=2e-4)  # .trc keeps 0.1 ms
    rolls = [codec.decode(f).roll for f in replayed]
    assert rolls == pytest.approx([0.001 * i for i in range(20)], abs=1.8e-5)  # 0.002 deg/bit


class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0
        self.waits: list[float] = []

    def now(self) -> float:
        return self.t

    def wait(self, seconds: float) -> None:
        self.waits.append(seconds)
        self.t += seconds


@pytest.mark.parametrize('rate', [1.0, 2.0, 0.5])
def test_recorded_timing_on_a_scaled_clock(sim_codec, rate):
    clock = FakeClock()
    out = [(clock.t, f) for f in paced(iter(recorded(sim_codec)), rate, clock=clock.now,
                                       wait=clock.wait)]
    due = [100.0 + (f.timestamp - T0) / rate for _, f in out]
    assert [t for t, _ in out] == pytest.approx(due, abs=1e-9)


def test_as_fast_as_possible_never_waits(sim_codec):
    clock = FakeClock()
    assert len(list(paced(iter(recorded(sim_codec)), 0.0, clock=clock.now,
                          wait=clock.wait))) == 20
    assert clock.waits == []


@pytest.mark.parametrize('rate', [-1.0, float('nan'), float('inf')])
def test_negative_or_not_finite_rate_refused(sim_codec, rate):
    with pytest.raises(ValueError, match=f'replay rate must be a finite number >= 0 .*got {rate}'):
        list(paced(iter(recorded(sim_codec)), rate))


def test_replay_source_real_clock_scaled(tmp_path, sim_codec):
    path = tmp_path / 'drive.blf'
    write_log(path, recorded(sim_codec))  # 0.19 s recorded
    got: list[float] = []
    source = ReplaySource(path, 4.0, lambda f: got.append(time.monotonic()))
    start = time.monotonic()
    source.start()
    source._thread.join(5.0)
    assert source.done and source.frames == 20 and source.error is None
    assert got[-1] - start >= 0.19 / 4.0 - 0.005


@pytest.mark.parametrize('name, content, match', [
    ('missing.asc', None, r'missing\.asc: CAN log file not found'),
    ('drive.mp3', b'x', r"drive\.mp3: unsupported CAN log format '\.mp3'; use one of \.asc, \.blf, "
                        r"\.log, \.trc, \.csv, or a rosbag2 bag \(directory, \.mcap, \.db3\)"),
    ('corrupt.blf', b'not a blf file at all' * 10, r'corrupt\.blf: (cannot open|corrupt) CAN log'),
])
def test_bad_log_files_named(tmp_path, name, content, match):
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(ReplayError, match=match):
        list(read_log(path))


# --- a log is never lost silently (issue 12) ---------------------------------------------------

def _frames(n: int = 5, t0: float = T0, step: float = 0.01):
    import can

    return [can.Message(timestamp=t0 + step * i, arbitration_id=0x100 + i, data=bytes([i] * 8),
                        is_extended_id=True) for i in range(n)]


def _corrupt(path, arbitration_id: str) -> int:
    """Break the data line holding ``arbitration_id``; its 1-based line number."""
    lines = path.read_text().splitlines(keepends=True)
    number = next(i for i, line in enumerate(lines) if arbitration_id in line.lower())
    lines[number] = lines[number][:lines[number].lower().index(arbitration_id)] + 'Z#Z;,\n'
    path.write_text(''.join(lines))
    return number + 1


@pytest.mark.parametrize('suffix, id_text', [('.asc', '103x'), ('.log', '00000103#'), ('.csv', '0x103,'),
                                             ('.trc', ' 0000103 ')])
def test_a_corrupt_line_is_skipped_and_named_the_rest_replays(tmp_path, suffix, id_text):
    from boom_roll_bridge.replay import ReplayReport

    path = tmp_path / f'drive{suffix}'
    write_log(path, _frames())
    number = _corrupt(path, id_text)
    report = ReplayReport(path)
    got = [f.arbitration_id for f in read_log(path, report)]
    assert got == [0x100, 0x101, 0x102, 0x104]  # the rest of the log after the bad line
    named = [where for where, _ in report.bad] + [f'line {n}' for n in report.skipped]
    assert named == [f'line {number}']
    assert report.finished and str(number) in report.summary()
    assert report.summary().startswith(f'replay {path}: 4 frames read')


@pytest.mark.parametrize('content', ['', 'date Mon Jan 1 00:00:00.000 am 2024\nbase hex  timestamps absolute\n'
                                     'no internal events logged\n', 'this is not a CAN log\nat all\n'])
def test_an_asc_without_frames_reads_zero_frames_and_says_so(tmp_path, content):
    from boom_roll_bridge.replay import ReplayReport

    path = tmp_path / 'empty.asc'
    path.write_text(content)
    report = ReplayReport(path)
    assert list(read_log(path, report)) == []
    assert report.frames == 0 and report.finished
    assert report.summary(decoded=0).startswith(f'replay {path}: 0 frames read, 0 decoded')
    if 'not a CAN' in content:
        assert report.skipped == [1, 2]


def test_a_corrupt_blf_tail_is_reported_with_the_frames_before_it(tmp_path):
    from boom_roll_bridge.replay import ReplayReport

    path = tmp_path / 'drive.blf'
    write_log(path, _frames(50))
    data = bytearray(path.read_bytes())
    data[200:260] = b'\xff' * 60  # inside the first container's compressed data
    path.write_bytes(bytes(data))
    report = ReplayReport(path)
    list(read_log(path, report))
    assert report.lost and report.truncated.startswith('after frame ')
    assert 'log corrupt after that' in report.summary()


@pytest.mark.parametrize('suffix', ['.blf', '.asc', '.log'])
def test_stamps_beyond_2038_shift_to_a_valid_ros_time_exactly(tmp_path, suffix):
    from boom_roll_bridge.replay import SHIFTED_ORIGIN_S, ReplayReport
    from boom_roll_common.stamps import seconds_to_ns

    t0 = 2459565876.0  # the vehicle log of issue 12 (2047-12)
    path = tmp_path / f'future{suffix}'
    original = _frames(20, t0, 0.013)
    write_log(path, original)
    raw = [seconds_to_ns(f.timestamp) for f in can_read(path)]
    report = ReplayReport(path)
    got = [seconds_to_ns(f.timestamp) for f in read_log(path, report)]
    assert report.offset_s == 1459565876 and len(report.notes) == 1
    assert 'outside ROS time' in report.notes[0] and '-1459565876 s' in report.notes[0]
    assert got[0] // 1_000_000_000 == SHIFTED_ORIGIN_S
    def gaps(ns):
        return [b - a for a, b in zip(ns, ns[1:], strict=False)]

    assert gaps(got) == gaps(raw)  # in integer ns, exact
    assert all(g == r - report.offset_s * 1_000_000_000 for g, r in zip(got, raw, strict=True))


def can_read(path):
    import can

    kwargs = {'relative_timestamp': False} if path.suffix == '.asc' else {}
    with can.LogReader(str(path), **kwargs) as reader:
        return list(reader)


def test_stamps_inside_ros_time_are_kept(tmp_path):
    from boom_roll_bridge.replay import ReplayReport

    path = tmp_path / 'now.blf'
    write_log(path, _frames())
    report = ReplayReport(path)
    assert [f.timestamp for f in read_log(path, report)] == pytest.approx([T0 + 0.01 * i for i in range(5)])
    assert report.offset_s == 0 and report.notes == []


def test_a_directory_is_refused(tmp_path):
    (tmp_path / 'logs.asc').mkdir()
    with pytest.raises(ReplayError, match=r'logs\.asc: neither a CAN log file nor a rosbag2 bag'):
        list(read_log(tmp_path / 'logs.asc'))
