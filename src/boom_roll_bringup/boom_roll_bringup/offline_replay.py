"""A CAN log through the bridge's codec and the controller core, without DDS: the lock-step
replay (`vehicle --replay LOG --replay-rate 0`) at the core's own speed.

Per control period of log time, as the lock-step replay does it (vehicle.ReplayLockstep): the
frames stamped up to t_k = t_0 + k * period (t_0 the first frame's time, integer ns) are
decoded into samples, each sample becomes the message the bridge publishes and back the
sample the controller node takes from it, then the core ticks at t_k. The bag gets what the
vehicle's bag gets from the bridge and the controller: can/rx, chassis/state, boom/state,
boom/heights, /clock, damper/command, controller/status, the controller's /diagnostics, the
same messages (not the same bytes: rclpy's serialize_message leaves the CDR alignment padding
as it finds it in memory, where DDS sends zeros). Log times: a period's frames and samples at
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

from builtin_interfaces.msg import Time
from can_msgs.msg import Frame
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header

from boom_roll_bridge.bridge_params import PARAMETERS as BRIDGE_PARAMETERS
from boom_roll_bridge.codec import Codec
from boom_roll_bridge.mapping import load_bridge_config
from boom_roll_bridge.node import RAW_QOS, default_config_file
from boom_roll_bridge.raw_frames import RX_TOPIC, FrameError, to_fields
from boom_roll_bridge.replay import ReplayReport, read_log
from boom_roll_common import conversions as conv
from boom_roll_common.failsafe_tally import FailsafeTally
from boom_roll_common.lockstep import LockstepDriver
from boom_roll_common.samples import BoomSample, ChassisSample
from boom_roll_common.stamps import seconds_to_ns, split_ns
from boom_roll_controller.core import Controller, ControlOutput
from boom_roll_controller.params import ControllerParams
from boom_roll_controller.ros_conversions import diagnostics_due, diagnostics_msg, output_key, status_msg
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
    """The replay's bag: one topic id per topic, messages as rclpy's CDR bytes."""

    def __init__(self, writer: BagWriter | None, raw_frames: bool) -> None:
        self.writer, self.messages = writer, 0
        self._ids: dict[str, int] = {}
        if writer is None:
            return
        types = MessageTypes()
        topics = dict(_TOPICS)
        if raw_frames:
            topics[f'/{RX_TOPIC}'] = ('can_msgs/msg/Frame', RAW_QOS.depth)
        for topic, (msgtype, depth) in topics.items():
            self._ids[topic] = writer.add_topic(topic, types.definition(msgtype),
                                                [offered_qos(QoSProfile(depth=depth))])

    def write(self, topic: str, t_ns: int, msg: Any) -> None:
        if self.writer is not None and topic in self._ids:
            self.writer.write(self._ids[topic], t_ns, serialize_message(msg))
            self.messages += 1


def _ros_time(t_ns: int) -> Time:
    sec, nanosec = split_ns(t_ns)
    return Time(sec=sec, nanosec=nanosec)


class _SampleTopics:
    """Samples -> the bridge's messages and, taken back, the controller node's samples."""

    def __init__(self) -> None:
        defaults = {spec.name: spec.default for spec in BRIDGE_PARAMETERS}
        chassis_frame, boom_frame = str(defaults['chassis_frame_id']), str(defaults['boom_frame_id'])
        self.routes: dict[type, tuple[str, Callable[[Any], Any], Callable[[Any], Any]]] = {
            ChassisSample: ('/chassis/state', lambda s: conv.chassis_to_msg(s, chassis_frame),
                            conv.chassis_from_msg),
            BoomSample: ('/boom/state', lambda s: conv.boom_to_msg(s, boom_frame),
                         conv.boom_from_msg),
        }
        self.heights = ('/boom/heights', lambda s: conv.heights_to_msg(s, boom_frame),
                        conv.heights_from_msg)

    def route(self, sample: Any) -> tuple[str, Callable[[Any], Any], Callable[[Any], Any]]:
        return self.routes.get(type(sample), self.heights)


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
        self._topics = _SampleTopics()
        self.tally = FailsafeTally()
        self._last_key: tuple[object, ...] | None = None
        self._last_diag_ns = -1
        self.dropped = 0  # messages the core could not take (the node's messages_dropped)

    def run(self) -> OfflineReplayResult:
        started = time.monotonic()
        writer = None
        if self.config.bag is not None:
            writer = BagWriter(self.config.bag, storage=StorageFormat(self.config.storage))
            writer.open()
        bag = _Bag(writer, self.config.raw_frames)
        try:
            driver = self._run(bag)
        finally:
            if writer is not None:
                writer.close()
        first = driver.origin_ns + driver.period_ns if driver.ticks else None
        return OfflineReplayResult(
            ticks=driver.ticks, first_ns=first, last_ns=driver.now_ns if driver.ticks else None,
            failsafe=self.tally, report=self.report, codec=self.codec,
            wall_seconds=time.monotonic() - started, messages=bag.messages)

    def _run(self, bag: _Bag) -> LockstepDriver:
        frame = next(self._frames, None)
        origin = seconds_to_ns(frame.timestamp) if frame is not None else 0
        driver = LockstepDriver(seconds_to_ns(self.controller.control_period), origin)
        while frame is not None:
            before = driver.now_ns
            t_k = driver.advance()
            samples = []
            while frame is not None and seconds_to_ns(frame.timestamp) <= t_k:
                samples += self._frame(bag, before, frame)
                frame = next(self._frames, None)
            bag.write('/clock', t_k, Clock(clock=_ros_time(t_k)))
            for feed, msg, from_msg in samples:
                self._feed(feed, msg, from_msg)
            self._publish(bag, t_k, self.controller.step(t_k * 1e-9))
            driver.stop_waiting()
        return driver

    def _frame(self, bag: _Bag, t_ns: int, frame: Any) -> list[tuple[Any, Any, Any]]:
        """One frame: can/rx, its samples' messages; returns (core input, message, its
        conversion back to a sample) per sample."""
        if self.config.raw_frames:
            try:
                f = to_fields(frame, self.channel)
                sec, nanosec = f.stamp
                bag.write(f'/{RX_TOPIC}', t_ns, Frame(
                    header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=f.frame_id),
                    **f.as_kwargs()))
            except FrameError:  # what can_msgs/Frame cannot hold: the bridge skips it too
                pass
        ctl = self.controller
        feeds = {ChassisSample: ctl.on_chassis, BoomSample: ctl.on_boom}
        out = []
        try:
            for sample in self.codec.decode_all(frame):  # counts what it cannot decode
                topic, to_msg, from_msg = self._topics.route(sample)
                msg = to_msg(sample)  # MessageError (a ValueError): the bridge drops the frame
                bag.write(topic, t_ns, msg)
                out.append((feeds.get(type(sample), ctl.on_heights), msg, from_msg))
        except ValueError:
            self.codec.stats.undecodable += 1
        return out

    def _feed(self, feed: Callable[[Any], None], msg: Any, from_msg: Callable[[Any], Any]) -> None:
        """As the controller node takes a message: one it cannot use is counted, never fatal."""
        try:
            feed(from_msg(msg))
        except ValueError:  # MessageError, InputShapeError
            self.dropped += 1

    def _publish(self, bag: _Bag, t_ns: int, out: ControlOutput) -> None:
        style = self.config.params.style
        status = status_msg(out, style, frame_id=COMMAND_FRAME)
        bag.write('/damper/command', t_ns, conv.command_to_msg(out.command(0), COMMAND_FRAME))
        bag.write('/controller/status', t_ns, status)
        self.tally.add(t_ns, bool(status.failsafe), str(status.failsafe_reason))
        key = output_key(out)
        if diagnostics_due(key, self._last_key, t_ns, self._last_diag_ns):
            bag.write('/diagnostics', t_ns,
                      diagnostics_msg(out, style, CONTROLLER_NAME, self.dropped, _ros_time(t_ns)))
            self._last_diag_ns = t_ns
        self._last_key = key
