"""The simulator's side of the CAN bus: sensor samples out as frames, damper commands back in.

With the bridge on the same python-can virtual channel (one process) a bench closes the loop
through CAN: sim -> frames -> bridge -> controller -> bridge -> frames -> sim. No rclpy here.
"""
from __future__ import annotations

import time
from typing import Callable

import can

from boom_roll_bridge.codec import Codec
from boom_roll_common.samples import DamperCommandSample, SensorSample


def open_sim_bus(channel: str, codec: Codec) -> can.BusABC:
    """A virtual bus endpoint for the sim: receives only the command frame, and keeps the
    frame timestamps it sends (the samples' sim-time stamps) instead of wall time."""
    return can.Bus(interface='virtual', channel=channel, preserve_timestamps=True,
                   can_filters=codec.command_filters())


class SimCanEncoder:
    """Send sim samples as frames on ``bus``; read the bridge's command frames back.

    The codec checks every command frame as the damper ECU would (checksum, counter);
    rejected frames are counted in ``codec.stats``. Send failures are counted, not raised.
    """

    def __init__(self, bus: can.BusABC, codec: Codec,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.bus, self.codec, self._clock = bus, codec, clock
        self.frames_sent = 0
        self.send_failures = 0

    def send(self, sample: SensorSample) -> int:
        """Put the frames of one sample on the bus, stamped sample.stamp; returns frames sent."""
        sent = 0
        for frame in self.codec.encode_samples(sample):
            try:
                self.bus.send(frame)
            except can.CanError:
                self.send_failures += 1
                continue
            sent += 1
        self.frames_sent += sent
        return sent

    def poll_command(self, timeout: float) -> DamperCommandSample | None:
        """The next valid command frame within ``timeout`` s (0: only what is queued), or None."""
        deadline = self._clock() + timeout
        while True:
            frame = self.bus.recv(max(0.0, deadline - self._clock()))
            if frame is None:
                return None
            command = self.codec.decode_command(frame)
            if command is not None:
                return command
            if self._clock() >= deadline:
                return None
