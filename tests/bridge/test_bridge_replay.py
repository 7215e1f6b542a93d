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
    gaps = [b.timestamp - a.timestamp for a, b in zip(replayed, replayed[1:])]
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


def test_negative_rate_refused(sim_codec):
    with pytest.raises(ValueError, match='replay rate must be >= 0'):
        list(paced(iter(recorded(sim_codec)), -1.0))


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
    ('drive.mp3', b'x', r"drive\.mp3: unsupported CAN log format '\.mp3'"),
    ('corrupt.blf', b'not a blf file at all' * 10, r'corrupt\.blf: (cannot open|corrupt) CAN log'),
])
def test_bad_log_files_named(tmp_path, name, content, match):
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(ReplayError, match=match):
        list(read_log(path))
