"""The bridge's frame pipeline, without ROS: a received frame in, what to publish out; a
damper command in, the frame to send out.

In: the CAN log (if any) gets the frame, its raw fields are made for can/rx, the J1939 link
sees it first (a contention is answered before anything else), the codec decodes it into the
samples it completes. Out: the command is encoded, sent from the claimed J1939 address (and
only once claimed), and checked against the TX whitelist: nothing but the configured command
frame may reach the bus. The node calls `receive` once per frame and `command_frame` once per
command, and publishes or sends what they return.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import can

from boom_roll_bridge.codec import Codec
from boom_roll_bridge.errors import BridgeError
from boom_roll_bridge.j1939_link import AddressLink
from boom_roll_bridge.raw_frames import FrameError, FrameFields, to_fields
from boom_roll_common.samples import DamperCommandSample

# What a frame's content can make the codec raise beyond its own counting (a signal value
# the mapping cannot convert): counted as undecodable, never fatal.
DECODE_ERRORS = (BridgeError, ValueError, TypeError, LookupError, ArithmeticError)


@dataclass
class Received:
    """What one received frame gives: its raw fields for can/rx (None: not publishable,
    ``raw_error`` says why, or raw publishing off), the samples it completes, and why it
    could not be decoded ('' when it could)."""

    raw: FrameFields | None = None
    raw_error: str = ''
    samples: list[object] = field(default_factory=list)
    decode_error: str = ''


class Pipeline:
    """Frames in, samples out; commands in, frames out (see the module note).

    ``log``: a python-can Listener for every frame received and sent (None: no log);
    ``link``: the J1939 address claim (None: off); ``channel``: can/rx's frame_id where the
    frame names none; ``raw``: make raw fields at all."""

    def __init__(self, codec: Codec, *, channel: str, link: AddressLink | None = None,
                 log: can.Listener | None = None, raw: bool = True) -> None:
        self.codec, self.channel, self.link, self.log, self.raw = codec, channel, link, log, raw
        self.latest_stamp = 0.0  # the latest received frame's time (a replay's clock)

    def receive(self, frame: can.Message, *, publishing: bool) -> Received:
        """One received frame through the pipeline; ``publishing``: the node is active (raw
        fields are made only then)."""
        if frame.timestamp > self.latest_stamp:
            self.latest_stamp = frame.timestamp
        if self.log is not None:
            self.log.on_message_received(frame)
        out = Received()
        if publishing and self.raw:
            try:
                out.raw = to_fields(frame, self.channel)
            except FrameError as exc:  # what Frame cannot hold: counted by the node
                out.raw_error = str(exc)
        if self.link is not None:
            self.link.on_frame(frame)  # before the codec: a contention is answered first
        try:
            out.samples = list(self.codec.decode_all(frame))
        except DECODE_ERRORS as exc:
            self.codec.stats.undecodable += 1
            out.decode_error = f'{type(exc).__name__}: {exc}'
        return out

    def withhold_samples(self) -> bool:
        """True while samples must not be published (J1939: the address cannot be claimed)."""
        return self.link is not None and self.link.withhold_sample()

    def command_frame(self, command: DamperCommandSample, now: float) -> can.Message | None:
        """The frame that carries ``command``, or None when it may not go out (address not
        claimed, not the whitelisted command id). BridgeError: the command cannot be encoded."""
        frame = self.codec.encode_command(command, timestamp=now)
        if self.link is not None:  # from the claimed address, and only once claimed
            sendable = self.link.outgoing(frame)
            if sendable is None:
                return None
            frame = sendable
        # Defence in depth: nothing but the configured command frame may reach the bus.
        if not self.codec.is_command_id(frame.arbitration_id, frame.is_extended_id):
            return None
        return frame

    def sending(self, frame: can.Message) -> None:
        """A frame about to be transmitted (the command or the claim's own): logged."""
        if self.log is not None:
            self.log.on_message_received(frame)

    def close(self) -> None:
        if self.log is not None:
            self.log.stop()
            self.log = None


def sample_dispatch(handlers: dict[type, Callable[[object], None]]) -> Callable[[object], None]:
    """One call for every sample type: the handler registered for its type (as
    Controller.on_sample), so the node publishes without asking what it holds."""

    def dispatch(sample: object) -> None:
        handlers[type(sample)](sample)

    return dispatch
