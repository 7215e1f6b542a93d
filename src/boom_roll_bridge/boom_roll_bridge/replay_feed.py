"""ReplayFeed: a replayed CAN log (or bag) as the bridge's frame source, and what it lost.

The replay thread (replay.ReplaySource) paces the log's frames into a bounded queue; a file
can wait for a slow consumer, so a full queue blocks the thread instead of dropping. The node
drains it like the live bus (frame_source.FrameSource). Nothing can be sent: a log has no bus.

What a composer (``vehicle``) reads at the end: `summary(stats)` (one line, and whether
everything was replayed), `exit_code(stats)` (0 all replayed, 1 a loss or no usable frame, 2
unreadable), `outcome(stats)` (that code and the line to print, also for a replay stopped
before its end), and `losses()`, the counts by name: ``bad`` lines or messages, ``skipped``
lines, ``truncated`` (1: the log ends mid-block, mid-line or corrupt), ``missing`` (frames a
cut-short .blf's header counts but the file lacks), ``out_of_order`` (frames not replayed
because the replay stopped at one older than a frame already replayed). A file that cannot be
read at all is refused when the feed is made (ReplayError). No rclpy here.
"""
from __future__ import annotations

import queue
from collections.abc import Callable, Iterator

import can

from boom_roll_bridge.bus import BoundedQueueListener, BusStats
from boom_roll_bridge.codec import DecodeStats
from boom_roll_bridge.replay import ReplaySource, probe


class ReplayFeed:
    """The frames of ``path`` at ``rate`` (0: as fast as possible) for the node to drain;
    ``on_ready`` wakes the node's thread. ReplayError (from the constructor) names a file that
    cannot be replayed at all."""

    def __init__(self, path: str, rate: float, *, queue_size: int, on_ready: Callable[[], None],
                 topic: str = '') -> None:
        self.listener = BoundedQueueListener(queue_size, on_ready)
        self._on_ready = on_ready
        self.replay = ReplaySource(path, rate, self._put, topic=topic)
        probe(path, topic)  # an unreadable file is a refusal at configure, not a log line later
        self.label = path
        self._notes_seen = 0

    def _put(self, frame: can.Message) -> None:
        q = self.listener.queue
        while not self.replay.stopping:
            try:
                q.put(frame, timeout=0.1)
            except queue.Full:  # look at stopping again, then retry
                continue
            self.listener.received += 1
            self._on_ready()
            return

    # --- FrameSource ----------------------------------------------------------------------
    def start(self) -> None:
        """Nothing to open: the replay thread starts with `start_replay` (a composer may first
        let its other nodes connect)."""

    def start_replay(self) -> None:
        if not self.replay.started:
            self.replay.start()

    @property
    def started(self) -> bool:
        return self.replay.started

    def poll(self) -> None:
        """Nothing to reconnect."""

    def drain(self, max_frames: int = 1000) -> list[can.Message]:
        return self.listener.drain(max_frames)

    def send(self, frame: can.Message) -> bool:
        return False  # a log has no bus

    def pop_events(self) -> list[str]:
        """The replay's notes (a shifted time base, frames out of order) not yet returned."""
        notes = self.replay.report.notes
        new = notes[self._notes_seen:]
        self._notes_seen = len(notes)
        return list(new)

    def stats(self) -> BusStats | None:
        return None

    @property
    def connection(self) -> int | None:
        return None  # a log has no bus to claim an address on

    def close(self) -> None:
        self.replay.stop()

    # --- the replay's outcome -------------------------------------------------------------
    def frames_of_log(self) -> Iterator[can.Message]:
        """The log's frames for a composer that paces them itself (lock-step); what was read
        lands in the same report as the threaded replay's."""
        return self.replay.frames_of_log()

    @property
    def read_to_end(self) -> bool:
        """The reader has finished (the end of the log, or an error)."""
        return self.replay.report.finished or self.replay.error is not None

    @property
    def finished(self) -> bool:
        """The log has been read to its end and every frame of it drained."""
        return self.replay.done and self.listener.queue.empty()

    @property
    def error(self) -> Exception | None:
        """The ReplayError that made the log unreadable, if any."""
        return self.replay.error

    def outcome(self, stats: DecodeStats) -> tuple[int, str]:
        """The exit code of a replay run and, when it is not 0, the line that says why: the
        summary, or that it stopped before the end of the log."""
        if not self.finished and self.error is None:
            return 1, (f'stopped before the end of the replay: {self.replay.frames} frames of '
                       f'{self.label} replayed')
        code = self.exit_code(stats)
        return code, '' if code == 0 else self.summary(stats)[0]

    def losses(self) -> dict[str, int]:
        """What of the log did not reach the bridge, by name (0 for none): ``bad`` lines or
        messages, ``skipped`` lines, ``truncated`` (1: the log ends mid-block or corrupt),
        ``out_of_order`` frames (sorted or stopped at, see the report's notes)."""
        return self.replay.report.losses()

    def summary(self, stats: DecodeStats) -> tuple[str, bool]:
        """The replay's one-line summary, and whether it replayed everything: False when no
        frame decoded or a line/frame of the log was lost."""
        report = self.replay.report
        text = report.summary(stats.decoded, stats.unknown_id, stats.wrong_length + stats.undecodable)
        if self.replay.error is not None:
            return f'{text}; {self.replay.error}', False
        if stats.decoded == 0:
            return f'{text}; no usable frame in the log', False
        return text, not report.lost

    def exit_code(self, stats: DecodeStats) -> int:
        """0 all replayed, 1 something lost or no usable frame, 2 the log could not be read."""
        if self.replay.error is not None:
            return 2
        return 0 if self.summary(stats)[1] else 1

