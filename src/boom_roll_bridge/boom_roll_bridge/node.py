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

Frames arrive from one frame source (frame_source: the live bus on python-can's Notifier
thread, or a replayed log on its thread), wait in a bounded queue and are drained on the
executor thread, woken by a guard condition; each goes through the pure pipeline (pipeline:
log, raw fields, J1939 link, decode) once and what it gives is published. A command goes the
other way through the same pipeline (encode, claimed address, TX whitelist) to the source.
A composer can put BridgeNode on its own executor beside other nodes, and hand it an open bus.
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

import can
from can_msgs.msg import Frame
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Range

from boom_roll_bridge.bridge_params import FRAME_PARAMETERS, PARAMETERS
from boom_roll_bridge.bus import ManagedBus
from boom_roll_bridge.codec import Codec
from boom_roll_bridge.command import CommandScheduler, Transmission, passive_command
from boom_roll_bridge.diagnostics import (
    CommandState,
    StatusReport,
    bus_report,
    claim_report,
    command_report,
    decode_report,
)
from boom_roll_bridge.errors import BridgeConfigError, BridgeError
from boom_roll_bridge.frame_source import FrameSource
from boom_roll_bridge.j1939_link import AddressLink
from boom_roll_bridge.j1939_params import HELP as J1939_HELP
from boom_roll_bridge.j1939_params import check_identity, j1939_config, j1939_parameters
from boom_roll_bridge.mapping import load_bridge_config
from boom_roll_bridge.pipeline import Pipeline, sample_dispatch
from boom_roll_bridge.raw_frames import RX_TOPIC, TX_TOPIC, FrameError, to_fields
from boom_roll_bridge.replay import open_log_writer
from boom_roll_bridge.replay_feed import ReplayFeed
from boom_roll_bridge.ros_out import diagnostics_msg, frame_msg, range_msg, range_templates
from boom_roll_bridge.sources import bus_source, replay_source, source_label
from boom_roll_bridge.topic_transport import TopicSource
from boom_roll_common import conversions as conv
from boom_roll_common.config_files import ConfigNotFoundError, config_file
from boom_roll_common.managed_node import AUTOSTART_HELP, ManagedNode
from boom_roll_common.node_params import declare_table, refuse_undeclared
from boom_roll_common.param_specs import ParamSpec, ParamSpecError, check_params_files
from boom_roll_common.param_specs import params_files as find_params_files
from boom_roll_common.program import ROS_ARGS_ERRORS, run_node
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


def _parameters(node: Node, specs: Sequence[ParamSpec]) -> dict[str, Any]:
    """The values of ``specs``, declared the first time (a re-configure keeps them);
    BridgeConfigError names a bad one and its rule."""
    try:
        values = declare_table(node, specs)
        for name in FRAME_PARAMETERS:
            if name in values:
                check_frame_id(name, values[name])
    except ValueError as error:  # ParamSpecError, check_frame_id's
        raise BridgeConfigError(str(error)) from None
    return values


class BridgeNode(ManagedNode):
    """CAN <-> ROS bridge, a managed (lifecycle) node (boom_roll_common.managed_node).
    ``bus``: an open python-can bus to use (not shut down by the node); ``bus_opener``: a
    callable returning a new bus, called again after every fault. Without either, the interface
    in the parameters/mapping file is opened. Node kwargs (context, parameter_overrides, ...)
    pass through.

    configure loads the mapping/DBC and opens the frame source (bus or replay); activate starts
    publishing and the command frames; deactivate sends one 0 A frame and stops them; cleanup
    closes the source. With ``autostart`` (parameter, default true; the keyword wins) the
    constructor configures and activates, raising BridgeConfigError on a bad mapping/DBC;
    otherwise the node waits, unconfigured, for a manager (the composer or ``ros2 lifecycle
    set``). A lifecycle request for a transition the state does not have is answered success
    false and changes nothing."""

    refusals = (BridgeError,)
    config_error = BridgeConfigError

    def __init__(self, node_name: str = 'bridge', *, bus: can.BusABC | None = None,
                 bus_opener: Callable[[], can.BusABC] | None = None,
                 autostart_replay: bool = True, autostart: bool | None = None,
                 params_files: Sequence[str] = (), **kwargs: Any) -> None:
        """``autostart_replay=False``: a replay waits for start_replay(), so a composer can
        first let its other nodes connect (nothing of a fast replay is published unheard).
        ``params_files``: the --params-file paths of the process's global ROS arguments (rclpy
        does not expose them); those of ``cli_args`` are found here. Each must have an entry
        for this node: a file meant for another node (a controller preset) is refused."""
        super().__init__(node_name, autostart=autostart, **kwargs)
        self._files = [*params_files, *find_params_files(kwargs.get('cli_args') or [])]
        self._given_bus, self._given_opener = bus, bus_opener
        self._autostart_replay = autostart_replay
        self.bus: ManagedBus | None = None  # the live bus (None: none, or a replay)
        self.source: FrameSource | None = None  # where frames come from: the bus or a replay
        self._replay: ReplayFeed | None = None
        self._link: AddressLink | None = None  # the J1939 address claim (live bus, claiming on)
        self._pipeline: Pipeline | None = None
        self._ros_made = False
        self.commands_rejected = self.frames_transmitted = self.published = self.commands_stale = 0
        self.raw_unpublishable = 0  # frames can_msgs/Frame cannot hold (CAN FD, a bad stamp)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._autostart()

    # --- lifecycle ----------------------------------------------------------------------------
    def _configure(self) -> None:
        p = self._read_parameters()
        config_file = p['config_file'] or default_config_file()
        if not config_file:
            raise BridgeConfigError('parameter config_file: empty and package boom_roll_bridge '
                                    'is not installed (no share/boom_roll_bridge/config)')
        config, db = load_bridge_config(config_file, p['dbc_file'] or None)
        spec = config.bus
        for key in ('interface', 'channel', 'bitrate'):
            if p[key]:
                spec = dataclasses.replace(spec, **{key: p[key]})
        self.config = dataclasses.replace(config, bus=spec)
        self.codec = Codec(self.config, db)
        cmd = self.config.command
        self.scheduler = CommandScheduler(p['command_rate'] or cmd.rate_hz,
                                          p['command_timeout'] or cmd.timeout_s)
        self._chassis_frame, self._boom_frame = p['chassis_frame_id'], p['boom_frame_id']
        if not self._ros_made:  # publishers, subscription, timers: once (a re-configure keeps them)
            self._make_ros_entities(p, db)
        j1939 = j1939_config(_parameters(self, j1939_parameters(
            self.config.j1939, self.codec.command_frame_id[1])))  # declared in replay too
        try:  # every parameter and QoS override is declared now: the rest are typos
            refuse_undeclared(self)
        except ParamSpecError as error:
            raise BridgeConfigError(str(error)) from None
        # A log file has no bus to claim an address on.
        j1939 = None if p['replay_file'] else j1939
        self._link = None if j1939 is None else AddressLink(j1939, self._send)
        self._open_source(p, spec, config_file)
        self._pipeline = Pipeline(self.codec, channel=str(spec.channel), link=self._link,
                                  log=open_log_writer(p['log_file']) if p['log_file'] else None,
                                  raw=self._pub_rx is not None)
        self._last_levels: tuple[int, ...] = ()
        assert self.source is not None
        self.source.start()
        self._log_source_events()
        self.get_logger().info(
            f'bridge: {self._source}, mapping {config_file}, DBC {self.config.dbc_path}, '
            f'command {self.codec.command_frame_id[0]:#x} at {1 / self.scheduler.period_s:g} Hz, '
            f'timeout {self.scheduler.timeout_s:g} s; ' + (
                'no J1939 address claim' if self._link is None else
                f'J1939 address claim: 0x{self._link.claimer.config.preferred_address:02X}, '
                f'NAME 0x{self._link.claimer.name.value:016X}'))

    def _read_parameters(self) -> dict[str, Any]:
        try:
            self._sources = check_params_files(self._files, self.get_fully_qualified_name())
        except ParamSpecError as error:
            raise BridgeConfigError(str(error)) from None
        return _parameters(self, PARAMETERS)

    def _open_source(self, p: dict[str, Any], spec: Any, config_file: str) -> None:
        self._replay_summarized = False
        if p['replay_file']:
            self._replay = replay_source(p, spec, self._wake.trigger)
            self.source, self.bus = self._replay, None
        elif p['transport'] == 'topics':  # the bus is ros2_socketcan's: a real one
            check_identity(self._link.claimer.config if self._link else None, 'topics')
            self.source = TopicSource(self, queue_size=spec.receive_queue_size, channel=str(spec.channel),
                                      idle_warn_s=spec.idle_warn_s, on_ready=self._wake.trigger)
            self.bus = self._replay = None
        else:
            where = 'parameter interface' if p['interface'] else f'{config_file}: bus.interface'
            self.bus = bus_source(spec, self.codec, claim=self._link.claimer.config if self._link else None,
                                  given_bus=self._given_bus, given_opener=self._given_opener,
                                  where=where, on_ready=self._wake.trigger)
            self.source, self._replay = self.bus, None
        self._source = source_label(self.source, spec)

    def _make_ros_entities(self, p: dict[str, Any], db: Any) -> None:
        self._ranges: list[tuple[Any, Range]] = []
        try:
            self._pub_chassis = publisher(self, ChassisState, 'chassis/state', 10)
            self._pub_boom = publisher(self, BoomState, 'boom/state', 10)
            self._pub_heights = publisher(self, BoomHeights, 'boom/heights', 10)
            self._pub_diag = publisher(self, DiagnosticArray, '/diagnostics', 10)
            if p['publish_range']:
                self._ranges = [(publisher(self, Range, f'boom/range/{name}', 10), template)
                                for name, template in range_templates(self.config, db,
                                                                      p['range_field_of_view'])]
            self._sub_command = subscription(self, DamperCommand, 'damper/command', self._on_command,
                                             COMMAND_QOS)
            self._pub_rx = self._pub_tx = None
            if p['publish_raw_frames']:
                self._pub_rx = publisher(self, Frame, RX_TOPIC, RAW_QOS)
                self._pub_tx = publisher(self, Frame, TX_TOPIC, RAW_QOS)
            check_qos_overrides(self, {n: None for n in getattr(self, '_parameter_overrides', {})})
        except QosOverrideError as error:
            raise BridgeConfigError(str(error)) from None
        self._publish_sample = sample_dispatch({
            ChassisSample: lambda s: self._pub_chassis.publish(conv.chassis_to_msg(s, self._chassis_frame)),
            BoomSample: lambda s: self._pub_boom.publish(conv.boom_to_msg(s, self._boom_frame)),
            HeightsSample: self._publish_heights})
        self._wake = self.create_guard_condition(self._drain)
        # /diagnostics is one topic for every namespace: the status names say whose they are.
        ns = self.get_namespace().strip('/')
        self._diag_prefix = f'{ns}/' if ns else ''
        self.create_timer(self.scheduler.tick_period_s, self._on_command_tick, clock=self._steady)
        self.create_timer(0.05, self._on_poll, clock=self._steady)
        self.create_timer(1.0, self._publish_diagnostics, clock=self._steady)
        self._ros_made = True

    def _activate(self) -> None:
        self._poll_address()  # the claim goes out now, not at the next timer
        if self._replay is not None and self._autostart_replay:
            self._replay.start_replay()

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
        if self.source is not None:
            self.source.close()
        self.bus = self.source = None
        if self._pipeline is not None:
            self._pipeline.close()

    # --- receive: source -> pipeline -> publish ----------------------------------------------
    def _drain(self) -> None:
        if self.source is None:
            return
        frames = self.source.drain(DRAIN_BATCH)
        for frame in frames:
            self._on_frame(frame)
        if len(frames) == DRAIN_BATCH:
            self._wake.trigger()

    def feed(self, frame: can.Message) -> None:
        """Handle one frame now, on the caller's thread (a lock-step replay drives the bridge
        this way instead of through the source's queue)."""
        self._on_frame(frame)

    def _on_frame(self, frame: can.Message) -> None:
        assert self._pipeline is not None
        out = self._pipeline.receive(frame, publishing=self._active)
        if out.raw is not None and self._pub_rx is not None:
            self._pub_rx.publish(frame_msg(out.raw))
        elif out.raw_error:
            self._raw_unpublishable(frame, out.raw_error)
        if out.decode_error:
            self.get_logger().warning(f'frame {frame.arbitration_id:#x} dropped: {out.decode_error}',
                                      throttle_duration_sec=LOG_THROTTLE_S)
        if not self._active or self._pipeline.withhold_samples():  # configured, not active:
            return  # decoded (counted), not published; J1939 cannot claim: fail safe
        for sample in out.samples:
            self._publish_sample(sample)
            self.published += 1

    def _publish_heights(self, sample: HeightsSample) -> None:
        msg = conv.heights_to_msg(sample, self._boom_frame)
        self._pub_heights.publish(msg)
        for (pub, template), height, valid in zip(self._ranges, sample.heights, sample.valid, strict=False):
            pub.publish(range_msg(template, msg.header.stamp, height, valid))

    def _publish_raw(self, pub: Any, frame: can.Message) -> None:
        if pub is None:
            return
        try:
            fields = to_fields(frame, self._pipeline.channel if self._pipeline else '')
        except FrameError as exc:  # what Frame cannot hold: counted and logged, never a crash
            self._raw_unpublishable(frame, str(exc))
            return
        pub.publish(frame_msg(fields))

    def _raw_unpublishable(self, frame: can.Message, why: str) -> None:
        self.raw_unpublishable += 1
        self.get_logger().warning(f'frame {frame.arbitration_id:#x} not published raw: {why}',
                                  throttle_duration_sec=LOG_THROTTLE_S)

    @property
    def sensor_publishers(self) -> list[Any]:
        return [self._pub_chassis, self._pub_boom, self._pub_heights]

    @property
    def raw_frame_publishers(self) -> list[Any]:
        """can/rx and can/tx (none with publish_raw_frames false)."""
        return [p for p in (self._pub_rx, self._pub_tx) if p is not None]

    # --- replay -------------------------------------------------------------------------------
    @property
    def replay(self) -> ReplayFeed:
        """The replay source (parameter replay_file): its summary, exit code and losses()."""
        assert self._replay is not None, 'no replay_file'
        return self._replay

    def start_replay(self) -> None:
        if self._replay is not None:
            self._replay.start_replay()

    def replay_frames(self) -> Any:
        """The replay log's frames for a composer that paces them itself (lock-step); what was
        read lands in the same report as a threaded replay's."""
        return self.replay.frames_of_log()

    def replay_summary(self) -> tuple[str, bool]:
        """The replay's one-line summary, and whether it replayed everything: False when no
        frame decoded or a line/frame of the log was lost."""
        return self.replay.summary(self.codec.stats)

    def finish_replay(self) -> int:
        """At the end of a replay: its summary logged (once), and the exit code it earns:
        0 all replayed, 1 something lost or no usable frame, 2 the log could not be read."""
        self._log_replay(final=True)
        return self.replay.exit_code(self.codec.stats)

    @property
    def replay_finished(self) -> bool:
        """A replayed log has been read to its end and every frame of it handled."""
        return self._replay is not None and self._replay.finished

    def _scheduler_now(self) -> float:
        """The command scheduler's time: the steady clock on a bus; in a replay the log's own
        time (its latest frame), so the command timeout and the repeat rate count log seconds.
        On the wall clock a fast or stalled replay timed out between two of the log's frames and
        wrote 0 A frames that no controller decided into the output log."""
        if self._replay is not None and self._pipeline is not None:
            return self._pipeline.latest_stamp
        return time.monotonic()

    # --- transmit -------------------------------------------------------------------------

    def _on_command(self, msg: DamperCommand) -> None:
        if not self._active:
            return
        try:
            sample = conv.command_from_msg(msg)
        except (ValueError, TypeError) as exc:  # MessageError, a field numpy cannot take
            self.commands_rejected += 1
            self.get_logger().warning(f'/damper/command rejected: {exc}',
                                      throttle_duration_sec=LOG_THROTTLE_S)
            return
        # Only an actuator on a bus (its own or ros2_socketcan's) is protected this way: a replay
        # has none, and its commands carry the log's times while the bridge runs on the wall clock.
        age = self.get_clock().now().nanoseconds * 1e-9 - conv.stamp_from_msg(msg.header.stamp)
        if self._replay is None and self.scheduler.timeout_s < age < CLOCK_MISMATCH_S:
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
        if self._pipeline is None:
            return
        try:
            # The node clock: the bus's wall time live, the sim time of a bench (use_sim_time).
            frame = self._pipeline.command_frame(tx.command, self.get_clock().now().nanoseconds * 1e-9)
        except BridgeError as exc:
            self.commands_rejected += 1
            self.get_logger().warning(f'/damper/command rejected: {exc}',
                                      throttle_duration_sec=LOG_THROTTLE_S)
            return
        if frame is not None and self._send(frame):
            self.frames_transmitted += 1

    def _send(self, frame: can.Message) -> bool:
        """Log and transmit one frame (the command, or the address claim's own frames)."""
        if self._pipeline is not None:
            self._pipeline.sending(frame)
        if self.source is None or not self.source.send(frame):
            return False
        # Also the 0 A frame of deactivate and the address claim: the bag shows what went out.
        self._publish_raw(self._pub_tx, frame)
        return True

    def _poll_address(self) -> None:
        if self._link is not None and self._active and self.source is not None:
            if self._link.claiming:  # a contention already received counts before the hold-off ends
                self._drain()
            self._link.poll(self.source.connection)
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
        if self.source is not None:
            self.source.poll()
            self._log_source_events()
        self._drain()
        if self._replay is not None:
            self._log_replay()
        levels = tuple(int(r.level) for r in self.reports())
        if levels != self._last_levels:
            self._publish_diagnostics()

    def _log_replay(self, final: bool = False) -> None:
        replay = self.replay
        for note in replay.pop_events():
            self.get_logger().warning(note)
        if replay.error is not None:
            self.get_logger().error(str(replay.error), throttle_duration_sec=60.0)
        if not self._replay_summarized and (final or (replay.read_to_end and replay.listener.queue.empty())):
            self._replay_summarized = True
            text, ok = self.replay_summary()
            (self.get_logger().info if ok else self.get_logger().warning)(text)

    def _log_source_events(self) -> None:
        assert self.source is not None
        prefix = '' if self._replay is not None else f'CAN {self._source}: '
        for event in self.source.pop_events():
            self.get_logger().warning(prefix + event)

    def reports(self) -> list[StatusReport]:
        now = self._scheduler_now()
        state = CommandState(
            timed_out=self.scheduler.timed_out,
            since_last_command_s=self.scheduler.since_last_command(now),
            timeout_s=self.scheduler.timeout_s, frames_sent=self.frames_transmitted,
            timeouts=self.scheduler.timeouts, rejected=self.commands_rejected)
        reports = [bus_report(self.source.stats() if self.source else None, self._source),
                   decode_report(self.codec.stats), command_report(state)]
        if self._link is not None:
            reports.append(claim_report(self._link.status()))
        return reports

    def _publish_diagnostics(self) -> None:
        if not self._active:
            return
        reports = self.reports()
        self._last_levels = tuple(int(r.level) for r in reports)
        self._pub_diag.publish(diagnostics_msg(reports, self._diag_prefix, self.get_clock().now().to_msg()))

    def destroy_node(self) -> None:
        self._release()
        super().destroy_node()


def _parser() -> argparse.ArgumentParser:
    lines = [spec.help_line() for spec in PARAMETERS]
    return argparse.ArgumentParser(
        prog='bridge', formatter_class=argparse.RawDescriptionHelpFormatter,
        description='CAN bridge: CAN frames -> chassis/state boom/state boom/heights (relative names: '
                    '-r __ns:=/NS moves them; boom/range/<name> with publish_range), damper/command '
                    '(latest only, stale ones dropped) -> damper command frame; faults on /diagnostics; '
                    'every frame received raw on can/rx, every frame sent on can/tx (can_msgs/Frame). '
                    'QoS: qos_overrides.<topic>.<publisher|subscription>.<history|depth|reliability>. '
                    'With replay_file the program ends with the log: exit 0 all of it replayed, 1 '
                    'something lost (bad or skipped lines, a log cut short, frames out of time '
                    'order, stopped early: named in one line), 2 refused (an unreadable file).',
        epilog='ROS parameters (--ros-args -p name:=value or --params-file):\n'
               + '\n'.join([*lines, *J1939_HELP, AUTOSTART_HELP]))


def main(args: Sequence[str] | None = None) -> int:
    argv = list(sys.argv if args is None else args)
    from rclpy.utilities import remove_ros_args

    try:
        user_args = remove_ros_args(argv)[1:]
    except ROS_ARGS_ERRORS as error:  # a broken --params-file or bad --ros-args
        print(f'bridge: cannot start ROS: {error}', file=sys.stderr)
        return 2
    _parser().parse_args(user_args)
    files = find_params_files(argv)
    # BridgeError: a bad mapping, DBC or log file, a parameter or params file it cannot use
    return run_node('bridge', argv, lambda: BridgeNode(params_files=files), (BridgeError,),
                    done=lambda node: node.replay_finished, outcome=_outcome)


def _outcome(node: BridgeNode) -> tuple[int, str]:
    """A live bus: 0. A replay: 0 all of the log replayed, 1 a loss (named), 2 unreadable."""
    if node._replay is None:
        return 0, ''
    node.finish_replay()  # the summary, logged once
    return node.replay.outcome(node.codec.stats)


if __name__ == '__main__':
    sys.exit(main())
