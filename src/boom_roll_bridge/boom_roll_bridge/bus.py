"""A python-can bus that survives faults: bounded receive queue, bus-off detection, reconnect.

The receive path is python-can's Notifier thread -> ``BoundedQueueListener`` (a bounded queue;
``can.BufferedReader`` is unbounded, so a stalled consumer would grow memory without limit)
-> ``ManagedBus.drain()`` on the consumer's thread. Faults never raise out of this module: a
receive exception (which would kill the Notifier thread unless a listener implements
``on_error``), a bus-off error frame (socketcan's ``bus.state`` always reads ACTIVE, so bus-off
is only visible in error frames) or repeated send failures tear the bus down, and ``poll()``
reopens it with exponential back-off. No rclpy here.
"""
from __future__ import annotations

import enum
import queue
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import can

from boom_roll_bridge.errors import BridgeConfigError, BusOpenError
from boom_roll_bridge.mapping import BusSpec

# What python-can's drivers raise on open: CanError (CanInitializationError,
# CanInterfaceNotImplementedError), OSError (no such device, permission), ImportError (a driver's
# optional library missing), ValueError/TypeError (an option the interface does not take).
_OPEN_ERRORS = (can.CanError, OSError, ImportError, ValueError, TypeError)
# What a driver raises on send or shutdown: CanOperationError (ENOBUFS, a full queue, bus-off),
# OSError (the interface went away), ValueError (a frame the interface cannot carry).
_IO_ERRORS = (can.CanError, OSError, ValueError)

# linux/can/error.h: error class bits in the identifier of an error frame, details in data[1].
CAN_ERR_TX_TIMEOUT = 0x001
CAN_ERR_CRTL = 0x004
CAN_ERR_BUSOFF = 0x040
CAN_ERR_RESTARTED = 0x100
CAN_ERR_CRTL_WARNING = 0x04 | 0x08
CAN_ERR_CRTL_PASSIVE = 0x10 | 0x20
CAN_ERR_CRTL_ACTIVE = 0x40

# Interfaces whose bitrate is set outside python-can (socketcan: `ip link`), or meaningless.
_NO_BITRATE = ('socketcan', 'virtual')


class BusHealth(enum.Enum):
    CONNECTING = 'connecting'  # not yet open, or reopening after a fault (back-off)
    ACTIVE = 'active'
    WARNING = 'error warning'  # controller error counters above 96
    PASSIVE = 'error passive'  # above 127: the controller no longer sends error flags
    BUS_OFF = 'bus-off'
    CLOSED = 'closed'


@dataclass(frozen=True)
class BusStats:
    """A snapshot of the bus counters (frames and faults since start)."""

    health: BusHealth
    idle: bool  # connected but no frame for idle_warn_s
    frames_received: int
    frames_dropped: int  # receive queue full: the consumer fell behind
    queue_depth: int
    error_frames: int
    bus_off_events: int
    receive_errors: int  # exceptions in the receive thread (listener.on_error)
    frames_sent: int
    send_failures: int  # dropped frames: ENOBUFS/full queue, or no bus open
    reconnects: int
    last_error: str


class BoundedQueueListener(can.Listener):
    """Puts frames into a bounded queue, counting drops; reports errors instead of dying.

    ``on_ready`` is called (from the receive thread) when a frame lands in an empty queue,
    so a consumer can wake up without polling; ``on_fault`` and ``on_error_frame`` report to
    the owner.
    """

    # After a receive exception the Notifier calls recv() again at once; a dead interface
    # would spin a core until the owner stops the Notifier, so pause briefly here.
    ERROR_PAUSE_S = 0.01

    def __init__(self, maxsize: int, on_ready: Callable[[], None] | None = None,
                 on_fault: Callable[[Exception], None] | None = None,
                 on_error_frame: Callable[[can.Message], None] | None = None) -> None:
        if maxsize < 1:
            raise ValueError(f'receive queue size must be >= 1, got {maxsize}')
        self.queue: queue.Queue[can.Message] = queue.Queue(maxsize)
        self.on_ready, self.on_fault, self.on_error_frame = on_ready, on_fault, on_error_frame
        self.received = 0
        self.dropped = 0
        self.errors = 0
        self._wake_pending = False

    def on_message_received(self, msg: can.Message) -> None:
        if msg.is_error_frame:
            if self.on_error_frame is not None:
                self.on_error_frame(msg)
            return
        self.received += 1
        try:
            self.queue.put_nowait(msg)
        except queue.Full:
            self.dropped += 1
            return
        if not self._wake_pending and self.on_ready is not None:
            self._wake_pending = True
            self.on_ready()

    def on_error(self, exc: Exception) -> None:
        self.errors += 1
        if self.on_fault is not None:
            self.on_fault(exc)
        time.sleep(self.ERROR_PAUSE_S)

    def drain(self, max_frames: int) -> list[can.Message]:
        """Up to ``max_frames`` frames in arrival order, without blocking."""
        # Clear before emptying: a frame put after our last get() then wakes the consumer again.
        self._wake_pending = False
        frames = []
        get = self.queue.get_nowait
        try:
            for _ in range(max_frames):
                frames.append(get())
        except queue.Empty:
            pass
        return frames


def check_interface(interface: str, where: str = 'interface') -> None:
    """A python-can interface name that exists; a typo is not a bus that is down, so it is
    refused (BridgeConfigError naming the known interfaces) instead of retried."""
    known = can.interfaces.VALID_INTERFACES
    if interface not in known:
        raise BridgeConfigError(f'{where}: unknown CAN interface type {interface!r}; known: '
                                f'{", ".join(sorted(known))}')


def open_bus(spec: BusSpec, can_filters: Sequence[dict[str, Any]] | None) -> can.BusABC:
    """Open the configured python-can interface; raises BusOpenError naming interface/channel."""
    kwargs: dict[str, Any] = dict(spec.options)
    if spec.interface not in _NO_BITRATE:
        kwargs.setdefault('bitrate', spec.bitrate)
    try:
        return can.Bus(interface=spec.interface, channel=spec.channel,
                       can_filters=list(can_filters) if can_filters else None, **kwargs)
    except _OPEN_ERRORS as exc:
        raise BusOpenError(f'cannot open CAN interface {spec.interface!r} channel '
                           f'{spec.channel!r}: {exc}') from exc


class ManagedBus:
    """One CAN connection kept alive: open, receive into a bounded queue, send, reconnect.

    ``opener`` returns an open bus (or raises); it is called again after every fault. Call
    ``poll()`` periodically on the consumer's thread: it does the teardown and the reconnect
    attempts, so nothing blocks in the receive thread. ``send`` and ``drain`` never raise.
    """

    def __init__(self, opener: Callable[[], can.BusABC], *, queue_size: int = 4096,
                 on_ready: Callable[[], None] | None = None, owns_bus: bool = True,
                 backoff_initial_s: float = 0.1, backoff_max_s: float = 5.0,
                 send_failures_before_reconnect: int = 25, idle_warn_s: float = 1.0,
                 notifier_timeout_s: float = 0.05,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self._opener, self._owns_bus, self._clock = opener, owns_bus, clock
        self._backoff_initial, self._backoff_max = backoff_initial_s, backoff_max_s
        self._send_limit, self._idle_warn_s = send_failures_before_reconnect, idle_warn_s
        self._notifier_timeout = notifier_timeout_s
        self.listener = BoundedQueueListener(queue_size, on_ready, self._on_fault,
                                             self._on_error_frame)
        self._lock = threading.Lock()
        self._bus: can.BusABC | None = None
        self._notifier: can.Notifier | None = None
        self._health = BusHealth.CONNECTING
        self._fault: str | None = None  # set by any thread, handled in poll()
        self._attempts = 0
        self._next_attempt = -float('inf')
        self._connected_at = 0.0
        self._last_frame_count = 0
        self._last_frame_at = 0.0
        self._idle = False
        self._events: list[str] = []
        self.error_frames = 0
        self.bus_off_events = 0
        self.frames_sent = 0
        self.send_failures = 0
        self._consecutive_send_failures = 0
        self.reconnects = 0
        self.connections = 0  # successful opens: a new one is a new bus to the other nodes
        self.last_error = ''

    # --- called from the receive thread ---------------------------------------------------

    def _on_fault(self, exc: Exception) -> None:
        self._fault = f'receive failed: {type(exc).__name__}: {exc}'

    def _on_error_frame(self, msg: can.Message) -> None:
        self.error_frames += 1
        err = msg.arbitration_id
        detail = msg.data[1] if len(msg.data) > 1 else 0
        if err & CAN_ERR_BUSOFF:
            self.bus_off_events += 1
            self._health = BusHealth.BUS_OFF
            self._fault = 'bus-off (error frame)'
        elif err & CAN_ERR_RESTARTED or (err & CAN_ERR_CRTL and detail & CAN_ERR_CRTL_ACTIVE):
            self._health = BusHealth.ACTIVE
        elif err & CAN_ERR_CRTL and detail & CAN_ERR_CRTL_PASSIVE:
            self._health = BusHealth.PASSIVE
        elif err & CAN_ERR_CRTL and detail & CAN_ERR_CRTL_WARNING:
            self._health = BusHealth.WARNING

    # --- called from the consumer's thread ---------------------------------------------------

    def start(self) -> None:
        """First connection attempt now (a failure is retried by poll())."""
        self._next_attempt = -float('inf')
        self.poll()

    def poll(self) -> None:
        """Handle a pending fault, retry a connection when due, track idleness."""
        now = self._clock()
        if self._fault is not None and self._bus is not None:
            reason, self._fault = self._fault, None
            self._teardown()
            self._schedule_retry(now, reason)
        if self._bus is None and self._health is not BusHealth.CLOSED and now >= self._next_attempt:
            self._try_open(now)
        if self._bus is None:
            return
        received = self.listener.received
        if received != self._last_frame_count:
            self._last_frame_count, self._last_frame_at = received, now
            self._attempts = 0  # the bus evidently works again
            if self._idle:
                self._idle = False
                self._events.append('frames arriving again')
        elif not self._idle and now - self._last_frame_at > self._idle_warn_s:
            self._idle = True
            self._events.append(f'no frames for {self._idle_warn_s:g} s')
        if now - self._connected_at > self._backoff_max:
            self._attempts = 0

    def _try_open(self, now: float) -> None:
        try:
            bus = self._opener()
        except (BusOpenError, *_OPEN_ERRORS) as exc:
            self._schedule_retry(now, f'open failed: {exc}')
            return
        self._fault = None  # before the receive thread starts: it may report a fault at once
        try:
            notifier = can.Notifier(bus, [self.listener], timeout=self._notifier_timeout)
        except (ValueError, RuntimeError) as exc:  # the bus already has a Notifier; no thread
            self._close_bus(bus)
            self._schedule_retry(now, f'cannot start receive thread: {exc}')
            return
        with self._lock:
            self._bus, self._notifier = bus, notifier
        self._health = BusHealth.ACTIVE
        self.connections += 1
        self._connected_at = self._last_frame_at = now
        self._last_frame_count = self.listener.received
        self._consecutive_send_failures = 0
        if self._attempts:
            self.reconnects += 1
            self._events.append(f'connected after {self._attempts} failed attempt(s): '
                                f'{bus.channel_info}')

    def _schedule_retry(self, now: float, reason: str) -> None:
        delay = min(self._backoff_initial * 2.0 ** self._attempts, self._backoff_max)
        self._attempts += 1
        self._next_attempt = now + delay
        self._health = BusHealth.BUS_OFF if 'bus-off' in reason else BusHealth.CONNECTING
        self.last_error = reason
        self._events.append(f'{reason}; reconnecting in {delay:.2f} s')

    def _teardown(self) -> None:
        with self._lock:
            bus, notifier, self._bus, self._notifier = self._bus, self._notifier, None, None
        if notifier is not None:
            try:
                notifier.stop(timeout=2.0 * self._notifier_timeout + 0.1)
            except (*_IO_ERRORS, RuntimeError):  # a dying driver raises from its own shutdown
                pass
        if bus is not None:
            self._close_bus(bus)

    def _close_bus(self, bus: can.BusABC) -> None:
        if self._owns_bus:
            try:
                bus.shutdown()
            except _IO_ERRORS:  # a dying driver: the bus is gone either way
                pass

    def send(self, frame: can.Message) -> bool:
        """Transmit without blocking; False (counted, frame dropped) when it did not go out."""
        bus = self._bus
        if bus is None:
            self.send_failures += 1
            return False
        try:
            bus.send(frame, timeout=0.0)
        except _IO_ERRORS as exc:
            self.send_failures += 1
            self._consecutive_send_failures += 1
            self.last_error = f'send failed: {exc}'
            if self._consecutive_send_failures == self._send_limit:
                self._fault = f'{self._send_limit} sends failed in a row: {exc}'
            return False
        self.frames_sent += 1
        self._consecutive_send_failures = 0
        return True

    def drain(self, max_frames: int = 1000) -> list[can.Message]:
        return self.listener.drain(max_frames)

    def pop_events(self) -> list[str]:
        """State changes since the last call, for logging once (not on every poll)."""
        events, self._events = self._events, []
        return events

    @property
    def connected(self) -> bool:
        return self._bus is not None

    @property
    def connection(self) -> int | None:
        """The number of the current connection (1 the first), None while not connected."""
        return self.connections if self._bus is not None else None

    @property
    def bus(self) -> can.BusABC | None:
        return self._bus

    def stats(self) -> BusStats:
        return BusStats(
            health=self._health, idle=self._idle, frames_received=self.listener.received,
            frames_dropped=self.listener.dropped, queue_depth=self.listener.queue.qsize(),
            error_frames=self.error_frames, bus_off_events=self.bus_off_events,
            receive_errors=self.listener.errors, frames_sent=self.frames_sent,
            send_failures=self.send_failures, reconnects=self.reconnects,
            last_error=self.last_error)

    def close(self) -> None:
        """Stop the receive thread and shut the bus down (if this object opened it)."""
        self._teardown()
        self._health = BusHealth.CLOSED
