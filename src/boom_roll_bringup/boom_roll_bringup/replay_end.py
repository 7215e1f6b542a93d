"""The end of a vehicle replay: settle the graph, then account for every message.

When the log's last frame has gone through the bridge, the messages it caused are still on
their way: queued for the controller, the TF broadcaster, the replay clock and the recorder,
which one SingleThreadedExecutor serves one callback at a time, node after node, the recorder
last. A wall-clock wait for them ran out on a loaded machine before the executor had reached
the recorder once, and the bag held nothing. So the end is counted instead: the graph has
settled when the recorder has taken every message the graph's nodes published (publish_counts)
and for QUIET_SPINS executor spins in a row nothing was published or taken.

Then what is owed is named: a helper node that took fewer samples than were published (the
replay outran the graph: a subscription's queue overflowed) and a bag that holds fewer
messages than were published on a topic (bag_accounting) are losses, exit 1.
"""
from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from boom_roll_bringup.bag_accounting import accounting_line, expected_counts
from boom_roll_bringup.publish_counts import PublishCounts
from boom_roll_common.program import spin_once

SETTLE_TIMEOUT_S = 30.0
# Spins in a row with nothing published or taken: more than one executor cycle (one callback
# per ready entity of every node), so a queued message anywhere would have moved a count.
QUIET_SPINS = 50


@dataclass(frozen=True)
class Consumer:
    """A node of the graph that must take every sample published on `topics`."""

    name: str
    taken: Callable[[], int]
    topics: tuple[str, ...]

    @classmethod
    def of(cls, node: Any, topics: Sequence[str]) -> Consumer:
        """A node counting what it took in its `taken` attribute."""
        return cls(node.get_name(), lambda: int(node.taken), tuple(topics))

    def resolved(self, node: Any) -> Consumer:
        """The same, its topics resolved in `node`'s namespace."""
        return Consumer(self.name, self.taken, tuple(node.resolve_topic_name(t) for t in self.topics))


@dataclass
class ReplayEnd:
    """What the graph published and its consumers took when it had settled."""

    settled: bool
    missed: list[tuple[str, int, int]] = field(default_factory=list)  # name, taken, published
    expected: dict[str, int] | None = None  # per topic, what the bag must hold (None: no bag)

    def account(self, bag: Path | None, recorder: Any, code: int) -> int:
        """Print what was lost (or that the bag holds everything); `code`, or 1 for a loss."""
        if code == 2:
            return code
        lost = False
        if self.missed:
            lost = True
            print('vehicle: INCOMPLETE: samples published but not taken (the replay outran the graph; '
                  '--replay-rate 0 takes every one): '
                  + ', '.join(f'{name} {taken} of {published}' for name, taken, published in self.missed),
                  file=sys.stderr)
        if self.expected is not None and bag is not None:
            line, complete = accounting_line(self.expected, recorder.written_by_topic())
            print(f'vehicle: bag {bag}: {line}', file=sys.stdout if complete else sys.stderr)
            lost = lost or not complete
        return code or (1 if lost else 0)


def end_replay(executor: Any, context: Any, counts: PublishCounts, recorder: Any,
               consumers: Sequence[Consumer], timeout_s: float = SETTLE_TIMEOUT_S) -> ReplayEnd:
    """Spin until the graph has settled (or `timeout_s` of wall time), then what each consumer
    missed and what the bag must hold. Counted before the stop: a deactivation's fail-safe
    command goes out after the executor stopped and is not the replay's."""
    def owed() -> dict[str, int]:
        return {} if recorder is None else expected_counts(counts.published(recorder.recorded_topics))

    def caught_up() -> bool:
        taken = {} if recorder is None else recorder.taken_by_topic()
        return all(taken.get(topic, 0) >= n for topic, n in owed().items())

    def activity() -> int:
        took = sum(c.taken() for c in consumers)
        recorded = 0 if recorder is None else sum(recorder.taken_by_topic().values())
        return sum(counts.counts.values()) + took + recorded

    settled = settle(executor, context, caught_up, activity, timeout_s)
    if not settled:
        print(f'vehicle: the graph had not settled {timeout_s:g} s after the end of the replay',
              file=sys.stderr)
    missed = [(c.name, taken, published) for c in consumers
              if (taken := c.taken()) < (published := sum(counts.counts[t] for t in c.topics))]
    return ReplayEnd(settled, missed, None if recorder is None else owed())


def settle(executor: Any, context: Any, caught_up: Callable[[], bool], activity: Callable[[], int],
           timeout_s: float) -> bool:
    """Spin until `caught_up()` has held for QUIET_SPINS spins in a row while `activity()` (a
    count of everything published and taken) stood still. False after `timeout_s` of wall time
    or a stop."""
    deadline = time.monotonic() + timeout_s
    quiet, last = 0, -1
    while time.monotonic() < deadline and spin_once(executor, context, 0.01):
        now = activity()
        quiet = quiet + 1 if now == last and caught_up() else 0
        last = now
        if quiet >= QUIET_SPINS:
            return True
    return False
