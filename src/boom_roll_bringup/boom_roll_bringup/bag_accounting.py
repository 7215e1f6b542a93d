"""What a composed graph's bag must hold: the messages its own publishers published, per topic.

A replay ends by itself, so at its end every message the graph's nodes published is either
in the bag or lost. `expected_counts` says how many each topic's bag record must hold, given
what was published before the replay started (the recorder may have subscribed after those)
and after; `shortfalls` compares that with what the recorder wrote; `accounting_line` is the
summary's line. No rclpy here.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class Published:
    """One topic's publications: before the replay started, in all, and whether a late
    subscriber still gets the earlier ones (transient local, up to `depth` of them)."""

    before_start: int
    total: int
    latched: bool = False
    depth: int = 1

    def expected(self) -> int:
        """How many of them a recorder subscribed before the start must hold. Volatile
        messages published before the start may have gone out before its subscription
        matched: those are not counted against it."""
        after = self.total - self.before_start
        if self.latched:
            return min(self.before_start, self.depth) + after
        return after


@dataclass(frozen=True)
class Shortfall:
    """A topic whose bag record holds fewer messages than were published."""

    topic: str
    recorded: int
    expected: int

    def __str__(self) -> str:
        return f'{self.topic} {self.recorded} of {self.expected}'


def expected_counts(published: Mapping[str, Published]) -> dict[str, int]:
    """Per topic, the messages the bag must hold."""
    return {topic: p.expected() for topic, p in published.items()}


def shortfalls(expected: Mapping[str, int], recorded: Mapping[str, int]) -> list[Shortfall]:
    """The topics (sorted) whose recorded count is below what was expected."""
    return [Shortfall(topic, recorded.get(topic, 0), want)
            for topic, want in sorted(expected.items()) if recorded.get(topic, 0) < want]


def accounting_line(expected: Mapping[str, int], recorded: Mapping[str, int]) -> tuple[str, bool]:
    """The summary's line on the bag's contents, and whether it holds everything published:
    'bag holds every message published: 1234 on 9 topics' or
    'INCOMPLETE: the bag lost messages the graph published: /boom/state 97 of 100, ...'."""
    short = shortfalls(expected, recorded)
    if short:
        lost = sum(s.expected - s.recorded for s in short)
        return (f'INCOMPLETE: the bag lost {lost} of the messages the graph published: '
                + ', '.join(str(s) for s in short), False)
    total = sum(expected.values())
    topics = f'{len(expected)} topic' + ('' if len(expected) == 1 else 's')
    return f'bag holds every message published: {total} on {topics}', True
