"""RecorderNode: rosbag2 bags of a running graph (the ``record`` program is cli.py).

Every wanted topic gets a raw subscription once a publisher shows up (its QoS decides ours),
so messages are stored as the CDR bytes that arrived, never re-encoded. The log time of a
message is the node clock when it was taken (sim time under ``use_sim_time``, so a bench
bag lines up with /clock), or its header stamp with ``stamp=header``.
"""
from __future__ import annotations

import importlib
import re
import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING

from rclpy.clock import Clock, ClockType
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
)
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)

from boom_roll_recorder.background import BackgroundWriter
from boom_roll_recorder.errors import RecordingError, TypeNotFoundError
from boom_roll_recorder.typestore import MessageTypes
from boom_roll_recorder.writer import DEFAULT_MIN_FREE_BYTES, BagWriter, StorageFormat

if TYPE_CHECKING:
    from collections.abc import Sequence

    from rclpy.duration import Duration
    from rclpy.subscription import Subscription
    from rclpy.topic_endpoint_info import TopicEndpointInfo

    from boom_roll_recorder.background import WriterStats

# Graph plumbing every node has; recorded only on request. /rosout is not among them:
# `ros2 bag record -a` records it, and so do we.
SYSTEM_TOPICS = frozenset({'/parameter_events'})
_STAMP = struct.Struct('<iI')
_STAMP_BE = struct.Struct('>iI')


class StampSource(Enum):
    """Which time a message is logged at."""

    RECEIVE = 'receive'  # node clock when the callback took it (rosbag2's choice)
    HEADER = 'header'  # header.stamp for types starting with std_msgs/Header, else receive


@dataclass(frozen=True)
class RecorderConfig:
    """What to record and where. Periods in s, sizes in bytes."""

    output: Path
    storage: StorageFormat = StorageFormat.MCAP
    topics: tuple[str, ...] = ()  # empty: every topic of the graph
    exclude: str | None = None  # regex (re.search) on the topic name
    include_system_topics: bool = False  # also /parameter_events; /rosout is not one
    include_hidden_topics: bool = False  # a name part starting with '_'
    qos_depth: int = 1000  # subscription queue per topic: a burst of this many is kept
    discovery_period_s: float = 0.25
    checkpoint_period_s: float = 0.5  # at most this much (plus queues) lost on SIGKILL
    stamp: StampSource = StampSource.RECEIVE
    fsync: bool = True
    min_free_bytes: int = DEFAULT_MIN_FREE_BYTES
    exclude_pattern: re.Pattern[str] | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, 'output', Path(self.output))
        object.__setattr__(self, 'storage', StorageFormat(self.storage))
        object.__setattr__(self, 'stamp', StampSource(self.stamp))
        object.__setattr__(self, 'topics', tuple(self.topics))
        if not 1 <= self.qos_depth <= 100_000:
            raise ValueError(f'qos_depth must be in [1, 100000], got {self.qos_depth}')
        if not 0.01 <= self.discovery_period_s <= 10.0:
            raise ValueError(
                f'discovery_period_s must be in [0.01, 10] s, got {self.discovery_period_s}'
            )
        if not 0.0 < self.checkpoint_period_s <= 1.0:
            raise ValueError(
                f'checkpoint_period_s must be in (0, 1] s, got {self.checkpoint_period_s}'
            )
        try:
            pattern = re.compile(self.exclude) if self.exclude else None
        except re.error as err:
            raise ValueError(f'exclude: invalid regular expression {self.exclude!r}: {err}') from None
        object.__setattr__(self, 'exclude_pattern', pattern)


def _qos_time(duration: Duration) -> QosTime:
    sec, nsec = divmod(int(duration.nanoseconds), 1_000_000_000)
    return QosTime(sec, nsec)


def offered_qos(profile: QoSProfile) -> Qos:
    """A publisher's rclpy QoS as the rosbag2 ``offered_qos_profiles`` entry."""
    return Qos(
        history=QosHistory(int(profile.history)),
        depth=int(profile.depth),
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=_qos_time(profile.deadline),
        lifespan=_qos_time(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=_qos_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def subscription_qos(publishers: Sequence[TopicEndpointInfo], depth: int) -> QoSProfile:
    """Reliable / transient-local only if every publisher offers it (else we match none)."""
    profiles = [p.qos_profile for p in publishers]
    reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
    latched = all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def _message_class(msgtype: str) -> type:
    package, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)  # type: ignore[no-any-return]


def _rihs01(publisher: TopicEndpointInfo) -> str | None:
    """The publisher's type hash as RIHS01_<hex>; None when its RMW reports none."""
    type_hash = publisher.topic_type_hash
    if type_hash.version != 1:
        return None
    return f'RIHS01_{bytes(type_hash.value).hex()}'


def _is_hidden(topic: str) -> bool:
    return any(part.startswith('_') for part in topic.split('/'))


class _TopicRecorder:
    """Raw-subscription callback: stamps and queues the message, then takes what else waits.

    An executor round trip costs ~100-200 us per message in rclpy, the take itself a few:
    draining up to MAX_BATCH queued messages per callback is what lets one Python executor
    record thousands of messages a second. The bound keeps the executor's other callbacks
    (the controller's tick) from waiting more than a few milliseconds behind a burst.
    """

    MAX_BATCH = 256

    def __init__(
        self, write: Callable[[int, int, bytes], bool], topic_id: int, clock: Clock, header: bool
    ) -> None:
        self.write = write
        self.topic_id = topic_id
        self.clock = clock
        self.header = header
        self.subscription: Subscription | None = None
        self.taken = 0  # messages taken from the subscription (handed to the writer or refused)

    def stamp(self, data: bytes) -> int:
        if self.header:
            # CDR: 4 bytes encapsulation (byte 1 odd = little endian), then header.stamp.
            try:
                sec, nsec = (_STAMP if data[1] & 1 else _STAMP_BE).unpack_from(data, 4)
                return int(sec * 1_000_000_000 + nsec)
            except (struct.error, IndexError):
                pass
        return int(self.clock.now().nanoseconds)

    def __call__(self, data: bytes) -> None:
        write, topic_id, stamp = self.write, self.topic_id, self.stamp
        write(topic_id, stamp(data), data)
        self.taken += 1
        sub = self.subscription
        if sub is None:
            return
        try:
            with sub.handle:
                take = sub.handle.take_message
                for _ in range(self.MAX_BATCH - 1):
                    taken = take(sub.msg_type, True)
                    if taken is None:
                        break
                    write(topic_id, stamp(taken[0]), taken[0])
                    self.taken += 1
        except _rclpy.InvalidHandle:
            pass  # destroyed while shutting down


class RecorderNode(Node):
    """Records topics of the graph into a rosbag2 bag; compose it with any other nodes.

    The bag is opened in the constructor (BagOpenError if it cannot be) and closed by
    close() or destroy_node(). After a write failure (disk full) the bag is closed with
    what it held, `error` is set and recording stops; the node itself keeps running.
    """

    def __init__(
        self, config: RecorderConfig, *, node_name: str = 'recorder', **kwargs: object
    ) -> None:
        super().__init__(node_name, **kwargs)  # type: ignore[arg-type]
        self.config = config
        self.error: RecordingError | None = None
        self._types = MessageTypes()
        self._wanted = {self.resolve_topic_name(t) for t in config.topics}
        self._recorded: dict[str, Subscription] = {}
        self._takers: dict[str, _TopicRecorder] = {}
        self._skipped: set[str] = set()
        self._stamp_clock = self.get_clock()
        bag = BagWriter(
            config.output,
            storage=config.storage,
            fsync=config.fsync,
            min_free_bytes=config.min_free_bytes,
        )
        self._writer = BackgroundWriter(
            bag, checkpoint_period_s=config.checkpoint_period_s, on_error=self._on_bag_error
        )
        try:
            self._writer.start()
        except BaseException:
            super().destroy_node()
            raise
        self.get_logger().info(
            f'recording to {config.output} ({config.storage.value}): '
            + (', '.join(sorted(self._wanted)) if self._wanted else 'all topics')
        )
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._discovery = self.create_timer(config.discovery_period_s, self.discover, clock=steady)
        self.discover()

    @property
    def recorded_topics(self) -> list[str]:
        return sorted(self._recorded)

    @property
    def recording(self) -> bool:
        return self._writer.recording

    @property
    def stats(self) -> WriterStats:
        return self._writer.stats

    def taken_by_topic(self) -> dict[str, int]:
        """Messages taken from each recorded topic's subscription so far."""
        return {topic: taker.taken for topic, taker in self._takers.items()}

    def written_by_topic(self) -> dict[str, int]:
        """Messages the bag was given per topic (what it holds once closed)."""
        return self._writer.written_by_topic()

    def wants(self, topic: str) -> bool:
        """Whether `topic` is to be recorded under this configuration."""
        if self._wanted:
            return topic in self._wanted
        if topic in SYSTEM_TOPICS and not self.config.include_system_topics:
            return False
        if _is_hidden(topic) and not self.config.include_hidden_topics:
            return False
        pattern = self.config.exclude_pattern
        return pattern is None or pattern.search(topic) is None

    def discover(self) -> None:
        """Subscribe to wanted topics that have a publisher and no subscription yet."""
        if not self._writer.recording:
            return
        for topic, types in self.get_topic_names_and_types():
            if topic in self._recorded or topic in self._skipped or not self.wants(topic):
                continue
            if len(types) != 1:
                self._skip(topic, f'carries {len(types)} types {types}; a bag topic has one')
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if publishers:
                self._subscribe(topic, types[0], publishers)

    def _skip(self, topic: str, reason: str) -> None:
        self._skipped.add(topic)
        self.get_logger().warning(f'not recording {topic}: {reason}')

    def _subscribe(self, topic: str, msgtype: str, publishers: list[TopicEndpointInfo]) -> None:
        try:
            definition = self._types.definition(msgtype)
            msg_class = _message_class(msgtype)
        except (TypeNotFoundError, ImportError, AttributeError, ValueError) as err:
            self._skip(topic, str(err))
            return
        graph_hashes = {h for p in publishers if (h := _rihs01(p)) is not None}
        if graph_hashes - {definition.rihs01}:
            self.get_logger().warning(
                f'{topic}: installed {msgtype} hash {definition.rihs01} differs from the '
                f"publishers' {sorted(graph_hashes)}; recording with the installed definition"
            )
        topic_id = self._writer.add_topic(
            topic, definition, [offered_qos(p.qos_profile) for p in publishers]
        )
        header = definition.has_header and self.config.stamp is StampSource.HEADER
        callback = self._takers[topic] = self._callback(topic_id, header)
        callback.subscription = self._recorded[topic] = self.create_subscription(
            msg_class,
            topic,
            callback,
            subscription_qos(publishers, self.config.qos_depth),
            raw=True,
        )
        self.get_logger().info(f'recording {topic} [{msgtype}]')

    def _callback(self, topic_id: int, header_stamp: bool) -> _TopicRecorder:
        return _TopicRecorder(self._writer.write, topic_id, self._stamp_clock, header_stamp)

    def _on_bag_error(self, err: RecordingError) -> None:
        # Runs in the writer thread: log and flag only; the executor thread reacts.
        self.error = err
        self.get_logger().error(f'recording stopped: {err}')

    def close(self) -> None:
        """Stop recording and close the bag (complete on disk afterwards); idempotent."""
        self._writer.close()
        if self._writer.error is not None:
            self.error = self._writer.error

    def destroy_node(self) -> None:
        try:
            self.close()
        finally:
            super().destroy_node()
