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
import itertools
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
from boom_roll_common.stamps import NS_PER_S, seconds_to_ns, split_ns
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
    """The replay's bag: one topic id per topic; messages (topic id, log time ns, CDR bytes)
    appended to `pending` and written BATCH at a time. Without a writer nothing is packed
    (`on` false) and nothing written."""

    BATCH = 4096

    def __init__(self, writer: BagWriter | None, raw_frames: bool) -> None:
        self.writer, self.messages = writer, 0
        self.on = writer is not None
        self.raw = self.on and raw_frames
        self.pending: list[tuple[int, int, bytes]] = []
        self.ids: dict[str, int] = {}
        self.rx_id = -1
        if writer is None:
            return
        types = MessageTypes(packages=())  # only the types of these topics, parsed on demand
        topics = dict(_TOPICS)
        if raw_frames:
            topics[f'/{RX_TOPIC}'] = ('can_msgs/msg/Frame', RAW_QOS.depth)
        for topic, (msgtype, depth) in topics.items():
            self.ids[topic] = writer.add_topic(topic, types.definition(msgtype),
                                               [offered_qos(QoSProfile(depth=depth))])
        self.rx_id = self.ids.get(f'/{RX_TOPIC}', -1)

    def flush(self, at_least: int = 1) -> None:
        """Write what is pending once it is `at_least` messages."""
        if self.writer is not None and len(self.pending) >= at_least:
            self.writer.write_many(self.pending)
            self.messages += len(self.pending)
            self.pending = []


BLOCK = 250  # control periods (5 s of log at 50 Hz) decoded, ticked and packed at a time


class _Period(NamedTuple):
    """One control period: its tick t_k (ns), the bag records of its frames and their samples,
    the core's inputs (feed, sample) in decode order."""

    t_ns: int
    records: list[tuple[int, int, bytes]]
    inputs: list[tuple[Callable[[Any], None], Any]]


class _Sink(NamedTuple):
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

    def _sinks(self, bag: _Bag) -> dict[type, _Sink]:
        ctl, packer, ids = self.controller, self.packer, bag.ids
        return {
            ChassisSample: _Sink(ids.get('/chassis/state', -1), packer.chassis, ctl.on_chassis),
            BoomSample: _Sink(ids.get('/boom/state', -1), packer.boom, ctl.on_boom),
            HeightsSample: _Sink(ids.get('/boom/heights', -1), packer.heights, ctl.on_heights),
        }

    def _run(self, bag: _Bag) -> LockstepDriver:
        """The frames in log order, each taken in the period its time falls in (t_{k-1}, t_k];
        the tick at t_k once the first frame after it comes, and after the last frame. Done
        BLOCK periods at a time: the frames decoded and packed, then the core fed and ticked
        period by period, then the ticks' output packed, each part in a run of its own (the
        core ran ~15 % slower called between frames than in a run of its own calls)."""
        frames = self._frames
        first = next(frames, None)
        origin = seconds_to_ns(first.timestamp) if first is not None else 0
        driver = LockstepDriver(seconds_to_ns(self.controller.control_period), origin)
        if first is None:
            return driver
        sinks, take = self._sinks(bag), self._frame
        periods: list[_Period] = []
        period = _Period(driver.advance(), [], [])
        for frame in itertools.chain((first,), frames):
            frame_ns = seconds_to_ns(frame.timestamp)
            while frame_ns > period.t_ns:
                periods.append(period)
                if len(periods) == BLOCK:
                    self._periods(bag, periods)
                    periods = []
                driver.stop_waiting()
                period = _Period(driver.advance(), [], [])
            take(bag, period.t_ns - driver.period_ns, frame, frame_ns, sinks, period)
        periods.append(period)
        self._periods(bag, periods)
        driver.stop_waiting()
        return driver

    def _frame(self, bag: _Bag, t_ns: int, frame: Any, frame_ns: int,
               sinks: dict[type, _Sink], period: _Period) -> None:
        """One frame at log time `t_ns`: its can/rx message and its samples' messages into the
        period's records, its samples, as the controller node takes them from the bridge's
        messages, into the period's inputs."""
        records = period.records
        if bag.raw:
            try:
                records.append((bag.rx_id, t_ns,
                                self.packer.frame(*frame_row(frame, self.channel, frame_ns))))
            except FrameError:  # what can_msgs/Frame cannot hold: the bridge skips it too
                pass
        # read_log hands on frames inside ROS time only, so the header stamp always exists.
        sec, nanosec = divmod(frame_ns, NS_PER_S)
        # The stamp the controller node reads from the header (stamps.stamp_seconds): the
        # frame's own where floats are coarser than 1 ns (a log near 1.7e9 s).
        taken = float(sec) + float(nanosec) * 1e-9
        for sample in self.codec.decode_all(frame, taken):  # counts what it cannot decode
            topic_id, pack, feed = sinks[type(sample)]
            if topic_id >= 0:
                records.append((topic_id, t_ns, pack(sample, sec, nanosec)))
            period.inputs.append((feed, sample))

    def _periods(self, bag: _Bag, periods: list[_Period]) -> None:
        """The core fed each period's samples and ticked at its end, then each period's
        records, /clock and the tick's messages into the bag."""
        step, ticks = self.controller.step, []
        for period in periods:
            for feed, sample in period.inputs:
                try:
                    feed(sample)
                except ValueError:  # InputShapeError: the node counts it, never fatal
                    self.dropped += 1
            ticks.append((step(period.t_ns * 1e-9), self.dropped))
        for period, (out, dropped) in zip(periods, ticks, strict=True):
            bag.pending += period.records
            self._tick(bag, period.t_ns, out, dropped)

    def _tick(self, bag: _Bag, t_ns: int, out: ControlOutput, dropped: int) -> None:
        """/clock at t_k, the core's command, status and (when due) diagnostics of its tick
        there, `dropped` the samples it could not take by then."""
        pending, ids = bag.pending, bag.ids
        if bag.on:
            pending.append((ids['/clock'], t_ns, self.packer.clock(t_ns)))
        style = self.config.params.style
        self.tally.add(t_ns, out.failsafe.item(0), out.failsafe_reason[0])
        if bag.on:
            command, status = self.packer.control(out, style, *stamp(out.stamp))
            pending.append((ids['/damper/command'], t_ns, command))
            pending.append((ids['/controller/status'], t_ns, status))
        key = output_key(out)
        if diagnostics_due(key, self._last_key, t_ns, self._last_diag_ns):
            if bag.on:
                entry = diagnostics_entry(out, style, CONTROLLER_NAME, dropped)
                pending.append((ids['/diagnostics'], t_ns,
                                self.packer.diagnostics(*entry, *split_ns(t_ns))))
            self._last_diag_ns = t_ns
        self._last_key = key
        bag.flush(at_least=bag.BATCH)
