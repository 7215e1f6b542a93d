"""read_log's time-order stage (replay._in_time_order) against a reference built on a heap: the
same frames handed on in the same order, the same counts and notes, for logs in order, shuffled
within the reorder window, with equal stamps, jumping back beyond it, and with more frames held
than the buffer keeps."""
from __future__ import annotations

import heapq
import math
import random
from collections.abc import Iterator
from pathlib import Path

import can
import pytest

from boom_roll_bridge import replay
from boom_roll_bridge.replay import ReplayReport

LOG = Path('log.blf')


def reference(frames: list[can.Message], report: ReplayReport, window_s: float,
              max_frames: int) -> Iterator[can.Message]:
    """Every frame through a heap of (time, file position); the oldest handed on once it is
    window_s older than the newest or more than max_frames are held; one older than a frame
    handed on stops the replay there."""
    held: list[tuple[float, int, can.Message]] = []
    newest = handed = -math.inf
    back = 0.0
    for seq, msg in enumerate(frames):
        t = msg.timestamp
        if report.out_of_order or t < handed:
            if not report.out_of_order:
                while held:
                    yield heapq.heappop(held)[2]
                report.notes.append(f'stop at {t:.6f} after {handed:.6f}')
            report.out_of_order += 1
            continue
        if t < newest:
            report.sorted_frames += 1
            back = max(back, newest - t)
        newest = max(newest, t)
        heapq.heappush(held, (t, seq, msg))
        while held and (held[0][0] <= newest - window_s or len(held) > max_frames):
            handed = held[0][0]
            yield heapq.heappop(held)[2]
    while held:
        yield heapq.heappop(held)[2]
    report.notes.append(f'sorted {report.sorted_frames} by {back:.6f}')


def frames_at(times: list[float]) -> list[can.Message]:
    return [can.Message(timestamp=t, arbitration_id=k, data=b'') for k, t in enumerate(times)]


def logs() -> dict[str, list[float]]:
    rng = random.Random(3)
    in_order = [k * 0.004 for k in range(2000)]
    shuffled = [t + rng.uniform(-0.9, 0.0) for t in in_order]
    nearly = [t + rng.uniform(-0.03, 0.0) for t in in_order]  # a few frames: the held-frames cap decides
    equal = [round(t, 1) for t in shuffled]  # runs of equal stamps, shuffled
    jump = in_order[:900] + [in_order[100]] + in_order[900:]
    late = in_order[:1500] + [t - 1.5 for t in in_order[1500:]]
    return {'in order': in_order, 'shuffled in the window': shuffled, 'a few frames apart': nearly,
            'equal stamps': equal,
            'one frame far back': jump, 'a tail beyond the window': late}


@pytest.mark.parametrize('name', list(logs()))
@pytest.mark.parametrize('max_frames', [replay.REORDER_MAX_FRAMES, 3])
def test_time_order_equals_the_heap_reference(name: str, max_frames: int,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(replay, 'REORDER_MAX_FRAMES', max_frames)
    monkeypatch.setattr(replay, '_COMPACT_AT', 50)  # compaction happens often in a short log
    frames = frames_at(logs()[name])
    ours, theirs = ReplayReport(LOG), ReplayReport(LOG)
    got = [m.arbitration_id for m in replay._in_time_order(iter(frames), LOG, ours, 1.0)]
    want = [m.arbitration_id for m in reference(frames, theirs, 1.0, max_frames)]
    assert got == want
    assert (ours.sorted_frames, ours.out_of_order) == (theirs.sorted_frames, theirs.out_of_order)
    assert len(ours.notes) == len(theirs.notes) - (not theirs.sorted_frames)
    if name != 'in order':
        assert ours.sorted_frames or ours.out_of_order, 'nothing out of order: vacuous'
