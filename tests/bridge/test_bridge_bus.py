"""ManagedBus and its listener: bounded queue, Notifier errors, bus-off, reconnect, send faults."""
from __future__ import annotations

import threading
import time

import can
import pytest

from boom_roll_bridge.bus import BoundedQueueListener, BusHealth, ManagedBus, open_bus
from boom_roll_bridge.errors import BusOpenError
from boom_roll_bridge.mapping import BusSpec


def frame(i: int = 0) -> can.Message:
    return can.Message(arbitration_id=0x100 + i, data=bytes([i % 256]), is_extended_id=False)


def wait_for(condition, timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.002)
    return True


class FakeClock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_bounded_queue_counts_drops_and_keeps_oldest():
    listener = BoundedQueueListener(3)
    for i in range(5):
        listener.on_message_received(frame(i))
    assert listener.received == 5 and listener.dropped == 2
    assert [f.arbitration_id for f in listener.drain(10)] == [0x100, 0x101, 0x102]


def test_wake_once_per_batch():
    wakes = []
    listener = BoundedQueueListener(100, on_ready=lambda: wakes.append(1))
    for i in range(10):
        listener.on_message_received(frame(i))
    assert len(wakes) == 1
    listener.drain(100)
    listener.on_message_received(frame(11))
    assert len(wakes) == 2


def test_queue_size_must_be_positive():
    with pytest.raises(ValueError, match='receive queue size must be >= 1, got 0'):
        BoundedQueueListener(0)


class FailingBus(can.BusABC):
    """recv raises after `ok` frames, like an interface that goes away."""

    def __init__(self, frames: int = 0, **kwargs) -> None:
        super().__init__(channel='failing', **kwargs)
        self.frames = frames
        self.closed = False

    def _recv_internal(self, timeout):
        if self.closed:
            raise can.CanOperationError('interface went away')
        if self.frames:
            self.frames -= 1
            return frame(self.frames), False
        raise can.CanOperationError('[Errno 100] Network is down')

    def send(self, msg, timeout=None):
        raise can.CanOperationError('[Errno 105] No buffer space available')

    def shutdown(self):
        self.closed = True
        super().shutdown()


def test_notifier_on_error_handled_thread_keeps_running():
    bus = FailingBus()
    faults = []
    listener = BoundedQueueListener(10, on_fault=faults.append)
    notifier = can.Notifier(bus, [listener], timeout=0.01)
    try:
        assert wait_for(lambda: listener.errors >= 3)
        assert all(t.is_alive() for t in notifier._readers if isinstance(t, threading.Thread))
        assert 'Network is down' in str(faults[0])
    finally:
        notifier.stop()
        bus.shutdown()


def test_reconnect_with_exponential_backoff(channel):
    clock = FakeClock()
    attempts = []

    def opener():
        attempts.append(clock.t)
        if len(attempts) <= 4:
            raise can.CanInitializationError('no such device can0')
        return can.Bus(interface='virtual', channel=channel)

    mb = ManagedBus(opener, backoff_initial_s=0.1, backoff_max_s=0.3, clock=clock,
                    notifier_timeout_s=0.01)
    try:
        mb.start()
        assert mb.stats().health is BusHealth.CONNECTING and not mb.connected
        for k in range(1, 2000):
            clock.t = k / 1000
            mb.poll()
        # 0.1, 0.2, then capped at 0.3 s
        assert attempts == pytest.approx([0.0, 0.1, 0.3, 0.6, 0.9], abs=0.0015)
        assert mb.stats().last_error == 'open failed: no such device can0'
        events = mb.pop_events()
        assert [e for e in events if 'reconnecting' in e] == [
            f'open failed: no such device can0; reconnecting in {d} s'
            for d in ('0.10', '0.20', '0.30', '0.30')]
        assert mb.connected and mb.stats().reconnects == 1
    finally:
        mb.close()
    assert mb.stats().health is BusHealth.CLOSED


def test_interface_going_away_reconnects():
    clock = FakeClock()
    opened: list[FailingBus] = []
    mb = ManagedBus(lambda: opened.append(FailingBus(frames=2)) or opened[-1], clock=clock,
                    backoff_initial_s=0.1, notifier_timeout_s=0.01)
    try:
        mb.start()
        assert wait_for(lambda: mb.stats().receive_errors >= 1)  # on the receive thread
        mb.poll()  # the owner's thread tears down ...
        assert not mb.connected and opened[0].closed
        assert mb.stats().last_error == 'receive failed: CanOperationError: [Errno 100] Network is down'
        clock.t += 0.1
        mb.poll()  # ... and reopens when the back-off is over
        assert len(opened) == 2 and mb.connected
        assert mb.stats().frames_received >= 2 and mb.stats().reconnects == 1
    finally:
        mb.close()
    assert all(b.closed for b in opened)


def test_virtual_bus_closed_underneath_reconnects(channel):
    peer = can.Bus(interface='virtual', channel=channel)
    buses = []

    def opener():
        buses.append(can.Bus(interface='virtual', channel=channel))
        return buses[-1]

    mb = ManagedBus(opener, backoff_initial_s=0.01, notifier_timeout_s=0.01)
    try:
        mb.start()
        buses[0].shutdown()  # the interface goes away under the receive thread
        assert wait_for(lambda: (mb.poll(), len(buses) >= 2 and mb.connected)[1])
        peer.send(frame(1))
        assert wait_for(lambda: mb.listener.queue.qsize() == 1)
        assert mb.stats().receive_errors >= 1 and mb.stats().health is BusHealth.ACTIVE
    finally:
        mb.close()
        peer.shutdown()


def error_frame(err_class: int, detail: int = 0) -> can.Message:
    return can.Message(arbitration_id=err_class, is_error_frame=True,
                       data=bytes([0, detail, 0, 0, 0, 0, 0, 0]))


@pytest.mark.parametrize('err_class, detail, health', [
    (0x004, 0x04, BusHealth.WARNING), (0x004, 0x20, BusHealth.PASSIVE),
    (0x004, 0x40, BusHealth.ACTIVE), (0x100, 0x00, BusHealth.ACTIVE)])
def test_controller_state_from_error_frames(channel, err_class, detail, health):
    peer = can.Bus(interface='virtual', channel=channel)
    mb = ManagedBus(lambda: can.Bus(interface='virtual', channel=channel), notifier_timeout_s=0.01)
    try:
        mb.start()
        peer.send(error_frame(err_class, detail))
        assert wait_for(lambda: mb.stats().error_frames == 1)
        assert mb.stats().health is health and mb.listener.queue.qsize() == 0
    finally:
        mb.close()
        peer.shutdown()


def test_bus_off_error_frame_reconnects(channel):
    peer = can.Bus(interface='virtual', channel=channel)
    opened = []

    def opener():
        opened.append(can.Bus(interface='virtual', channel=channel))
        return opened[-1]

    mb = ManagedBus(opener, backoff_initial_s=0.01, notifier_timeout_s=0.01)
    try:
        mb.start()
        peer.send(error_frame(0x040))
        assert wait_for(lambda: mb.stats().bus_off_events == 1)
        mb.poll()
        assert mb.stats().health is BusHealth.BUS_OFF and not mb.connected
        assert wait_for(lambda: (mb.poll(), mb.connected)[1])
        assert len(opened) == 2 and mb.stats().health is BusHealth.ACTIVE
    finally:
        mb.close()
        peer.shutdown()


def test_send_failures_counted_dropped_then_reconnect():
    clock = FakeClock()
    buses = []
    mb = ManagedBus(lambda: buses.append(FailingBus(frames=10**6)) or buses[-1], clock=clock,
                    send_failures_before_reconnect=3, backoff_initial_s=0.1,
                    notifier_timeout_s=0.01)
    try:
        mb.start()
        results = [mb.send(frame()) for _ in range(3)]
        assert results == [False] * 3 and mb.stats().send_failures == 3
        assert 'No buffer space' in mb.stats().last_error
        mb.poll()
        assert not mb.connected and buses[0].closed
        assert mb.send(frame()) is False  # no bus: still counted, no exception
        clock.t += 0.2
        mb.poll()
        assert mb.connected and len(buses) == 2
    finally:
        mb.close()


def test_full_virtual_receiver_is_a_send_failure(channel):
    stalled = can.Bus(interface='virtual', channel=channel, rx_queue_size=1)
    mb = ManagedBus(lambda: can.Bus(interface='virtual', channel=channel), notifier_timeout_s=0.01)
    try:
        mb.start()
        assert [mb.send(frame(i)) for i in range(3)] == [True, False, False]
        assert mb.stats().frames_sent == 1 and mb.stats().send_failures == 2
    finally:
        mb.close()
        stalled.shutdown()


def test_idle_bus_reported_once_not_per_poll(channel):
    clock = FakeClock()
    peer = can.Bus(interface='virtual', channel=channel)
    mb = ManagedBus(lambda: can.Bus(interface='virtual', channel=channel), clock=clock,
                    idle_warn_s=1.0, notifier_timeout_s=0.01)
    try:
        mb.start()
        events = []
        for _ in range(200):  # 10 s of polls on an idle bus
            clock.t += 0.05
            mb.poll()
            events += mb.pop_events()
        assert events == ['no frames for 1 s'] and mb.stats().idle
        peer.send(frame())
        assert wait_for(lambda: mb.listener.received == 1)
        mb.poll()
        assert mb.pop_events() == ['frames arriving again'] and not mb.stats().idle
    finally:
        mb.close()
        peer.shutdown()


def test_open_bus_error_names_interface_and_channel():
    spec = BusSpec(interface='no_such_iface', channel='can7', bitrate=250000,
                   receive_queue_size=10, receive_filters=True, reconnect_initial_s=0.1,
                   reconnect_max_s=1.0, send_failures_before_reconnect=3, idle_warn_s=1.0)
    with pytest.raises(BusOpenError, match="cannot open CAN interface 'no_such_iface' channel "
                                           "'can7'"):
        open_bus(spec, None)


def test_open_bus_applies_filters(channel):
    spec = BusSpec(interface='virtual', channel=channel, bitrate=250000, receive_queue_size=10,
                   receive_filters=True, reconnect_initial_s=0.1, reconnect_max_s=1.0,
                   send_failures_before_reconnect=3, idle_warn_s=1.0)
    bus = open_bus(spec, [{'can_id': 0x0CF01300, 'can_mask': 0x03FFFF00, 'extended': True}])
    peer = can.Bus(interface='virtual', channel=channel)
    try:
        for arb in (0x123, 0x18FEF100, 0x18F013E2):
            peer.send(can.Message(arbitration_id=arb, is_extended_id=arb > 0x7FF))
        got = bus.recv(1.0)
        assert got.arbitration_id == 0x18F013E2 and bus.recv(0.0) is None
    finally:
        bus.shutdown()
        peer.shutdown()
