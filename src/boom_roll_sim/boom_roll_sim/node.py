"""The `sim` node: the plant on the ROS graph, publishing exactly what the CAN bridge would.

Publishes /chassis/state, /boom/state, /boom/heights at the sensor rates (stamps = arrival
time, latency inside the values, as on the bus), /sim/truth and /clock; takes the damper
current from /damper/command. Two ways to run:

* lock-step (default): per control period the sim integrates to t_k, publishes the samples
  due in (t_{k-1}, t_k], then /clock = t_k, and integrates further only once the controller
  has answered for t_k (boom_roll_common.lockstep). A run gives the same numbers whatever the
  machine's load.
* real time (`realtime:=true`): a wall-clock timer advances the plant; the latest command
  applies.

A missing command (no controller answering within `command_timeout` of wall time) or a NaN
current means 0 A, the MR damper's passive state, and is logged.
"""
from __future__ import annotations

import math
import sys
import time
from typing import Any

from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from boom_roll_common.lockstep import LockstepDriver
from boom_roll_common.lockstep_node import LockstepEdge
from boom_roll_common.node_params import declare_table, refuse_undeclared
from boom_roll_common.param_specs import ParamSpec, ParamSpecError
from boom_roll_common.program import run_node
from boom_roll_common.stamps import ns_to_seconds, seconds_to_ns, stamp_ns
from boom_roll_msgs.msg import DamperCommand, SimTruth
from boom_roll_sim.errors import SimError
from boom_roll_sim.machine import load_machine
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.sim_publishing import SampleTransport, TopicTransport, truth_message
from boom_roll_sim.simulation import Simulation

PASSIVE_CURRENT_A = 0.0


def _ro(name: str, type_: type, default: Any, description: str, lo: float | None = None,
        hi: float | None = None, unit: str = '') -> ParamSpec:
    return ParamSpec(name, type_, default, lo, hi, unit, description, read_only=True)


PARAMETERS: tuple[ParamSpec, ...] = (
    _ro('machine', str, '30m', 'machine: 30m (10 Hz GPS, the test machine), 30m_imu (100 Hz '
        'IMU), 36m, or a machine YAML path'),
    _ro('scenario', str, 'wing_raise', 'scenario name: wing_raise, sine_<A>deg_<P>s, step_5deg, '
        'release_5deg, ramp, terrain_mild|medium|aggressive, drive_file:<path>'),
    _ro('seed', int, 0, 'noise and terrain seed', 0, 2**31 - 1),
    _ro('duration', float, 0.0, 'sim time to run; 0.0 = the scenario default', 0.0, 86400.0, 's'),
    _ro('step_period', float, 0.02, 'per lock-step period; match the controller period '
        '(1/control_rate)', 0.001, 1.0, 's'),
    _ro('realtime', bool, False, 'run against the wall clock instead of lock-step'),
    _ro('command_timeout', float, 2.0, 'of wall time lock-step waits for a command before '
        'applying 0 A', 0.01, 60.0, 's'),
)


class SimNode(Node):
    """The simulated sprayer, on the sensor topics (default) or on another `transport`."""

    def __init__(self, *, transport: SampleTransport | None = None, autostart: bool = True,
                 **kwargs: Any) -> None:
        """`transport`: where the samples go and the current comes from (bench --through-can:
        boom_roll_bridge.damper_ecu.CanTransport); `autostart=False`: wait for start() (the
        bench first connects the graph)."""
        super().__init__('sim', **kwargs)
        try:
            p = self._declare_parameters()
            machine = load_machine(p['machine'])
            scenario = load_scenario(p['scenario'], machine)
            self.sim = Simulation(machine, scenario, seed=p['seed'])
        except (SimError, OSError, ValueError) as error:
            # The caller gets no node: its rcl node is destroyed here, while the context is
            # up, not whenever the exception's traceback (which holds it) is collected.
            self.destroy_node()
            if isinstance(error, SimError):
                raise
            raise SimError(str(error)) from error
        self.duration = p['duration'] if p['duration'] > 0 else float(scenario.duration)
        self.metric_window = (float(scenario.metric_window[0]),
                              min(float(scenario.metric_window[1]), self.duration))
        self.step_period = p['step_period']
        self.command_timeout = p['command_timeout']
        self.lockstep = not p['realtime']
        self.finished = False
        self.transport: SampleTransport = transport if transport is not None else TopicTransport(self)
        period_ns = seconds_to_ns(self.step_period)
        self.driver = LockstepDriver(period_ns, round(self.sim.t / self.step_period) * period_ns,
                                     seconds_to_ns(self.duration), self.command_timeout)
        self._current = PASSIVE_CURRENT_A
        self._started = False
        self._autostart = autostart
        self._created = time.monotonic()
        self._clock_due: int | None = None  # a tick whose /clock waits for the transport
        self._answer: float | None = None  # an answer whose current the transport lacks yet
        self._truth_pub = self.create_publisher(SimTruth, 'sim/truth', 10)
        self._edge = LockstepEdge(self, self.driver, published=lambda: self.transport.published,
                                  on_answer=self._take_answer, on_miss=self._on_miss,
                                  controller_present=self._controller_present)
        # Through CAN the samples reach the topics, and the command frame the bus, an executor
        # cycle or two after the sim handed them over: look again every 1 ms then.
        self._poll = self.create_timer(0.001, self._on_poll)
        self._poll.cancel()
        self.create_subscription(DamperCommand, 'damper/command', self._on_command,
                                 QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        if not self.lockstep:
            self.create_timer(self.step_period, self._on_realtime_tick)
        elif autostart:
            # Standalone (`ros2 run`): start once a controller is there, or alone after the
            # timeout; the bench starts the run itself once the whole graph is connected.
            self._start_timer = self.create_timer(0.05, self._on_start_timer)
        self.get_logger().info(
            f'sim: machine {p["machine"]}, scenario {p["scenario"]}, seed {p["seed"]}, '
            f'{self.duration:.1f} s, {"lock-step" if self.lockstep else "real time"}, '
            f'step {self.step_period * 1e3:.0f} ms')

    def _declare_parameters(self) -> dict[str, Any]:
        """The table's values; SimError names a bad one, or one the sim does not declare
        (checked before any publisher exists: a refused node leaves nothing in the graph)."""
        try:
            values = declare_table(self, PARAMETERS)
            refuse_undeclared(self)
        except ParamSpecError as error:
            raise SimError(str(error)) from None
        return values

    def outcome(self) -> tuple[int, str]:
        """The run's exit code and, for 1, what was lost: 0 when it ran the whole duration
        with every tick answered; 1 when commands were missing (0 A applied instead) or it
        stopped before the end."""
        t = float(self.sim.t)
        lost = []
        if not self.finished:
            lost.append(f'stopped at t={t:.2f} of {self.duration:.2f} s')
        if self.driver.misses:
            lost.append(f'{self.driver.misses} missing commands (0 A applied for them)')
        return (1, '; '.join(lost)) if lost else (0, '')

    def start(self) -> None:
        """Begin the run (with autostart=False; real time starts with the node)."""
        if self._started:
            return
        self._started = True
        if self.lockstep:
            self._advance_one_period()

    def graph_ready(self, subscribers: int) -> bool:
        """Each sensor topic has `subscribers` subscriptions and there is a command publisher."""
        if any(pub.get_subscription_count() < subscribers
               for pub in self.transport.acked_publishers):
            return False
        return self._controller_present()

    def _controller_present(self) -> bool:
        return self.count_publishers('damper/command') > 0

    def _on_start_timer(self) -> None:
        if not self._started and (self._controller_present()
                                  or time.monotonic() - self._created > self.command_timeout):
            self.start()
        if self._started:
            self._start_timer.cancel()

    # -- lock-step -----------------------------------------------------------------------
    def _on_command(self, msg: DamperCommand) -> None:
        current = _command_current(msg)
        if current is None:
            self.get_logger().warning('sim: /damper/command with a non-finite current: 0 A',
                                      throttle_duration_sec=5.0)
            current = PASSIVE_CURRENT_A
        if not self.lockstep:
            applied = self.transport.command(current)
            if applied is not None:
                self._current = applied
            return
        if (self.driver.answers(stamp_ns(msg.header.stamp), 0, 0)
                and self.count_publishers('controller/status') == 0):
            # A controller without our status topic: its command is the answer.
            self._take_answer(current)

    def _take_answer(self, answer: float) -> None:
        current = self.transport.command(answer)
        if current is None:  # through CAN: the command frame is not on the bus yet
            self._answer = answer
            self._poll.reset()
            return
        self._answer = None
        self._next_period(current)

    def _on_miss(self) -> None:  # the edge has logged it
        self._answer = None
        self._next_period(PASSIVE_CURRENT_A)

    def _on_poll(self) -> None:
        if self._clock_due is not None and self.transport.delivered():
            self._publish_clock(self._clock_due)
        if self._answer is not None:
            if self.driver.awaiting_ns is None:  # the tick timed out meanwhile
                self._answer = None
            else:
                self._take_answer(self._answer)
        if self._clock_due is None and self._answer is None:
            self._poll.cancel()

    def _next_period(self, current: float) -> None:
        self._current = current
        self._advance_one_period()

    def _on_realtime_tick(self) -> None:
        if self._started or self._autostart:
            self._advance_one_period()

    # -- plant ---------------------------------------------------------------------------
    def _advance_one_period(self) -> None:
        if self.finished:
            return
        t_ns = self.driver.advance()
        if not self.lockstep:
            self.driver.stop_waiting()
        t_end = ns_to_seconds(t_ns)
        for sample in self.sim.advance(t_end, self._current):
            self.transport.publish(sample)
        self._truth_pub.publish(truth_message(self.sim.truth(), t_end))
        if self.transport.delivered():
            self._publish_clock(t_ns)
        else:
            self._clock_due = t_ns  # /clock once the bridge has republished the samples
            self._poll.reset()

    def _publish_clock(self, t_ns: int) -> None:
        self._clock_due = None
        # In lock-step the samples must sit in every subscriber's queue before time moves on,
        # so the controller's tick at t_k sees all samples stamped <= t_k.
        self._edge.publish_clock(t_ns, self.transport.acked_publishers if self.lockstep else ())
        if self.driver.finished:
            self._edge.finish()
            self.finished = True
            self.driver.stop_waiting()
            self.get_logger().info(f'sim: finished at t={ns_to_seconds(t_ns):.2f} s '
                                   f'({self.driver.misses} missing commands)')


def _command_current(msg: DamperCommand) -> float | None:
    currents = [float(c) for c in msg.currents]
    if not currents or not all(math.isfinite(c) for c in currents):
        return None
    # The plant's damper table is for all four dampers at one current: use their mean.
    return sum(currents) / len(currents)


def main(args: list[str] | None = None) -> int:
    argv = sys.argv if args is None else args
    if '--help' in argv or '-h' in argv:
        print('usage: ros2 run boom_roll_sim sim [--ros-args -p scenario:=NAME -p seed:=N '
              '-p duration:=S -p realtime:=true|false -p machine:=30m|30m_imu|36m ...]\n\n'
              'The 2D boom roll simulator node. Publishes /chassis/state, /boom/state, '
              '/boom/heights, /sim/truth, /clock; subscribes /damper/command. Exit 0: the '
              'whole duration ran with every tick answered; 1: ticks without a command (0 A '
              'applied) or stopped early; 2: refused. Parameters:\n'
              + '\n'.join(spec.help_line() for spec in PARAMETERS))
        return 0
    return run_node('sim', argv, SimNode, (SimError,), done=lambda node: node.finished,
                    outcome=lambda node: node.outcome())


if __name__ == '__main__':
    sys.exit(main())
