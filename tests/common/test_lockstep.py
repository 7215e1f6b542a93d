"""The lock-step driver's bookkeeping, on a fake wall clock: the tick grid in integer ns,
which status answers a tick, timeouts and misses."""
from __future__ import annotations

import pytest

from boom_roll_common.lockstep import STAMP_TOLERANCE_NS, LockstepDriver
from boom_roll_common.stamps import seconds_to_ns

PERIOD_NS = 20_000_000


class FakeClock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


@pytest.mark.parametrize('origin_s', [0.0, 1700000000.09, 1700000000.5, 1700000000.1])
def test_ticks_are_exact_periods_from_the_origin_however_large(origin_s: float) -> None:
    driver = LockstepDriver(PERIOD_NS, seconds_to_ns(origin_s))
    ticks = [driver.advance() for _ in range(10_000)]
    assert all(b - a == PERIOD_NS for a, b in zip(ticks, ticks[1:], strict=False))
    assert ticks[-1] == seconds_to_ns(origin_s) + 10_000 * PERIOD_NS
    assert driver.ticks == 10_000 and driver.misses == 0


def test_a_run_with_an_end_finishes_on_the_tick_that_reaches_it() -> None:
    driver = LockstepDriver(PERIOD_NS, end_ns=seconds_to_ns(0.1))
    ticks = []
    while not driver.finished:
        ticks.append(driver.advance())
    assert ticks == [20_000_000, 40_000_000, 60_000_000, 80_000_000, 100_000_000]


@pytest.mark.parametrize('stamp_offset_ns, consumed, answers', [
    (0, 5, True),
    (PERIOD_NS, 7, True),  # a later tick, more samples
    (-STAMP_TOLERANCE_NS, 5, True),  # float-seconds rounding of the status stamp
    (-STAMP_TOLERANCE_NS - 1, 5, False),  # the previous tick's status
    (-PERIOD_NS, 5, False),
    (0, 4, False),  # ticked before the last sample was in
])
def test_which_status_answers_the_tick(stamp_offset_ns: int, consumed: int, answers: bool) -> None:
    driver = LockstepDriver(PERIOD_NS, seconds_to_ns(1700000000.5))
    t_k = driver.advance()
    assert driver.answers(t_k + stamp_offset_ns, consumed, published=5) is answers


def test_nothing_answers_when_nothing_is_awaited() -> None:
    driver = LockstepDriver(PERIOD_NS)
    assert not driver.answers(10**18, 1, 0)
    t_k = driver.advance()
    driver.stop_waiting()
    assert not driver.answers(t_k, 1, 0) and not driver.overdue()


def look_until(driver: LockstepDriver, clock: FakeClock, t: float, every_s: float = 0.05) -> bool:
    """The watchdog's looks every `every_s` up to `t`: whether one found the tick overdue."""
    overdue = False
    while clock.t + every_s < t + 1e-12:
        clock.t += every_s
        overdue = driver.overdue() or overdue
    clock.t = t
    return driver.overdue() or overdue


def test_no_answer_within_the_timeout_is_one_miss() -> None:
    clock = FakeClock()
    driver = LockstepDriver(PERIOD_NS, answer_timeout_s=2.0, monotonic=clock)
    driver.advance()
    assert not look_until(driver, clock, 1.99)
    assert look_until(driver, clock, 2.01)
    assert driver.misses == 1 and driver.awaiting_ns is None
    assert not driver.overdue(), 'a miss is counted once'
    driver.advance()  # the timeout runs from the advance
    assert not driver.overdue()
    assert driver.ticks == 2 and driver.misses == 1


def test_the_answer_timeout_runs_again_from_the_clock() -> None:
    clock = FakeClock()
    driver = LockstepDriver(PERIOD_NS, answer_timeout_s=2.0, monotonic=clock)
    driver.advance()
    assert not look_until(driver, clock, 1.9)  # the samples took long to be acknowledged
    driver.clock_published()
    assert not look_until(driver, clock, 3.9)
    assert look_until(driver, clock, 3.91) and driver.misses == 1


def test_a_stall_of_this_process_is_no_miss() -> None:
    # Descheduled (or stopped) for longer than the timeout: the first look after it credits
    # one gap's worth, and the answer waiting in the queue is taken before the timeout.
    clock = FakeClock()
    driver = LockstepDriver(PERIOD_NS, answer_timeout_s=2.0, monotonic=clock)
    driver.advance()
    clock.t = 5.0
    assert not driver.overdue()
    assert driver.answers(driver.awaiting_ns or 0, 1, 1) and driver.misses == 0
    # Looks a second apart (a starved process) still time out, after the timeout's worth of looks.
    assert not look_until(driver, clock, 5.0 + 7.0, every_s=1.0)
    assert look_until(driver, clock, 5.0 + 8.0, every_s=1.0) and driver.misses == 1


def test_miss_without_a_wait_counts_nothing() -> None:
    driver = LockstepDriver(PERIOD_NS)
    driver.miss()
    assert driver.misses == 0


@pytest.mark.parametrize('kwargs, match', [
    ({'period_ns': 0}, r'lock-step period 0 ns must be > 0'),
    ({'period_ns': PERIOD_NS, 'answer_timeout_s': 0.0}, r'answer timeout 0.0 s must be > 0'),
])
def test_bad_arguments_are_refused_naming_the_value(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        LockstepDriver(**kwargs)
