"""The bridge's J1939 source address on its live bus: when it claims, what it answers, and the
gate on everything else it sends. No rclpy here.

``j1939.AddressClaimer`` is the J1939-81 procedure; this is the bridge's use of it. The claim
goes out when the node is active on a connected bus, and again on every new connection (after
a reconnect the other ECUs may have restarted and claimed meanwhile). Every received frame
reaches the claimer before the codec. The command frame leaves only once the address is
claimed, and from that address; after Cannot Claim nothing leaves, and the sensor samples are
withheld so the controller sees no input and fails safe instead of steering dampers it cannot
reach. Time is a monotonic clock (the claim's 250 ms is wall time on the bus, whatever clock
the ROS graph runs on).
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import can

from boom_roll_bridge.j1939 import (
    PGN_ADDRESS_CLAIMED,
    PGN_REQUEST,
    AddressClaimer,
    ClaimState,
    J1939Config,
    with_source,
)

# Address Claimed and Request to any destination: data page, extended data page and PF; any
# priority, destination (PS) and source.
PGN_FILTER_MASK = 0x03FF0000
RECEIVE_FILTERS: tuple[dict[str, int | bool], ...] = tuple(
    {'can_id': pgn << 8, 'can_mask': PGN_FILTER_MASK, 'extended': True}
    for pgn in (PGN_ADDRESS_CLAIMED, PGN_REQUEST))


@dataclass(frozen=True)
class ClaimStatus:
    """A snapshot of the claim for /diagnostics."""

    state: ClaimState
    address: int  # claimed or being claimed; 0xFE after Cannot Claim
    preferred_address: int
    name: int  # the 64-bit NAME
    error: str  # why it cannot claim ('' otherwise)
    contentions_won: int
    contentions_lost: int
    claim_frames_sent: int
    frames_held: int  # command frames not sent: address not (yet) claimed
    samples_withheld: int  # sensor samples not published after Cannot Claim


class AddressLink:
    """The bridge's claim of its source address; ``send`` puts a frame on the bus (False: it
    did not go out)."""

    def __init__(self, config: J1939Config, send: Callable[[can.Message], bool],
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.claimer = AddressClaimer(config)
        self._send, self._clock = send, clock
        self._connection: int | None = None  # the bus connection the claim was sent on
        self.claim_frames_sent = self.frames_held = self.samples_withheld = 0
        self._seen = (self.claimer.state, self.claimer.address, 0)  # and contentions lost
        self._events: list[tuple[bool, str]] = []

    @property
    def can_transmit(self) -> bool:
        return self.claimer.can_transmit

    @property
    def claiming(self) -> bool:
        return self.claimer.state is ClaimState.CLAIMING

    @property
    def cannot_claim(self) -> bool:
        return self.claimer.state is ClaimState.CANNOT_CLAIM

    def poll(self, connection: int | None) -> None:
        """Call often while active with the bus's connection number (None: not connected):
        claims on a new connection, and lets a standing claim become the address."""
        if connection is not None and connection != self._connection:
            self._connection = connection
            self._emit(self.claimer.start(self._clock()))
        self._emit(self.claimer.poll(self._clock()))

    def stop(self) -> None:
        """Inactive: silent, and the next ``poll`` claims again."""
        self._connection = None
        self.claimer.stop()

    def on_frame(self, frame: can.Message) -> None:
        self._emit(self.claimer.on_frame(frame, self._clock()))

    def outgoing(self, frame: can.Message) -> can.Message | None:
        """The frame as it may go out (from the claimed address), or None (counted): no
        address yet, or none to be had."""
        if not self.claimer.can_transmit:
            self.frames_held += 1
            return None
        return with_source(frame, self.claimer.address)

    def withhold_sample(self) -> bool:
        """True (counted) when a decoded sample must not be published: Cannot Claim."""
        if self.cannot_claim:
            self.samples_withheld += 1
            return True
        return False

    def pop_events(self) -> list[tuple[bool, str]]:
        """Claim changes since the last call, (is it a problem, text), for logging once."""
        events, self._events = self._events, []
        return events

    def status(self) -> ClaimStatus:
        c = self.claimer
        return ClaimStatus(
            state=c.state, address=c.address, preferred_address=c.config.preferred_address,
            name=c.name.value, error=c.error, contentions_won=c.contentions_won,
            contentions_lost=c.contentions_lost, claim_frames_sent=self.claim_frames_sent,
            frames_held=self.frames_held, samples_withheld=self.samples_withheld)

    def _emit(self, frames: list[can.Message]) -> None:
        for frame in frames:
            if self._send(frame):
                self.claim_frames_sent += 1
        c = self.claimer
        if (c.state, c.address, c.contentions_lost) != self._seen:
            lost = c.contentions_lost > self._seen[2]
            self._seen = (c.state, c.address, c.contentions_lost)
            who = f'NAME 0x{c.name.value:016X}'
            if c.state is ClaimState.CLAIMED:
                self._events.append((False, f'J1939 address 0x{c.address:02X} claimed ({who})'))
            elif c.state is ClaimState.CANNOT_CLAIM:
                self._events.append((True, f'J1939: {c.error} ({who}): no damper frame will be '
                                           'sent, sensor topics withheld'))
            elif c.state is ClaimState.CLAIMING and lost:
                self._events.append((True, f'J1939: address lost to a lower NAME, claiming '
                                           f'0x{c.address:02X} ({who})'))
