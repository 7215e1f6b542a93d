"""Which frame source a bridge configuration asks for, built: a replayed log, or the live bus
(a bus handed in, an opener, or the mapping's interface) behind bus.ManagedBus. No rclpy."""
from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import can

from boom_roll_bridge.bus import ManagedBus, check_interface, open_bus
from boom_roll_bridge.codec import Codec
from boom_roll_bridge.frame_source import FrameSource
from boom_roll_bridge.j1939 import J1939Config
from boom_roll_bridge.j1939_link import RECEIVE_FILTERS
from boom_roll_bridge.j1939_params import check_identity
from boom_roll_bridge.mapping import BusSpec
from boom_roll_bridge.replay_feed import ReplayFeed


def replay_source(p: Mapping[str, Any], spec: BusSpec, on_ready: Callable[[], None]) -> ReplayFeed:
    """The log of parameter replay_file at replay_rate; ReplayError names a file it cannot use."""
    return ReplayFeed(p['replay_file'], p['replay_rate'], queue_size=spec.receive_queue_size,
                      on_ready=on_ready, topic=p['replay_topic'])


def bus_source(spec: BusSpec, codec: Codec, *, claim: J1939Config | None, given_bus: can.BusABC | None,
               given_opener: Callable[[], can.BusABC] | None, where: str,
               on_ready: Callable[[], None]) -> ManagedBus:
    """The live bus: ``given_bus`` (not shut down by us), else ``given_opener`` (called again
    after every fault), else the interface of ``spec`` (``where`` names it in a refusal; the
    J1939 ``claim`` must not carry the placeholder NAME there, j1939_params.check_identity),
    with kernel receive filters for the mapped ids (and the claim's when claiming)."""
    if given_bus is not None:
        bus = given_bus
        opener, owns = (lambda: bus), False
    elif given_opener is not None:
        opener, owns = given_opener, True
    else:
        check_interface(spec.interface, where)
        check_identity(claim, spec.interface)
        filters = codec.receive_filters() if spec.receive_filters else None
        if filters is not None and claim is not None:
            filters += RECEIVE_FILTERS
        opener, owns = (lambda: open_bus(spec, filters)), True
    return ManagedBus(
        opener, queue_size=spec.receive_queue_size, on_ready=on_ready, owns_bus=owns,
        backoff_initial_s=spec.reconnect_initial_s, backoff_max_s=spec.reconnect_max_s,
        send_failures_before_reconnect=spec.send_failures_before_reconnect,
        idle_warn_s=spec.idle_warn_s)


def source_label(source: FrameSource, spec: BusSpec) -> str:
    """How logs and /diagnostics name the source: its own label (a log's path, the topics),
    or the bus's interface:channel."""
    label = getattr(source, 'label', '')
    return str(label) if label else f'{spec.interface}:{spec.channel}'
