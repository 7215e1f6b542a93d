"""What a program's summary says beyond its numbers: the fail-safe share of the run and its
reasons (from controller/status in the program's namespace), and how much of the run its bag holds.

A run spent in fail-safe holds the default current and looks like a quiet run; a bag whose
recorder stopped at the disk reserve looks like a bag. Both are said in the summary.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rclpy.node import Node

from boom_roll_common.failsafe_tally import FailsafeTally
from boom_roll_common.stamps import ns_to_seconds, stamp_ns


class StatusListener(Node):
    """Tallies controller/status (relative: a namespace moves it with the controller's): fail-safe
    ticks by reason, the first and last stamp (ns)."""

    def __init__(self, node_name: str = 'run_summary', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        from boom_roll_msgs.msg import ControllerStatus

        self.tally = FailsafeTally()
        self.first_ns: int | None = None
        self.last_ns: int | None = None
        self.taken = 0
        self.create_subscription(ControllerStatus, 'controller/status', self._on_status, 1000)

    def _on_status(self, msg: Any) -> None:
        self.taken += 1
        stamp = stamp_ns(msg.header.stamp)
        self.tally.add(stamp, bool(msg.failsafe), str(msg.failsafe_reason))
        self.first_ns = stamp if self.first_ns is None else min(self.first_ns, stamp)
        self.last_ns = stamp if self.last_ns is None else max(self.last_ns, stamp)


def bag_end_seconds(bag: Path | None) -> float | None:
    """The log time (s) of the last message the bag holds; None if it holds none or cannot
    be read."""
    if bag is None:
        return None
    from rosbags.rosbag2 import Reader

    from boom_roll_bridge.replay import bag_errors

    try:
        with Reader(bag) as reader:
            return ns_to_seconds(reader.end_time) if reader.message_count else None
    except bag_errors():  # a bag too broken to read holds nothing we can count
        return None


def recording_line(bag: Path, start_s: float, end_s: float, error: str | None,
                   recorded_until: float | None, unit: str = 's') -> str:
    """'bag DIR: 20.00 of 20.00 s recorded', or 'bag DIR: INCOMPLETE, 10.00 of 20.00 s
    recorded: <why>' (times in the run's clock; `unit` e.g. 's sim time')."""
    total = max(0.0, end_s - start_s)
    if error is None:
        return f'bag {bag}: {total:.2f} of {total:.2f} {unit} recorded'
    held = 0.0 if recorded_until is None else min(total, max(0.0, recorded_until - start_s))
    why = error.removeprefix(f'bag {bag}: ')
    return f'bag {bag}: INCOMPLETE, {held:.2f} of {total:.2f} {unit} recorded: {why}'


@dataclass(frozen=True)
class ReplayCut:
    """A replay stopped (SIGINT/SIGTERM) before the end of its log: what it had replayed (the
    bridge's replay line) and what the log holds."""

    replayed: str  # the bridge's 'replay FILE: N frames read, ...'
    log_frames: int
    log_start_s: float
    log_end_s: float

    @classmethod
    def of_log(cls, path: Path, replayed: str) -> ReplayCut:
        """Read `path` once more for its frame count and time span (only after a stop)."""
        from boom_roll_bridge.replay import ReplayError, read_log

        count, first, last = 0, float('nan'), float('nan')
        try:
            for frame in read_log(path):
                first = frame.timestamp if count == 0 else first
                last = frame.timestamp
                count += 1
        except ReplayError:  # it was readable for the replay; what was counted stands
            pass
        return cls(replayed, count, first, last)

    def summary(self) -> str:
        return (f'the replay was interrupted before the end of its log ({self.replayed}; the log '
                f'holds {self.log_frames} frames over {self.log_end_s - self.log_start_s:.2f} s)')
