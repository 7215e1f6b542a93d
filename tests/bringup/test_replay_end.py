"""The end of a vehicle replay: what the bag must hold per topic, what it lost, and what a
node of the graph did not take, each named in the summary with exit 1 (no rclpy)."""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest

from boom_roll_bringup.bag_accounting import Published, accounting_line, expected_counts, shortfalls
from boom_roll_bringup.replay_end import ReplayEnd


@pytest.mark.parametrize('published, expected', [
    (Published(0, 100), 100),  # all after the start: every one
    (Published(3, 10), 7),  # volatile before the start: the recorder may have missed those
    (Published(1, 1, latched=True), 1),  # /tf_static: a late subscriber still gets it
    (Published(5, 6, latched=True, depth=2), 3),  # ... the last `depth` of them
])
def test_what_a_topic_owes_the_bag(published: Published, expected: int) -> None:
    assert published.expected() == expected


def test_a_topic_short_of_what_was_published_is_named_with_both_counts() -> None:
    owed = expected_counts({'/boom/state': Published(0, 100), '/clock': Published(0, 11),
                            '/tf_static': Published(1, 1, latched=True)})
    recorded = {'/boom/state': 97, '/clock': 11, '/tf_static': 1, '/rosout': 4}
    assert [str(s) for s in shortfalls(owed, recorded)] == ['/boom/state 97 of 100']
    assert accounting_line(owed, recorded) == (
        'INCOMPLETE: the bag lost 3 of the messages the graph published: /boom/state 97 of 100', False)
    assert accounting_line(owed, {**recorded, '/boom/state': 100}) == (
        'bag holds every message published: 112 on 3 topics', True)
    assert accounting_line(owed, {})[0].endswith('/boom/state 0 of 100, /clock 0 of 11, /tf_static 0 of 1')


def test_an_empty_bag_after_a_replay_is_exit_1_not_0(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    recorder = SimpleNamespace(written_by_topic=lambda: {'/boom/state': 0, '/clock': 0})
    end = ReplayEnd(True, [], {'/boom/state': 100, '/clock': 11})
    assert end.account(tmp_path / 'bag', recorder, 0) == 1
    assert capsys.readouterr().err.strip() == (
        f'vehicle: bag {tmp_path / "bag"}: INCOMPLETE: the bag lost 111 of the messages the graph '
        'published: /boom/state 0 of 100, /clock 0 of 11')


def test_samples_a_node_did_not_take_are_a_loss(capsys: pytest.CaptureFixture[str]) -> None:
    """A replay faster than the graph: a subscription's queue overflowed; no bag asked."""
    end = ReplayEnd(True, [('controller', 81, 130), ('tf_broadcaster', 51, 100)])
    assert end.account(None, None, 0) == 1
    assert capsys.readouterr().err.strip() == (
        'vehicle: INCOMPLETE: samples published but not taken (the replay outran the graph; '
        '--replay-rate 0 takes every one): controller 81 of 130, tf_broadcaster 51 of 100')


@pytest.mark.parametrize('code', [0, 1])
def test_a_complete_bag_keeps_the_exit_code(tmp_path: Path, code: int, capsys: pytest.CaptureFixture[str]) -> None:
    recorder = SimpleNamespace(written_by_topic=lambda: {'/boom/state': 100})
    assert ReplayEnd(True, [], {'/boom/state': 100}).account(tmp_path / 'bag', recorder, code) == code
    assert capsys.readouterr().out.strip() == (
        f'vehicle: bag {tmp_path / "bag"}: bag holds every message published: 100 on 1 topic')


def test_a_refusal_is_not_accounted(capsys: pytest.CaptureFixture[str]) -> None:
    assert ReplayEnd(False, [('controller', 0, 5)], {'/a': 1}).account(None, None, 2) == 2
    assert capsys.readouterr() == ('', '')
