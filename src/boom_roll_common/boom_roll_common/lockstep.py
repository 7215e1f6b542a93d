"""The driver side of the lock-step protocol (docs/architecture.md), without ROS.

A driver (the sim node, the vehicle's replay of a log) moves time one control period at a
time: t_k = origin + k * period, in integer nanoseconds, so the ticks sit exactly on the
controller timer's grid whatever the origin (float seconds near 1.7e9 s carry only ~0.2 us,
and a /clock 1 ns short of the grid gives no tick). After each step it waits for the
controller's answer for t_k, with a wall-clock timeout for a controller that never answers.
The ROS edge (/clock, /controller/status, the watchdog timer) is `lockstep_node`.

The timeout counts the wall time between the watchdog's looks, each gap at most
MAX_LOOK_GAP_S: a longer gap means this process was not running (a loaded machine, a stopped
process), and a controller on the same executor, or one whose answer waits in this process's
queue, had no more chance to answer than the driver had to look. A controller that is really
gone still times out, after the timeout's worth of looks.
"""
from __future__ import annotations

import time
from collections.abc import Callable

# The controller stamps its status through float seconds: near 1.7e9 s that is up to ~0.2 us
# off the /clock it ticked at. Far below any control period.
STAMP_TOLERANCE_NS = 1_000
# The most one look at the timeout credits (the watchdog looks every 0.05 s when it can).
MAX_LOOK_GAP_S = 0.25


class LockstepDriver:
    """Ticks, answers and misses of one lock-step run (times in integer ns).

    `period_ns`: the control period; `origin_ns`: t_0 (the first tick is t_1);
    `end_ns`: the run is over once a tick reaches it (None: the caller says when);
    `answer_timeout_s`: wall seconds to wait for an answer, as `overdue()` counts them;
    `monotonic`: the wall clock.
    """

    def __init__(self, period_ns: int, origin_ns: int = 0, end_ns: int | None = None,
                 answer_timeout_s: float = 2.0,
                 monotonic: Callable[[], float] = time.monotonic) -> None:
        if period_ns <= 0:
            raise ValueError(f'lock-step period {period_ns} ns must be > 0')
        if not answer_timeout_s > 0.0:
            raise ValueError(f'lock-step answer timeout {answer_timeout_s!r} s must be > 0')
        self.period_ns, self.origin_ns, self.end_ns = int(period_ns), int(origin_ns), end_ns
        self.answer_timeout_s = answer_timeout_s
        self._monotonic = monotonic
        self.ticks = 0  # periods advanced (/clock steps)
        self.misses = 0  # periods that ended on the timeout instead of an answer
        self.awaiting_ns: int | None = None  # the tick waiting for its answer
        self._waited = 0.0  # wall s credited to the awaited answer so far
        self._looked = 0.0  # when overdue() last looked (or the wait started)

    @property
    def now_ns(self) -> int:
        """The latest tick (t_0 before the first)."""
        return self.origin_ns + self.ticks * self.period_ns

    @property
    def finished(self) -> bool:
        return self.end_ns is not None and self.now_ns >= self.end_ns

    def advance(self) -> int:
        """Step to the next tick and start waiting for its answer; returns t_k (ns)."""
        self.ticks += 1
        self.awaiting_ns = self.now_ns
        self._start_wait()
        return self.awaiting_ns

    def _start_wait(self) -> None:
        self._waited, self._looked = 0.0, self._monotonic()

    def clock_published(self) -> None:
        """/clock = t_k is out: the answer's timeout runs from now (the wait before, for the
        samples to be delivered, had its own)."""
        self._start_wait()

    def answers(self, stamp_ns: int, consumed: int, published: int) -> bool:
        """A controller status stamped `stamp_ns` that has taken `consumed` of the `published`
        samples answers the awaited tick: it ticked there having seen every sample."""
        return (self.awaiting_ns is not None
                and stamp_ns + STAMP_TOLERANCE_NS >= self.awaiting_ns and consumed >= published)

    def stop_waiting(self) -> None:
        """The answer is in (or the run is over): nothing is awaited until the next advance."""
        self.awaiting_ns = None

    def overdue(self) -> bool:
        """No answer within the timeout, counting the time since the last look (at most
        MAX_LOOK_GAP_S of it); counts the miss (the caller goes on without one)."""
        if self.awaiting_ns is None:
            return False
        now = self._monotonic()
        self._waited += min(now - self._looked, MAX_LOOK_GAP_S)
        self._looked = now
        if self._waited <= self.answer_timeout_s:
            return False
        self.miss()
        return True

    def miss(self) -> None:
        """Give up on the awaited tick (timeout, or no controller on the graph)."""
        if self.awaiting_ns is not None:
            self.misses += 1
            self.awaiting_ns = None
