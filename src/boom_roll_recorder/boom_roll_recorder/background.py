"""A BagWriter on its own thread, so a slow disk never stalls the executor (no rclpy here).

The recorder shares its executor with the controller in the bench and vehicle programs: a
checkpoint's fsync, or a stalled SD card, must not delay a control tick. Callbacks only
append to a deque (thread-safe, no lock); this thread drains it every `poll_s`, writes, and
checkpoints every `checkpoint_period_s`.
"""
from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Union

from boom_roll_common.guard import contained
from boom_roll_recorder.errors import RecordingError

if TYPE_CHECKING:
    from collections.abc import Sequence

    from rosbags.interfaces import Qos

    from boom_roll_recorder.typestore import TypeDefinition
    from boom_roll_recorder.writer import BagWriter


@dataclass(frozen=True)
class _NewTopic:
    topic_id: int
    topic: str
    definition: TypeDefinition
    qos: tuple[Qos, ...]


_Item = Union[_NewTopic, 'tuple[int, int, bytes]']


@dataclass(frozen=True)
class WriterStats:
    """Counters of a BackgroundWriter (messages)."""

    accepted: int  # handed to write() while recording
    refused: int  # handed to write() after a failure or close: not recorded
    written: int  # given to the bag
    durable: int  # complete on disk at the last checkpoint
    queue_high_water: int  # largest backlog seen by the writer thread


class BackgroundWriter:
    """Runs a :class:`BagWriter` in a thread; write() never blocks on the disk."""

    def __init__(
        self,
        bag: BagWriter,
        *,
        checkpoint_period_s: float = 0.5,
        poll_s: float = 0.02,
        on_error: Callable[[RecordingError], None] | None = None,
    ) -> None:
        if not 0.0 < checkpoint_period_s <= 1.0:
            raise ValueError(
                f'checkpoint_period_s must be in (0, 1] s (at most 1 s may be lost), '
                f'got {checkpoint_period_s}'
            )
        if not 0.0 < poll_s <= checkpoint_period_s:
            raise ValueError(f'poll_s must be in (0, checkpoint_period_s], got {poll_s}')
        self.bag = bag
        self.checkpoint_period_s = checkpoint_period_s
        self.poll_s = poll_s
        self.on_error = on_error
        self.error: RecordingError | None = None
        self._queue: deque[_Item] = deque()
        self._accepting = False
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._next_topic_id = 0
        self._bag_ids: dict[int, int] = {}
        self._topic_names: list[str] = []
        self._written_by_id: list[int] = []
        self._accepted = 0
        self._refused = 0
        self._written = 0
        self._high_water = 0
        self._open_error: RecordingError | None = None

    @property
    def recording(self) -> bool:
        return self._accepting

    @property
    def stats(self) -> WriterStats:
        return WriterStats(
            accepted=self._accepted,
            refused=self._refused,
            written=self._written,
            durable=self.bag.durable_count,
            queue_high_water=self._high_water,
        )

    def written_by_topic(self) -> dict[str, int]:
        """Messages given to the bag per topic (final once closed)."""
        counts: dict[str, int] = {}
        for topic, count in zip(self._topic_names, self._written_by_id, strict=True):
            counts[topic] = counts.get(topic, 0) + count
        return counts

    def start(self, timeout_s: float = 10.0) -> None:
        """Start the thread and open the bag there; a BagOpenError is raised here."""
        if self._thread is not None:
            raise RecordingError(f'bag {self.bag.path}: writer started twice')
        # The thread opens the bag itself: sqlite connections belong to their thread.
        opened = threading.Event()
        self._thread = threading.Thread(
            target=self._run, args=(opened,), name=f'bag-writer:{self.bag.path.name}', daemon=True
        )
        self._thread.start()
        if not opened.wait(timeout_s):
            raise RecordingError(f'bag {self.bag.path}: not opened within {timeout_s} s')
        if self._open_error is not None:
            self._thread.join()
            self._thread = None
            raise self._open_error

    def add_topic(self, topic: str, definition: TypeDefinition, qos: Sequence[Qos] = ()) -> int:
        """Queue a new topic; returns the id for write() (valid at once)."""
        topic_id = self._next_topic_id
        self._next_topic_id += 1
        # Before the topic's first message can be queued, so the writer thread finds its slot.
        self._topic_names.append(topic)
        self._written_by_id.append(0)
        self._queue.append(_NewTopic(topic_id, topic, definition, tuple(qos)))
        return topic_id

    def write(self, topic_id: int, timestamp_ns: int, data: bytes) -> bool:
        """Queue one message; False (message not recorded) once stopped or failed."""
        if not self._accepting:
            self._refused += 1
            return False
        self._queue.append((topic_id, timestamp_ns, data))
        self._accepted += 1
        return True

    def close(self, timeout_s: float = 10.0) -> None:
        """Stop accepting, write what is queued, close the bag, join the thread."""
        self._accepting = False
        thread, self._thread = self._thread, None
        if thread is None:
            return
        self._stop.set()
        thread.join(timeout_s)
        if thread.is_alive():
            raise RecordingError(
                f'bag {self.bag.path}: writer thread did not finish within {timeout_s} s'
            )

    def _run(self, opened: threading.Event) -> None:
        try:
            self.bag.open()
        except RecordingError as err:
            self._open_error = err
            return
        finally:
            self._accepting = self._open_error is None
            opened.set()
        next_checkpoint = time.monotonic() + self.checkpoint_period_s
        with contained(self._failed):  # the thread must report, never die silently
            while True:
                stopping = self._stop.wait(self.poll_s)
                self._drain()
                if stopping:
                    break
                now = time.monotonic()
                if now >= next_checkpoint:
                    self.bag.checkpoint()
                    next_checkpoint = now + self.checkpoint_period_s
            self.bag.close()

    def _failed(self, exc: Exception) -> None:
        err = exc if isinstance(exc, RecordingError) else RecordingError(
            f'bag {self.bag.path}: writer failed: {exc!r}'
        )
        self._accepting = False
        self._queue.clear()
        # After an arbitrary failure the first error is the one to report, whatever a second
        # close raises.
        with contained(lambda _second: None):
            self.bag.close()
        self.error = err
        if self.on_error is not None:
            self.on_error(err)

    def _drain(self) -> None:
        queue = self._queue
        self._high_water = max(self._high_water, len(queue))
        bag_ids = self._bag_ids
        written_by_id = self._written_by_id
        write = self.bag.write
        while queue:
            item = queue.popleft()
            if type(item) is tuple:
                bag_id = bag_ids.get(item[0])
                if bag_id is not None:
                    write(bag_id, item[1], item[2])
                    self._written += 1
                    written_by_id[item[0]] += 1
            else:
                assert isinstance(item, _NewTopic)
                bag_ids[item.topic_id] = self.bag.add_topic(item.topic, item.definition, item.qos)
