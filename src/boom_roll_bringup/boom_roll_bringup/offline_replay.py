"""A CAN log through the bridge's codec and the controller core, without DDS: the lock-step
replay (`vehicle --replay LOG --replay-rate 0`) at the core's own speed.

Per control period of log time, as the lock-step replay does it (vehicle.ReplayLockstep): the
frames stamped up to t_k = t_0 + k * period (t_0 the first frame's time, integer ns) are
decoded into samples and handed to the core as the controller node takes them from the
bridge's messages (their stamps through the header's integer sec/nanosec and back to float
seconds), then the core ticks at t_k. No message object is built: the bag gets the CDR bytes
of what the vehicle's bag gets from the bridge and the controller (can/rx, chassis/state,
boom/state, boom/heights, /clock, damper/command, controller/status, the controller's
/diagnostics; replay_cdr packs them from the samples and the tick's output), written a few
thousand messages at a time. Log times: a period's frames and samples at
t_{k-1}, /clock and the tick's output at t_k.
Samples reach the core in decode order (the lock-step replay's subscriptions deliver them in
publish order per topic; the inputs of different topics are independent of each other's order).
"""
from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, NamedTuple

from rclpy.qos import QoSProfile

from boom_roll_bridge.bridge_params import PARAMETERS as BRIDGE_PARAMETERS
from boom_roll_bridge.codec import Codec
from boom_roll_bridge.mapping import load_bridge_config
from boom_roll_bridge.node import RAW_QOS, default_config_file
from boom_roll_bridge.raw_frames import RX_TOPIC, FrameError, frame_row
from boom_roll_bridge.replay import ReplayReport, read_log
from boom_roll_bringup.replay_cdr import ReplayPacker, stamp
from boom_roll_common.failsafe_tally import FailsafeTally
from boom_roll_common.lockstep import LockstepDriver
from boom_roll_common.samples import BoomSample, ChassisSample, HeightsSample
from boom_roll_common.stamps import seconds_to_ns, split_ns
from boom_roll_controller.core import Controller, ControlOutput
from boom_roll_controller.params import ControllerParams
from boom_roll_controller.ros_conversions import diagnostics_due, diagnostics_entry, output_key
from boom_roll_recorder.node import offered_qos
from boom_roll_recorder.typestore import MessageTypes
from boom_roll_recorder.writer import BagWriter, StorageFormat

CONTROLLER_NAME = '/controller'  # the controller node's name in the vehicle graph
COMMAND_FRAME = 'boom_link'  # the controller's command_frame_id default
_TOPICS = {  # topic: (message type, the publisher's QoS depth)
    '/chassis/state': ('boom_roll_msgs/msg/ChassisState', 10),
    '/boom/state': ('boom_roll_msgs/msg/BoomState', 10),
    '/boom/heights': ('boom_roll_msgs/msg/BoomHeights', 10),
    '/clock': ('rosgraph_msgs/msg/Clock', 10),
    '/damper/command': ('boom_roll_msgs/msg/DamperCommand', 10),
    '/controller/status': ('boom_roll_msgs/msg/ControllerStatus', 10),
    '/diagnostics': ('diagnostic_msgs/msg/DiagnosticArray', 10),
}


@dataclasses.dataclass(frozen=True)
class OfflineReplayConfig:
    """One offline replay: the log (CAN log or bag), the controller's parameters, the bridge
    mapping (None: the installed bridge.yaml), the bag to write (None: none)."""

    log: Path
    params: ControllerParams
    bridge_config: Path | None = None
    bag: Path | None = None
    storage: str = 'mcap'
    raw_frames: bool = True  # can/rx in the bag, as the bridge's publish_raw_frames


class OfflineReplayResult(NamedTuple):
    """What the run did: ticks, the fail-safe tally, the log's report and decode counts."""

    ticks: int
    first_ns: int | None  # the first and last tick (ns of log time)
    last_ns: int | None
    failsafe: FailsafeTally
    report: ReplayReport
    codec: Codec
    wall_seconds: float
    messages: int  # written to the bag


class _Bag:
    """The replay's bag: one topic id per topic; messages (CDR bytes) collected and written
    BATCH at a time. Without a writer nothing is packed (`on` false) and nothing written."""

    BATCH = 4096

    def __init__(self, writer: BagWriter | None, raw_frames: bool) -> None:
        self.writer, self.messages = writer, 0
        self.on = writer is not None
        self.raw = self.on and raw_frames
        self._pending: list[tuple[int, int, bytes]] = []
        self.ids: dict[str, int] = {}
        self.rx_id = -1
        if writer is None:
            return
        types = MessageTypes()
        topics = dict(_TOPICS)
        if raw_frames:
            topics[f'/{RX_TOPIC}'] = ('can_msgs/msg/Frame', RAW_QOS.depth)
        for topic, (msgtype, depth) in topics.items():
            self.ids[topic] = writer.add_topic(topic, types.definition(msgtype),
                                               [offered_qos(QoSProfile(depth=depth))])
        self.rx_id = self.ids.get(f'/{RX_TOPIC}', -1)

    def add(self, topic_id: int, t_ns: int, data: bytes) -> None:
        self._pending.append((topic_id, t_ns, data))

    def flush(self, at_least: int = 1) -> None:
        """Write what is pending once it is `at_least` messages."""
        if self.writer is not None and len(self._pending) >= at_least:
            self.writer.write_many(self._pending)
            self.messages += len(self._pending)
            self._pending = []


class _Route(NamedTuple):
    """Where a sample type goes: its topic's id in the bag (-1: none), its packer, the core's
    input."""

    topic_id: int
    pack: Callable[[Any, int, int], bytes]
    feed: Callable[[Any], None]


class OfflineReplay:
    """Runs one OfflineReplayConfig (BridgeConfigError, ReplayError, BagOpenError on bad
    input, naming the file)."""

    def __init__(self, config: OfflineReplayConfig) -> None:
        self.config = config
        mapping = str(config.bridge_config) if config.bridge_config else default_config_file()
        bridge_config, db = load_bridge_config(mapping)
        self.codec = Codec(bridge_config, db)
        self.channel = str(bridge_config.bus.channel)
        self.controller = Controller(config.params)
        self.report = ReplayReport(config.log)
        self._frames: Iterator[Any] = read_log(config.log, self.report)
        defaults = {spec.name: spec.default for spec in BRIDGE_PARAMETERS}
        self.packer = ReplayPacker(str(defaults['chassis_frame_id']), str(defaults['boom_frame_id']),
                                   COMMAND_FRAME)
        self.tally = FailsafeTally()
        self._last_key: tuple[object, ...] | None = None
        self._last_diag_ns = -1
        self.dropped = 0  # samples the core could not take (the node's messages_dropped)

    def run(self) -> OfflineReplayResult:
        started = time.monotonic()
        writer = None
        if self.config.bag is not None:
            writer = BagWriter(self.config.bag, storage=StorageFormat(self.config.storage))
            writer.open()
        bag = _Bag(writer, self.config.raw_frames)
        try:
            driver = self._run(bag)
            bag.flush()
        finally:
            if writer is not None:
                writer.close()
        first = driver.origin_ns + driver.period_ns if driver.ticks else None
        return OfflineReplayResult(
            ticks=driver.ticks, first_ns=first, last_ns=driver.now_ns if driver.ticks else None,
            failsafe=self.tally, report=self.report, codec=self.codec,
            wall_seconds=time.monotonic() - started, messages=bag.messages)

    def _routes(self, bag: _Bag) -> dict[type, _Route]:
        ctl, packer, ids = self.controller, self.packer, bag.ids
        return {
            ChassisSample: _Route(ids.get('/chassis/state', -1), packer.chassis, ctl.on_chassis),
            BoomSample: _Route(ids.get('/boom/state', -1), packer.boom, ctl.on_boom),
            HeightsSample: _Route(ids.get('/boom/heights', -1), packer.heights, ctl.on_heights),
        }

    def _run(self, bag: _Bag) -> LockstepDriver:
        frames, ctl = self._frames, self.controller
        frame = next(frames, None)
        origin = seconds_to_ns(frame.timestamp) if frame is not None else 0
        driver = LockstepDriver(seconds_to_ns(ctl.control_period), origin)
        routes, clock_id = self._routes(bag), bag.ids.get('/clock', -1)
        while frame is not None:
            before = driver.now_ns
            t_k = driver.advance()
            inputs: list[tuple[Callable[[Any], None], Any]] = []
            while frame is not None:
                frame_ns = seconds_to_ns(frame.timestamp)
                if frame_ns > t_k:
                    break
                self._frame(bag, before, frame, frame_ns, routes, inputs)
                frame = next(frames, None)
            if bag.on:
                bag.add(clock_id, t_k, self.packer.clock(t_k))
            for feed, sample in inputs:
                self._feed(feed, sample)
            self._publish(bag, t_k, ctl.step(t_k * 1e-9))
            driver.stop_waiting()
            bag.flush(at_least=bag.BATCH)
        return driver

    def _frame(self, bag: _Bag, t_ns: int, frame: Any, frame_ns: int, routes: dict[type, _Route],
               inputs: list[tuple[Callable[[Any], None], Any]]) -> None:
        """One frame: its can/rx message, its samples' messages, and (core input, sample as
        the controller takes it) per sample into `inputs`."""
        if bag.raw:
            try:
                bag.add(bag.rx_id, t_ns, self.packer.frame(*frame_row(frame, self.channel, frame_ns)))
            except FrameError:  # what can_msgs/Frame cannot hold: the bridge skips it too
                pass
        try:
            for sample in self.codec.decode_all(frame):  # counts what it cannot decode
                route = routes[type(sample)]
                sec, nanosec = stamp(sample.stamp)  # the bridge drops a frame it cannot stamp
                if route.topic_id >= 0:
                    bag.add(route.topic_id, t_ns, route.pack(sample, sec, nanosec))
                # The stamp the controller node reads from the header (stamps.stamp_seconds):
                # the frame's own where floats are coarser than 1 ns (a log near 1.7e9 s).
                taken = float(sec) + float(nanosec) * 1e-9
                inputs.append((route.feed, sample if taken == sample.stamp else
                               dataclasses.replace(sample, stamp=taken)))
        except ValueError:
            self.codec.stats.undecodable += 1

    def _feed(self, feed: Callable[[Any], None], sample: Any) -> None:
        """As the controller node takes a message: one it cannot use is counted, never fatal."""
        try:
            feed(sample)
        except ValueError:  # InputShapeError
            self.dropped += 1

    def _publish(self, bag: _Bag, t_ns: int, out: ControlOutput) -> None:
        style = self.config.params.style
        self.tally.add(t_ns, bool(out.failsafe[0]), str(out.failsafe_reason[0]))
        if bag.on:
            sec, nanosec = stamp(out.stamp)
            bag.add(bag.ids['/damper/command'], t_ns, self.packer.command(out, sec, nanosec))
            bag.add(bag.ids['/controller/status'], t_ns, self.packer.status(out, style, sec, nanosec))
        key = output_key(out)
        if diagnostics_due(key, self._last_key, t_ns, self._last_diag_ns):
            if bag.on:
                entry = diagnostics_entry(out, style, CONTROLLER_NAME, self.dropped)
                bag.add(bag.ids['/diagnostics'], t_ns, self.packer.diagnostics(
                    *entry, *split_ns(t_ns)))
            self._last_diag_ns = t_ns
        self._last_key = key
