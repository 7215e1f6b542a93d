"""Counts what a composed graph's own nodes publish, per topic, for the end-of-run accounting.

The composer taps every publisher of its nodes once they are all made (each publisher's
`publish` is wrapped on that instance; a publish that raises is not counted), takes a
snapshot when the replay starts and the counts when the graph has settled. The nodes are
untouched otherwise: the bridge's and controller's own code does not count for this.
"""
from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable
from typing import Any

from rclpy.qos import DurabilityPolicy

from boom_roll_bringup.bag_accounting import Published


class PublishCounts:
    """Messages published per topic (resolved names) by the tapped nodes."""

    def __init__(self) -> None:
        self.counts: Counter[str] = Counter()
        self._start: Counter[str] = Counter()
        self._latched: dict[str, tuple[bool, int]] = {}

    def tap(self, nodes: Iterable[Any]) -> PublishCounts:
        """Count every publisher `nodes` have now; returns self."""
        for node in nodes:
            for pub in node.publishers:
                self._wrap(pub)
        return self

    def _wrap(self, pub: Any) -> None:
        topic = pub.topic_name
        qos = pub.qos_profile
        latched, depth = self._latched.get(topic, (True, 1 << 30))
        self._latched[topic] = (latched and qos.durability == DurabilityPolicy.TRANSIENT_LOCAL,
                                min(depth, int(qos.depth)))
        publish: Callable[[Any], None] = pub.publish
        counts = self.counts

        def counted(msg: Any) -> None:
            publish(msg)
            counts[topic] += 1

        pub.publish = counted

    def add(self, published: dict[str, int]) -> None:
        """Publications a node made before it was tapped (in its constructor)."""
        self.counts.update(published)

    def mark_start(self) -> None:
        """What was published so far counts as before the start."""
        self._start = Counter(self.counts)

    def published(self, topics: Iterable[str]) -> dict[str, Published]:
        """`topics`' publications (those tapped: other topics are left out), as now."""
        return {topic: Published(self._start[topic], self.counts[topic], *self._latched[topic])
                for topic in topics if topic in self._latched}
