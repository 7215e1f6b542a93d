"""The `sim` node: the plant on the ROS graph, publishing exactly what the CAN bridge would.

Publishes /chassis/state, /boom/state, /boom/heights at the sensor rates (stamps = arrival
time, latency inside the values, as on the bus), /sim/truth and /clock; takes the damper
current from /damper/command. Two ways to run:

* lock-step (default): per control period the sim integrates to t_k, publishes the samples
  due in (t_{k-1}, t_k], then /clock = t_k, and integrates further only once a command
  stamped >= t_k has come back. A run gives the same numbers whatever the machine's load.
* real time (`realtime:=true`): a wall-clock timer advances the plant; the latest command
  applies.

A missing command (no controller answering within `command_timeout` of wall time) or a NaN
current means 0 A, the MR damper's passive state, and is logged.
"""
from __future__ import annotations

import math
import sys
import time
from typing import Any, Callable, Optional, Sequence

from boom_roll_msgs.msg import ControllerStatus, DamperCommand, SimTruth
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rosgraph_msgs.msg import Clock

from boom_roll_common.conversions import stamp_to_msg
from boom_roll_common.program import run_node
from boom_roll_common.stamps import header_seconds
from boom_roll_sim.errors import SimError
from boom_roll_sim.machine import load_machine
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.simulation import Simulation
from boom_roll_sim.sim_publishing import SamplePublisher, truth_message

PASSIVE_CURRENT_A = 0.0


def _descriptor(description: str, *, low: Optional[float] = None, high: Optional[float] = None,
                integer: bool = False, read_only: bool = True) -> ParameterDescriptor:
    descriptor = ParameterDescriptor(description=description, read_only=read_only)
    if low is not None and high is not None:
        if integer:
            descriptor.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
        else:
            descriptor.floating_point_range = [FloatingPointRange(from_value=low, to_value=high)]
    return descriptor


class SimNode(Node):
    """The simulated sprayer. `sample_sink` replaces topic publishing (bench --through-can)."""

    def __init__(self, *, sample_sink: Optional[Callable[[Any], None]] = None,
                 command_source: Optional[Callable[[Optional[float]], Optional[float]]] = None,
                 count_forwarded: bool = False, autostart: bool = True,
                 flush_forwarded: Optional[Callable[[], None]] = None,
                 **kwargs: Any) -> None:
        """`sample_sink`/`command_source`: the CAN encoder's send and command poll (bench
        --through-can); `count_forwarded`: hold /clock until the bridge has republished every
        sample of the period, so the controller's tick sees them all (deterministic through
        CAN too); `autostart=False`: wait for start() (the bench first connects the graph)."""
        super().__init__('sim', **kwargs)
        p = self._declare_parameters()
        try:
            machine = load_machine(p['machine'])
            scenario = load_scenario(p['scenario'], machine)
            self.sim = Simulation(machine, scenario, seed=p['seed'])
        except (SimError, OSError, ValueError) as error:
            raise SimError(str(error)) from error
        self.duration = p['duration'] if p['duration'] > 0 else float(scenario.duration)
        self.metric_window = (float(scenario.metric_window[0]),
                              min(float(scenario.metric_window[1]), self.duration))
        self.step_period = p['step_period']
        self.command_timeout = p['command_timeout']
        self.lockstep = not p['realtime']
        self.finished = False
        self._current = PASSIVE_CURRENT_A
        self._waiting_since = 0.0
        self._awaiting_stamp: Optional[float] = None
        self._missing_commands = 0
        self._command_source = command_source
        self._pending_can = False
        self._answer_current: Optional[float] = None
        self._started = False
        self._autostart = autostart
        self._created = time.monotonic()
        self._count_forwarded = count_forwarded
        self._flush_samples = flush_forwarded or self._publisher_flush
        self._forwarded = 0
        self._pending_clock: Optional[float] = None
        if count_forwarded:
            self._count_forwarded_samples()
        # Through CAN the command frame may trail the /damper/command that acknowledged the
        # period by one executor cycle: poll the bus briefly then, not every 50 ms.
        self._can_poll = self.create_timer(0.001, self._answered)
        self._can_poll.cancel()
        self._publisher = SamplePublisher(self, sample_sink)
        self._truth_pub = self.create_publisher(SimTruth, '/sim/truth', 10)
        self._clock_pub = self.create_publisher(Clock, '/clock', 10)
        self.create_subscription(DamperCommand, '/damper/command', self._on_command,
                                 QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self.create_subscription(ControllerStatus, '/controller/status', self._on_status, 10)
        if self.lockstep:
            # Wall-clock watchdog: starts the run and covers a controller that never answers.
            self._watchdog = self.create_timer(0.05, self._on_watchdog)
        else:
            self._realtime_timer = self.create_timer(self.step_period, self._on_realtime_tick)
        self.get_logger().info(
            f'sim: machine {p["machine"]}, scenario {p["scenario"]}, seed {p["seed"]}, '
            f'{self.duration:.1f} s, {"lock-step" if self.lockstep else "real time"}, '
            f'step {self.step_period * 1e3:.0f} ms')

    def _declare_parameters(self) -> dict[str, Any]:
        specs: Sequence[tuple[str, Any, ParameterDescriptor]] = (
            ('machine', '30m', _descriptor(
                'machine: 30m (10 Hz GPS, the test machine), 30m_imu (100 Hz IMU), 36m, or a '
                'machine YAML path')),
            ('scenario', 'wing_raise', _descriptor(
                'scenario name: wing_raise, sine_<A>deg_<P>s, step_5deg, release_5deg, ramp, '
                'terrain_mild|medium|aggressive, drive_file:<path>')),
            ('seed', 0, _descriptor('noise and terrain seed', low=0, high=2**31 - 1, integer=True)),
            ('duration', 0.0, _descriptor('s of sim time to run; 0 = the scenario default',
                                          low=0.0, high=86400.0)),
            ('step_period', 0.02, _descriptor(
                's per lock-step period; match the controller period (1/control_rate)',
                low=0.001, high=1.0)),
            ('realtime', False, _descriptor('run against the wall clock instead of lock-step')),
            ('command_timeout', 2.0, _descriptor(
                's of wall time lock-step waits for a command before applying 0 A',
                low=0.01, high=60.0)),
        )
        values: dict[str, Any] = {}
        for name, default, descriptor in specs:
            try:
                values[name] = self.declare_parameter(name, default, descriptor).value
            except (InvalidParameterValueException, InvalidParameterTypeException) as error:
                allowed = _allowed(descriptor, default)
                raise SimError(f'parameter {name!r}: {error} '
                               f'(allowed: {allowed})') from None
        return values

    def start(self) -> None:
        """Begin the run (with autostart=False; real time starts with the node)."""
        if self._started:
            return
        self._started = True
        if self.lockstep:
            self._advance_one_period()

    def graph_ready(self, subscribers: int) -> bool:
        """Each sensor topic has `subscribers` subscriptions (direct) and a command publisher."""
        counts = self._publisher.subscriber_counts()
        if any(count < subscribers for count in counts):
            return False
        return self.count_publishers('/damper/command') >= 1

    def _count_forwarded_samples(self) -> None:
        from boom_roll_msgs.msg import BoomHeights, BoomState, ChassisState

        for msg_type, topic in ((ChassisState, '/chassis/state'), (BoomState, '/boom/state'),
                                (BoomHeights, '/boom/heights')):
            self.create_subscription(msg_type, topic, self._on_forwarded, 1000)

    def _on_forwarded(self, _msg: Any) -> None:
        self._forwarded += 1
        if self._pending_clock is not None and self._forwarded >= self._publisher.published:
            self._publish_clock(self._pending_clock)

    # -- lock-step -----------------------------------------------------------------------
    def _on_command(self, msg: DamperCommand) -> None:
        current = _command_current(msg)
        if current is None:
            self.get_logger().warning('sim: /damper/command with a non-finite current: 0 A',
                                      throttle_duration_sec=5.0)
            current = PASSIVE_CURRENT_A
        if not self.lockstep:
            if self._command_source is None:
                self._current = current
            return
        if self._awaiting_stamp is None or _stamp(msg) + 1e-9 < self._awaiting_stamp:
            return
        if self.count_publishers('/controller/status') == 0:
            # A controller without our status topic: its command is the answer.
            self._answer_current = current
            self._answered()

    def _on_status(self, msg: ControllerStatus) -> None:
        # The answer to a period is the first status stamped >= t_k that has consumed every
        # sample published so far: the controller may publish at once when a sample changes
        # its command, before the rest of the period's samples are in. The status carries the
        # current itself, so no ordering between /damper/command and the status matters.
        if (not self.lockstep or self._awaiting_stamp is None
                or _stamp(msg) + 1e-9 < self._awaiting_stamp
                or msg.messages_received < self._publisher.published):
            return
        current = float(msg.current)
        self._answer_current = current if math.isfinite(current) else PASSIVE_CURRENT_A
        self._answered()

    def _answered(self) -> None:
        current = self._answer_current
        if self._command_source is not None:
            # Through CAN: the command frame the bridge sent is the one that counts.
            current = self._command_source(self._answer_current)
            if current is None:
                if not self._pending_can:
                    self._pending_can = True
                    self._can_poll.reset()
                return
        self._next_period(PASSIVE_CURRENT_A if current is None else current)

    def _next_period(self, current: float) -> None:
        self._can_poll.cancel()
        self._pending_can = False
        self._current = current
        self._awaiting_stamp = None
        self._answer_current = None
        self._advance_one_period()

    def _on_watchdog(self) -> None:
        if self.finished:
            return
        now = time.monotonic()
        controller_present = self.count_publishers('/damper/command') > 0
        if self._awaiting_stamp is None:
            # Standalone (`ros2 run`): start once a controller is there, or alone after the
            # timeout; the bench starts the run itself once the whole graph is connected.
            if self._autostart and not self._started and (controller_present or now - self._created
                                      > self.command_timeout):
                self.start()
            return
        if not controller_present or now - self._waiting_since > self.command_timeout:
            self._missing_commands += 1
            self.get_logger().warning(
                f'sim: no /damper/command for t={self._awaiting_stamp:.3f} s '
                + ('(no controller on the graph)' if not controller_present else
                   f'within {self.command_timeout:.2f} s') + ': 0 A',
                throttle_duration_sec=5.0)
            self._next_period(PASSIVE_CURRENT_A)

    def _publisher_flush(self) -> None:
        if not self._publisher.flush(self.command_timeout):
            self.get_logger().warning('sim: sensor samples not acknowledged by every subscriber '
                                      f'within {self.command_timeout:.2f} s',
                                      throttle_duration_sec=5.0)

    def _on_realtime_tick(self) -> None:
        if self._started or self._autostart:
            self._advance_one_period()

    # -- plant ---------------------------------------------------------------------------
    def _advance_one_period(self) -> None:
        if self.finished:
            return
        t_end = round((self.sim.t + self.step_period) / self.step_period) * self.step_period
        for sample in self.sim.advance(t_end, self._current):
            self._publisher.publish(sample)
        self._truth_pub.publish(truth_message(self.sim.truth(), t_end))
        if self.lockstep:
            self._awaiting_stamp = t_end
            self._waiting_since = time.monotonic()
        if self._count_forwarded and self._forwarded < self._publisher.published:
            self._pending_clock = t_end  # /clock once the bridge has forwarded the samples
        else:
            self._publish_clock(t_end)

    def _publish_clock(self, t_end: float) -> None:
        self._pending_clock = None
        if self.lockstep:
            # Sensor topics and /clock are separate DDS topics with no order between them:
            # the samples must sit in every subscriber's queue before time moves on, so the
            # controller's tick at t_k sees all samples stamped <= t_k.
            self._flush_samples()
        self._clock_pub.publish(Clock(clock=stamp_to_msg(t_end)))
        if t_end >= self.duration - 1e-9:
            self.finished = True
            self._awaiting_stamp = None
            self.get_logger().info(
                f'sim: finished at t={t_end:.2f} s ({self._missing_commands} missing commands)')


def _allowed(descriptor: ParameterDescriptor, default: Any) -> str:
    for ranges in (descriptor.floating_point_range, descriptor.integer_range):
        if ranges:
            return f'a {type(default).__name__} in [{ranges[0].from_value}, {ranges[0].to_value}]'
    return f'a {type(default).__name__}'


def _command_current(msg: DamperCommand) -> Optional[float]:
    currents = [float(c) for c in msg.currents]
    if not currents or not all(math.isfinite(c) for c in currents):
        return None
    # The plant's damper table is for all four dampers at one current: use their mean.
    return sum(currents) / len(currents)


def _stamp(msg: Any) -> float:
    return header_seconds(msg)


def main(args: Optional[list[str]] = None) -> int:
    argv = sys.argv if args is None else args
    if '--help' in argv or '-h' in argv:
        print('usage: ros2 run boom_roll_sim sim [--ros-args -p scenario:=NAME -p seed:=N '
              '-p duration:=S -p realtime:=true|false -p machine:=30m|30m_imu|36m ...]\n\n'
              'The 2D boom roll simulator node. Publishes /chassis/state, /boom/state, '
              '/boom/heights, /sim/truth, /clock; subscribes /damper/command.')
        return 0
    return run_node('sim', argv, SimNode, (SimError,), done=lambda node: node.finished)


if __name__ == '__main__':
    sys.exit(main())
