"""FrameSource: what the bridge node receives frames from and sends them to.

The live bus (bus.ManagedBus), a replayed log (replay_feed.ReplayFeed) and ros2_socketcan's
topics (topic_transport) all offer these calls, so the node has one receive path: on a wake-up
it drains the source and hands each frame to the pipeline. No rclpy here.
"""
from __future__ import annotations

from typing import Protocol

import can

from boom_roll_bridge.bus import BusStats


class FrameSource(Protocol):
    """Frames in (drained on the node's thread) and out; faults as events to log."""

    def start(self) -> None:
        """Begin receiving (open the bus, start the replay thread)."""

    def poll(self) -> None:
        """Periodic housekeeping on the node's thread (reconnect after a fault)."""

    def drain(self, max_frames: int = 1000) -> list[can.Message]:
        """The frames received since the last call, oldest first, at most ``max_frames``."""
        ...

    def send(self, frame: can.Message) -> bool:
        """Transmit one frame; False when it did not go out (no bus, a fault)."""
        ...

    def pop_events(self) -> list[str]:
        """Faults and recoveries since the last call, one line each."""
        ...

    def stats(self) -> BusStats | None:
        """Bus health for /diagnostics; None where there is no bus (a replay)."""
        ...

    def close(self) -> None:
        """Stop receiving and release the bus or file (idempotent)."""

    @property
    def connection(self) -> int | None:
        """The number of the current connection (a new one after a reconnect: the J1939 claim
        starts again); None while not connected or where there is none (a replay)."""
        ...
