"""FailsafeTally: the fail-safe share of a run and its reasons, one entry per tick."""
from __future__ import annotations

import math

from boom_roll_common.failsafe_tally import FailsafeTally


def test_share_and_reasons_count_each_tick_once() -> None:
    tally = FailsafeTally()
    for k in range(10):
        tally.add(k * 20_000_000, k < 3, 'chassis state: stale' if k < 3 else '')
        if k in (3, 9):  # a second status in the tick: still one tick, the last one counts
            tally.add(k * 20_000_000, k == 3, 'chassis state: stale')
    assert (tally.ticks, tally.failsafe_ticks) == (10, 4)
    assert tally.share == 0.4
    assert tally.reasons() == {'chassis state: stale': 4}
    assert tally.summary() == ('fail-safe 40.0 % of the run (4 of 10 ticks): '
                               'chassis state: stale (4 ticks)')


def test_reasons_are_counted_apart_the_most_frequent_first() -> None:
    tally = FailsafeTally()
    for k, reason in enumerate(['a', 'b', 'b', '', 'b']):
        tally.add(k, True, reason)
    assert tally.reasons() == {'b': 3, 'a': 1, '(no reason given)': 1}
    assert tally.share == 1.0


def test_a_run_without_fail_safe_says_so_and_one_without_status_says_unknown() -> None:
    tally = FailsafeTally()
    assert math.isnan(tally.share)
    assert tally.summary() == 'fail-safe: unknown (no /controller/status received)'
    tally.add(1, False, '')
    assert tally.summary() == 'fail-safe 0.0 % of the run (0 of 1 ticks)'
