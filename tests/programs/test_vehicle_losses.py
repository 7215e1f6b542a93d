"""The vehicle's summary counts every loss: ticks without a controller answer and a replay cut
short are exit 1 and named with their count; a clean run is exit 0."""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest

from boom_roll_bringup.run_summary import ReplayCut
from boom_roll_bringup.vehicle import _summarize
from boom_roll_common.failsafe_tally import FailsafeTally


def _summary() -> SimpleNamespace:
    return SimpleNamespace(tally=FailsafeTally(), first_ns=None, last_ns=None)


@pytest.mark.parametrize('misses, code', [(0, 0), (3, 1)])
def test_ticks_without_an_answer_are_a_loss(misses: int, code: int, capsys: pytest.CaptureFixture[str]) -> None:
    driver = SimpleNamespace(ticks=150, misses=misses, answer_timeout_s=2.0)
    assert _summarize(_summary(), None, None, 0, driver) == code
    out, err = capsys.readouterr()
    line = f'vehicle: lock-step: 150 ticks, {misses} without a controller answer within 2 s'
    assert line in (err if misses else out)


def test_a_replay_cut_short_is_a_loss_naming_what_the_log_held(capsys: pytest.CaptureFixture[str]) -> None:
    cut = ReplayCut('replay x.blf: 10 frames read', 750, 1.7e9, 1.7e9 + 3.0)
    assert _summarize(_summary(), None, None, 0, None, cut) == 1
    assert capsys.readouterr().err.strip() == (
        'vehicle: INCOMPLETE: the replay was interrupted before the end of its log '
        '(replay x.blf: 10 frames read; the log holds 750 frames over 3.00 s)')


def test_a_replay_cut_before_the_first_status_still_names_the_bag_incomplete(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A stop so early that no controller status came: the bag line is not left out."""
    cut = ReplayCut('replay x.blf: 3 frames read', 5000, 1.7e9, 1.7e9 + 19.99)
    bag = tmp_path / 'bag'
    assert _summarize(_summary(), bag, None, 0, None, cut) == 1
    assert capsys.readouterr().err.splitlines()[-1] == (
        f'vehicle: bag {bag}: INCOMPLETE, 0.00 of 19.99 s recorded: the replay was interrupted '
        "before the end of its log, before the controller's first status")


def test_a_replay_cut_reads_the_logs_span(sim_can_log: Path) -> None:
    import can

    stamps = [frame.timestamp for frame in can.LogReader(str(sim_can_log))]
    cut = ReplayCut.of_log(sim_can_log, 'r')
    assert (cut.log_frames, cut.log_start_s, cut.log_end_s) == (len(stamps), stamps[0], stamps[-1])
