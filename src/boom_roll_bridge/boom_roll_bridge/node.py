"""The `bridge` node: CAN frames -> chassis/state, boom/state, boom/heights (and, on request,
one sensor_msgs/Range per ultrasonic sensor on boom/range/<name>); damper/command -> the damper
command frame (the only application frame it transmits; on a J1939 bus it first claims its
source address, j1939_link, and sends the command from the claimed one). Every frame received
is also published raw on can/rx and every frame sent on can/tx (can_msgs/Frame, as
ros2_socketcan's; parameter publish_raw_frames), so a bag holds what came off the bus and
replays like a CAN log.

Topic names are relative, so `-r __ns:=/sprayer1` moves them; /diagnostics stays absolute.
The command subscription keeps only the latest command (depth 1: an actuator wants the newest
value, not a backlog), and a command stamped longer ago than the command timeout is dropped
(counted) rather than sent: with none fresh the scheduler falls back to 0 A. `qos_overrides.*`
parameters apply to every publisher and subscription.

Frames arrive on python-can's Notifier thread (or a replay thread), wait in a bounded queue
and are decoded and published on the executor thread, woken by a guard condition. A composer
can put BridgeNode on its own executor beside other nodes, and hand it an open bus.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import queue
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

import can
from builtin_interfaces.msg import Time
from can_msgs.msg import Frame
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Range
from std_msgs.msg import Header

from boom_roll_bridge.bus import BoundedQueueListener, ManagedBus, check_interface, open_bus
from boom_roll_bridge.codec import Codec
from boom_roll_bridge.command import CommandScheduler, Transmission, passive_command
from boom_roll_bridge.diagnostics import (
    HARDWARE_ID,
    CommandState,
    StatusReport,
    bus_report,
    claim_report,
    command_report,
    decode_report,
)
from boom_roll_bridge.errors import BridgeConfigError, BridgeError
from boom_roll_bridge.j1939_link import RECEIVE_FILTERS, AddressLink
from boom_roll_bridge.j1939_params import HELP as J1939_HELP
from boom_roll_bridge.j1939_params import Table, j1939_config, j1939_parameters
from boom_roll_bridge.mapping import load_bridge_config
from boom_roll_bridge.raw_frames import RX_TOPIC, TX_TOPIC, FrameError, to_fields
from boom_roll_bridge.replay import ReplaySource, open_log_writer
from boom_roll_common import conversions as conv
from boom_roll_common.config_files import ConfigNotFoundError, config_file
from boom_roll_common.program import run_node
from boom_roll_common.ros_qos import QosOverrideError, check_frame_id, check_qos_overrides, publisher, subscription
from boom_roll_common.samples import BoomSample, ChassisSample, HeightsSample
from boom_roll_msgs.msg import BoomHeights, BoomState, ChassisState, DamperCommand

# A stamp this far from the bridge's clock is on another clock (a sim-time controller beside a
# wall-clock bridge, as in the bench): its age cannot be judged, so it is not checked.
CLOCK_MISMATCH_S = 3600.0
COMMAND_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
# Raw frames come in bursts (a heights frame set, a replay's period): a recorder that lags a
# few hundred frames behind still gets every one.
RAW_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
DRAIN_BATCH = 500  # frames per executor callback, so timers and subscriptions interleave
LOG_THROTTLE_S = 5.0


def default_config_file() -> str:
    """bridge.yaml of the bridge package (boom_roll_common.config_files precedence), or ''."""
    try:
        return str(config_file('boom_roll_bridge', 'bridge.yaml'))
    except ConfigNotFoundError:
        return ''


def _string(description: str) -> ParameterDescriptor:
    return ParameterDescriptor(description=description, read_only=True)


def _float(description: str, lo: float, hi: float) -> ParameterDescriptor:
    return ParameterDescriptor(description=description, read_only=True, floating_point_range=[
        FloatingPointRange(from_value=lo, to_value=hi, step=0.0)])


PARAMETERS: Table = {
    'config_file': ('', lambda: _string(
        'mapping file (bridge.yaml); empty: share/boom_roll_bridge/config/bridge.yaml')),
    'dbc_file': ('', lambda: _string('DBC file; empty: the one the mapping file names')),
    'interface': ('', lambda: _string(
        'python-can interface (socketcan, virtual, pcan, ...); empty: the mapping file\'s')),
    'channel': ('', lambda: _string('CAN channel (can0, ...); empty: the mapping file\'s')),
    'bitrate': (0, lambda: ParameterDescriptor(
        description='bit/s for interfaces that set it; 0: the mapping file\'s', read_only=True,
        integer_range=[IntegerRange(from_value=0, to_value=8_000_000, step=1)])),
    'replay_file': ('', lambda: _string(
        'CAN log (.asc .blf .log .trc .csv) or rosbag2 bag (directory, .mcap, .db3: its can/rx '
        'frames) to replay instead of a bus; empty: live bus')),
    'replay_topic': ('', lambda: _string(
        'a bag\'s can_msgs/Frame topic to replay; empty: its one can/rx (any namespace)')),
    'replay_rate': (1.0, lambda: _float(
        'replay speed: 1.0 recorded timing, 2.0 twice as fast, 0 as fast as possible', 0.0, 1000.0)),
    'log_file': ('', lambda: _string(
        'write every received and transmitted frame to this CAN log; empty: no log')),
    'command_rate': (0.0, lambda: _float(
        'Hz, command frame rate; 0: the mapping file\'s (50 Hz)', 0.0, 1000.0)),
    'command_timeout': (0.0, lambda: _float(
        's without a fresh damper/command before 0 A is sent, and the oldest command stamp '
        'forwarded; 0: the mapping file\'s (0.2 s)', 0.0, 10.0)),
    'chassis_frame_id': ('base_link', lambda: _string('header.frame_id of chassis/state (REP 105)')),
    'boom_frame_id': ('boom_link', lambda: _string('header.frame_id of boom/state and boom/heights')),
    'publish_range': (False, lambda: ParameterDescriptor(
        description='also publish sensor_msgs/Range per ultrasonic sensor on boom/range/<name> '
                    '(frame <name>_link), for RViz/Foxglove', read_only=True)),
    'range_field_of_view': (0.35, lambda: _float(
        'rad, Range.field_of_view of the ultrasonic sensors', 0.0, 3.14159)),
    'publish_raw_frames': (True, lambda: ParameterDescriptor(
        description='publish every frame received on can/rx and every frame sent on can/tx '
                    '(can_msgs/Frame, stamped with the frame time, frame_id the channel)',
        read_only=True)),
}
_FRAME_PARAMETERS = ('chassis_frame_id', 'boom_frame_id')


def allowed(name: str, table: Table = PARAMETERS) -> str:
    """A parameter's allowed values in words, for the one-line refusal."""
    default, make = table[name]
    d = make()
    if d.floating_point_range:
        r = d.floating_point_range[0]
        return f'a number in [{r.from_value:g}, {r.to_value:g}]'
    if d.integer_range:
        r = d.integer_range[0]
        return f'an integer in [{r.from_value}, {r.to_value}]'
    if isinstance(default, bool):
        return 'true or false'
    return 'a string'


def _declare(node: Node, name: str, table: Table = PARAMETERS) -> Any:
    default, make = table[name]
    try:
        value = node.declare_parameter(name, default, make()).value
    except Exception as error:  # rclpy's type/range refusal: one line, no traceback
        given = getattr(node, '_parameter_overrides', {}).get(name)
        shown = f' = {given.value!r}' if given is not None else ''
        raise BridgeConfigError(f'parameter {name!r}{shown} invalid: allowed {allowed(name, table)} '
                                f'({type(error).__name__})') from None
    if name in _FRAME_PARAMETERS:
        try:
            check_frame_id(name, value)
        except ValueError as error:
            raise BridgeConfigError(str(error)) from None
    return value


def _parameters(node: Node, table: Table) -> dict[str, Any]:
    """The values of ``table``'s parameters: declared the first time (a re-configure keeps them)."""
    return {name: (node.get_parameter(name).value if node.has_parameter(name)
                   else _declare(node, name, table)) for name in table}


class BridgeNode(LifecycleNode):
    """CAN <-> ROS bridge, a managed (lifecycle) node. ``bus``: an open python-can bus to use
    (not shut down by the node); ``bus_opener``: a callable returning a new bus, called again
    after every fault. Without either, the interface in the parameters/mapping file is opened.
    Node kwargs (context, parameter_overrides, ...) pass through.

    configure loads the mapping/DBC and opens the bus; activate starts publishing and the
    command frames; deactivate sends one 0 A frame and stops them; cleanup closes the bus.
    With ``autostart`` (parameter, default true; the keyword wins) the constructor configures
    and activates, raising BridgeConfigError on a bad mapping/DBC; otherwise the node waits,
    unconfigured, for a manager (the composer or ``ros2 lifecycle set``)."""

    def __init__(self, node_name: str = 'bridge', *, bus: can.BusABC | None = None,
                 bus_opener: Callable[[], can.BusABC] | None = None,
                 autostart_replay: bool = True, autostart: bool | None = None,
                 **kwargs: Any) -> None:
        """``autostart_replay=False``: a replay waits for start_replay(), so a composer can
        first let its other nodes connect (nothing of a fast replay is published unheard)."""
        super().__init__(node_name, **kwargs)
        self._given_bus, self._given_opener = bus, bus_opener
        self._autostart_replay = autostart_replay
        self.transition_error: Exception | None = None  # why the last transition failed
        self.bus: ManagedBus | None = None
        self._replay: ReplaySource | None = None
        self._log_writer: can.Listener | None = None
        self._link: AddressLink | None = None  # the J1939 address claim (live bus, claiming on)
        self._active = False
        self._ros_made = False
        self.commands_rejected = self.frames_transmitted = self.published = self.commands_stale = 0
        self.raw_unpublishable = 0  # frames can_msgs/Frame cannot hold (CAN FD, a bad stamp)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        declared = self.declare_parameter('autostart', True, ParameterDescriptor(
            description='configure and activate at start; false: wait for a lifecycle manager',
            read_only=True)).value
        self._managed = not (autostart if autostart is not None else bool(declared))
        self.report_transition_errors = self._managed  # a composer reporting them sets False
        if not self._managed:
            self._start()

    def _start(self) -> None:
        for name, trigger in (('configure', self.trigger_configure), ('activate', self.trigger_activate)):
            if trigger() != TransitionCallbackReturn.SUCCESS:
                raise self.transition_error or BridgeError(f'bridge: {name} failed')

    @property
    def active(self) -> bool:
        return self._active

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.transition_error = None
        try:
            self._configure()
        except Exception as error:  # kept for the composer; the node stays unconfigured
            self.transition_error = error
            if self.report_transition_errors:  # autostart or a composer raise it: one line
                self.get_logger().error(f'configure failed: {error}')
            self._release()
            return TransitionCallbackReturn.FAILURE
        return TransitionCallbackReturn.SUCCESS

    def _configure(self) -> None:
        p = _parameters(self, PARAMETERS)
        config_file = p['config_file'] or default_config_file()
        if not config_file:
            raise BridgeConfigError('parameter config_file: empty and package boom_roll_bridge '
                                    'is not installed (no share/boom_roll_bridge/config)')
        config, db = load_bridge_config(config_file, p['dbc_file'] or None)
        bus_spec = config.bus
        for key in ('interface', 'channel', 'bitrate'):
            if p[key]:
                bus_spec = dataclasses.replace(bus_spec, **{key: p[key]})
        self.config = dataclasses.replace(config, bus=bus_spec)
        self.codec = Codec(self.config, db)
        cmd = self.config.command
        self.scheduler = CommandScheduler(p['command_rate'] or cmd.rate_hz,
                                          p['command_timeout'] or cmd.timeout_s)
        self._chassis_frame, self._boom_frame = p['chassis_frame_id'], p['boom_frame_id']
        self._range_fov = p['range_field_of_view']
        if not self._ros_made:  # publishers, subscription, timers: once (a re-configure keeps them)
            self._make_ros_entities(p, db)
        self._log_writer = open_log_writer(p['log_file']) if p['log_file'] else None
        self._replay_notes_logged, self._replay_summarized = 0, False
        self._replay_now = 0.0  # the latest replayed frame's time (_scheduler_now)
        self._replay = None
        # A log file has no bus to claim an address on.
        self._link = None if p['replay_file'] else self._address_link()
        if p['replay_file']:
            self._listener = BoundedQueueListener(bus_spec.receive_queue_size, self._wake.trigger)
            self._source = p['replay_file']
            self._replay = ReplaySource(p['replay_file'], p['replay_rate'], self._replay_sink,
                                        topic=p['replay_topic'])
        else:
            bus, bus_opener = self._given_bus, self._given_opener
            if bus is not None:
                opener, owns = (lambda: bus), False
            elif bus_opener is not None:
                opener, owns = bus_opener, True
            else:
                where = ('parameter interface' if p['interface']
                         else f'{config_file}: bus.interface')
                check_interface(bus_spec.interface, where)
                filters = self.codec.receive_filters() if bus_spec.receive_filters else None
                if filters is not None and self._link is not None:
                    filters += RECEIVE_FILTERS
                opener, owns = (lambda: open_bus(bus_spec, filters)), True
            self.bus = ManagedBus(
                opener, queue_size=bus_spec.receive_queue_size, on_ready=self._wake.trigger,
                owns_bus=owns, backoff_initial_s=bus_spec.reconnect_initial_s,
                backoff_max_s=bus_spec.reconnect_max_s,
                send_failures_before_reconnect=bus_spec.send_failures_before_reconnect,
                idle_warn_s=bus_spec.idle_warn_s)
            self._listener = self.bus.listener
            self._source = f'{bus_spec.interface}:{bus_spec.channel}'
        self._raw_channel = str(bus_spec.channel)
        self._last_levels: tuple[int, ...] = ()
        if self.bus is not None:
            self.bus.start()
            self._log_bus_events()
        self.get_logger().info(
            f'bridge: {self._source}, mapping {config_file}, DBC {self.config.dbc_path}, '
            f'command {self.codec.command_frame_id[0]:#x} at {1 / self.scheduler.period_s:g} Hz, '
            f'timeout {self.scheduler.timeout_s:g} s; ' + (
                'no J1939 address claim' if self._link is None else
                f'J1939 address claim: 0x{self._link.claimer.config.preferred_address:02X}, '
                f'NAME 0x{self._link.claimer.name.value:016X}'))

    def _address_link(self) -> AddressLink | None:
        """The J1939 address claim as the j1939.* parameters say; None: claiming off."""
        table = j1939_parameters(self.config.j1939, self.codec.command_frame_id[1])
        config = j1939_config(_parameters(self, table))
        return None if config is None else AddressLink(config, self._send)

    def _make_ros_entities(self, p: dict[str, Any], db: Any) -> None:
        self._ranges: list[tuple[Any, Range]] = []
        try:
            self._pub_chassis = publisher(self, ChassisState, 'chassis/state', 10)
            self._pub_boom = publisher(self, BoomState, 'boom/state', 10)
            self._pub_heights = publisher(self, BoomHeights, 'boom/heights', 10)
            self._pub_diag = publisher(self, DiagnosticArray, '/diagnostics', 10)
            if p['publish_range']:
                self._ranges = self._range_publishers(db)
            self._sub_command = subscription(self, DamperCommand, 'damper/command', self._on_command,
                                             COMMAND_QOS)
            self._pub_rx = self._pub_tx = None
            if p['publish_raw_frames']:
                self._pub_rx = publisher(self, Frame, RX_TOPIC, RAW_QOS)
                self._pub_tx = publisher(self, Frame, TX_TOPIC, RAW_QOS)
            check_qos_overrides(self, {n: None for n in getattr(self, '_parameter_overrides', {})})
        except QosOverrideError as error:
            raise BridgeConfigError(str(error)) from None
        self._wake = self.create_guard_condition(self._drain)
        # /diagnostics is one topic for every namespace: the status names say whose they are.
        ns = self.get_namespace().strip('/')
        self._diag_prefix = f'{ns}/' if ns else ''
        self.create_timer(self.scheduler.tick_period_s, self._on_command_tick, clock=self._steady)
        self.create_timer(0.05, self._on_poll, clock=self._steady)
        self.create_timer(1.0, self._publish_diagnostics, clock=self._steady)
        self._ros_made = True

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._active = True
        self._poll_address()  # the claim goes out now, not at the next timer
        if self._replay is not None and self._autostart_replay:
            self._replay.start()
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._stop()
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._stop()
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def _stop(self) -> None:
        """Leave the dampers passive: one 0 A frame, then nothing more is sent or published."""
        if not self._active:
            return
        self._active = False
        self._transmit(Transmission(passive_command(time.monotonic()), True))
        if self._link is not None:
            self._link.stop()

    def _release(self) -> None:
        """Stop the replay, close the bus and the CAN log (each at most once)."""
        self._active = False
        if self._replay is not None:
            self._replay.stop()
        if self.bus is not None:
            self.bus.close()
            self.bus = None
        if self._log_writer is not None:
            self._log_writer.stop()
            self._log_writer = None

    def _range_publishers(self, db: Any) -> list[tuple[Any, Range]]:
        """One Range publisher and message template per ultrasonic sensor of the mapping; the
        limits are the DBC signal's minimum and maximum in metres."""
        spec = self.config.heights
        out: list[tuple[Any, Range]] = []
        for sensor in spec.sensors if spec is not None else ():
            signal = db.get_message_by_name(sensor.ref.message).get_signal_by_name(sensor.ref.signal)
            lo, hi = (sorted(abs(sensor.ref.to_si) * float(v) for v in (signal.minimum, signal.maximum))
                      if signal.minimum is not None and signal.maximum is not None else (0.0, float('inf')))
            template = Range(radiation_type=Range.ULTRASOUND, field_of_view=float(self._range_fov),
                             min_range=float(lo), max_range=float(hi))
            template.header.frame_id = f'{sensor.name}_link'
            out.append((publisher(self, Range, f'boom/range/{sensor.name}', 10), template))
        return out

    def feed(self, frame: can.Message) -> None:
        """Handle one frame now, on the caller's thread (a lock-step replay drives the bridge
        this way instead of through the bus queue)."""
        self._handle_frame(frame)

    @property
    def sensor_publishers(self) -> list[Any]:
        return [self._pub_chassis, self._pub_boom, self._pub_heights]

    @property
    def raw_frame_publishers(self) -> list[Any]:
        """can/rx and can/tx (none with publish_raw_frames false)."""
        return [p for p in (self._pub_rx, self._pub_tx) if p is not None]

    def start_replay(self) -> None:
        if self._replay is not None and not self._replay.started:
            self._replay.start()

    def replay_frames(self) -> Any:
        """The replay log's frames for a composer that paces them itself (lock-step); what was
        read lands in the same report as a threaded replay's."""
        assert self._replay is not None, 'no replay_file'
        return self._replay.frames_of_log()

    def replay_summary(self) -> tuple[str, bool]:
        """The replay's one-line summary, and whether it replayed everything: False when no
        frame decoded or a line/frame of the log was lost."""
        assert self._replay is not None, 'no replay_file'
        s, report = self.codec.stats, self._replay.report
        text = report.summary(s.decoded, s.unknown_id, s.wrong_length + s.undecodable)
        if self._replay.error is not None:
            return f'{text}; {self._replay.error}', False
        if s.decoded == 0:
            return f'{text}; no usable frame in the log', False
        return text, not report.lost

    def finish_replay(self) -> int:
        """At the end of a replay: its summary logged (once), and the exit code it earns:
        0 all replayed, 1 something lost or no usable frame, 2 the log could not be read."""
        assert self._replay is not None, 'no replay_file'
        self._log_replay(final=True)
        if self._replay.error is not None:
            return 2
        return 0 if self.replay_summary()[1] else 1

    @property
    def replay_finished(self) -> bool:
        """A replayed log has been read to its end and every frame of it handled."""
        return (self._replay is not None and self._replay.done
                and self._listener.queue.empty())

    # --- receive ------------------------------------------------------------------------

    def _replay_sink(self, frame: can.Message) -> None:
        # A file can wait for a stalled consumer: block instead of dropping.
        q = self._listener.queue
        while self._replay is not None and not self._replay.stopping:
            try:
                q.put(frame, timeout=0.1)
            except queue.Full:  # look at stopping again, then retry
                continue
            self._listener.received += 1
            self._wake.trigger()
            return

    def _drain(self) -> None:
        frames = self._listener.drain(DRAIN_BATCH)
        for frame in frames:
            self._handle_frame(frame)
        if len(frames) == DRAIN_BATCH:
            self._wake.trigger()

    def _scheduler_now(self) -> float:
        """The command scheduler's time: the steady clock on a bus; in a replay the log's own
        time (its latest frame), so the command timeout and the repeat rate count log seconds.
        On the wall clock a fast or stalled replay timed out between two of the log's frames and
        wrote 0 A frames that no controller decided into the output log."""
        return self._replay_now if self._replay is not None else time.monotonic()

    def _handle_frame(self, frame: can.Message) -> None:
        if self._replay is not None and frame.timestamp > self._replay_now:
            self._replay_now = frame.timestamp
        if self._log_writer is not None:
            self._log_writer.on_message_received(frame)
        if self._active:
            self._publish_raw(self._pub_rx, frame)
        if self._link is not None:
            self._link.on_frame(frame)  # before the codec: a contention is answered first
        try:
            for sample in self.codec.decode_all(frame):
                self._publish(sample)
        except Exception as exc:  # a node never dies on a frame
            self.codec.stats.undecodable += 1
            self.get_logger().warning(f'frame {frame.arbitration_id:#x} dropped: {exc}',
                                      throttle_duration_sec=LOG_THROTTLE_S)

    def _publish(self, sample: object) -> None:
        if not self._active:  # configured, not active: decoded (counted), not published
            return
        if self._link is not None and self._link.withhold_sample():  # cannot claim: fail safe
            return
        if isinstance(sample, ChassisSample):
            self._pub_chassis.publish(conv.chassis_to_msg(sample, self._chassis_frame))
        elif isinstance(sample, BoomSample):
            self._pub_boom.publish(conv.boom_to_msg(sample, self._boom_frame))
        elif isinstance(sample, HeightsSample):
            msg = conv.heights_to_msg(sample, self._boom_frame)
            self._pub_heights.publish(msg)
            for (pub, template), height, valid in zip(self._ranges, sample.heights, sample.valid, strict=False):
                # REP 117, as boom/heights carries it: +inf no echo, -inf too close, NaN invalid.
                h = float(height)
                pub.publish(Range(header=type(msg.header)(stamp=msg.header.stamp, frame_id=template.header.frame_id),
                                  radiation_type=template.radiation_type, field_of_view=template.field_of_view,
                                  min_range=template.min_range, max_range=template.max_range,
                                  range=h if valid or not math.isfinite(h) else math.nan))
        self.published += 1

    # --- transmit -------------------------------------------------------------------------

    def _on_command(self, msg: DamperCommand) -> None:
        if not self._active:
            return
        try:
            sample = conv.command_from_msg(msg)
        except Exception as exc:
            self.commands_rejected += 1
            self.get_logger().warning(f'/damper/command rejected: {exc}',
                                      throttle_duration_sec=LOG_THROTTLE_S)
            return
        # Only an actuator on a bus is protected this way: a replay has none, and its commands
        # carry the log's times while the bridge runs on the wall clock.
        age = self.get_clock().now().nanoseconds * 1e-9 - conv.stamp_from_msg(msg.header.stamp)
        if self.bus is not None and self.scheduler.timeout_s < age < CLOCK_MISMATCH_S:
            self.commands_stale += 1
            self.get_logger().warning(
                f'damper/command stamped {age:.3f} s ago (timeout {self.scheduler.timeout_s:g} s): '
                f'not sent ({self.commands_stale} so far)', throttle_duration_sec=LOG_THROTTLE_S)
            return
        was_timed_out = self.scheduler.timed_out
        self._transmit(self.scheduler.on_command(sample, self._scheduler_now()))
        if was_timed_out:
            self.get_logger().info('/damper/command arriving: forwarding it')
            self._publish_diagnostics()

    def _on_command_tick(self) -> None:
        if not self._active:
            return
        self._poll_address()
        was_timed_out = self.scheduler.timed_out
        tx = self.scheduler.on_tick(self._scheduler_now())
        if tx is not None:
            self._transmit(tx)
        if self.scheduler.timed_out and not was_timed_out:
            self.get_logger().warning(
                f'no /damper/command for {self.scheduler.timeout_s:g} s: transmitting 0 A')
            self._publish_diagnostics()

    def _transmit(self, tx: Transmission) -> None:
        try:
            # The node clock: the bus's wall time live, the sim time of a bench (use_sim_time).
            frame = self.codec.encode_command(tx.command, timestamp=self.get_clock().now().nanoseconds * 1e-9)
        except BridgeError as exc:
            self.commands_rejected += 1
            self.get_logger().warning(f'/damper/command rejected: {exc}',
                                      throttle_duration_sec=LOG_THROTTLE_S)
            return
        if self._link is not None:  # from the claimed address, and only once claimed
            sendable = self._link.outgoing(frame)
            if sendable is None:
                return
            frame = sendable
        # Defence in depth: nothing but the configured command frame may reach the bus.
        if not self.codec.is_command_id(frame.arbitration_id, frame.is_extended_id):
            return
        if self._send(frame):
            self.frames_transmitted += 1

    def _send(self, frame: can.Message) -> bool:
        """Log and transmit one frame (the command, or the address claim's own frames)."""
        if self._log_writer is not None:
            self._log_writer.on_message_received(frame)
        if self.bus is None or not self.bus.send(frame):
            return False
        # Also the 0 A frame of deactivate and the address claim: the bag shows what went out.
        self._publish_raw(self._pub_tx, frame)
        return True

    def _publish_raw(self, pub: Any, frame: can.Message) -> None:
        if pub is None:
            return
        try:
            f = to_fields(frame, self._raw_channel)
            sec, nanosec = f.stamp
            msg = Frame(header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=f.frame_id),
                        **f.as_kwargs())
        except FrameError as exc:  # what Frame cannot hold: counted and logged, never a crash
            self.raw_unpublishable += 1
            self.get_logger().warning(f'frame {frame.arbitration_id:#x} not published raw: {exc}',
                                      throttle_duration_sec=LOG_THROTTLE_S)
            return
        pub.publish(msg)

    def _poll_address(self) -> None:
        if self._link is not None and self._active and self.bus is not None:
            if self._link.claiming:  # a contention already received counts before the hold-off ends
                self._drain()
            self._link.poll(self.bus.connection)
            for problem, text in self._link.pop_events():
                if problem:  # rclpy wants one severity per call site
                    self.get_logger().error(text)
                else:
                    self.get_logger().info(text)

    @property
    def can_transmit(self) -> bool:
        """The command frame may go out: the J1939 address is claimed (or claiming is off)."""
        return self._link is None or self._link.can_transmit

    # --- faults and diagnostics -------------------------------------------------------------

    def _on_poll(self) -> None:
        if self.bus is not None:
            self.bus.poll()
            self._log_bus_events()
        self._drain()
        if self._replay is not None:
            self._log_replay()
        levels = tuple(int(r.level) for r in self.reports())
        if levels != self._last_levels:
            self._publish_diagnostics()

    def _log_replay(self, final: bool = False) -> None:
        assert self._replay is not None
        notes = self._replay.report.notes
        for note in notes[self._replay_notes_logged:]:
            self.get_logger().warning(note)
        self._replay_notes_logged = len(notes)
        if self._replay.error is not None:
            self.get_logger().error(str(self._replay.error), throttle_duration_sec=60.0)
        finished = self._replay.report.finished or self._replay.error is not None
        if not self._replay_summarized and (final or (finished and self._listener.queue.empty())):
            self._replay_summarized = True
            text, ok = self.replay_summary()
            (self.get_logger().info if ok else self.get_logger().warning)(text)

    def _log_bus_events(self) -> None:
        assert self.bus is not None
        for event in self.bus.pop_events():
            self.get_logger().warning(f'CAN {self._source}: {event}')

    def reports(self) -> list[StatusReport]:
        now = self._scheduler_now()
        state = CommandState(
            timed_out=self.scheduler.timed_out,
            since_last_command_s=self.scheduler.since_last_command(now),
            timeout_s=self.scheduler.timeout_s, frames_sent=self.frames_transmitted,
            timeouts=self.scheduler.timeouts, rejected=self.commands_rejected)
        reports = [bus_report(self.bus.stats() if self.bus else None, self._source),
                   decode_report(self.codec.stats), command_report(state)]
        if self._link is not None:
            reports.append(claim_report(self._link.status()))
        return reports

    def _publish_diagnostics(self) -> None:
        if not self._active:
            return
        reports = self.reports()
        self._last_levels = tuple(int(r.level) for r in reports)
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        array.status = [DiagnosticStatus(
            level=bytes([int(r.level)]), name=self._diag_prefix + r.name, message=r.message,
            hardware_id=HARDWARE_ID,
            values=[KeyValue(key=k, value=v) for k, v in r.values]) for r in reports]
        self._pub_diag.publish(array)

    def destroy_node(self) -> None:
        self._release()
        super().destroy_node()


def _parser() -> argparse.ArgumentParser:
    lines = [f'  {name} (default {default!r}): {make().description}'
             for name, (default, make) in PARAMETERS.items()]
    return argparse.ArgumentParser(
        prog='bridge', formatter_class=argparse.RawDescriptionHelpFormatter,
        description='CAN bridge: CAN frames -> chassis/state boom/state boom/heights (relative names: '
                    '-r __ns:=/NS moves them; boom/range/<name> with publish_range), damper/command '
                    '(latest only, stale ones dropped) -> damper command frame; faults on /diagnostics; '
                    'every frame received raw on can/rx, every frame sent on can/tx (can_msgs/Frame). '
                    'QoS: qos_overrides.<topic>.<publisher|subscription>.<history|depth|reliability>.',
        epilog='ROS parameters (--ros-args -p name:=value or --params-file):\n'
               + '\n'.join(lines + J1939_HELP))


def main(args: Sequence[str] | None = None) -> int:
    argv = list(sys.argv if args is None else args)
    from rclpy.utilities import remove_ros_args

    try:
        user_args = remove_ros_args(argv)[1:]
    except Exception as error:  # a broken --params-file or bad --ros-args
        print(f'bridge: cannot start ROS: {error}', file=sys.stderr)
        return 2
    _parser().parse_args(user_args)
    # BridgeError: a bad mapping, DBC or log file
    return run_node('bridge', argv, BridgeNode, (BridgeError,))


if __name__ == '__main__':
    sys.exit(main())
