"""`vehicle`: CAN bridge + controller (+ recorder) in one process, on one executor.

What runs on the vehicle computer (`ros2 run boom_roll_bridge vehicle`). With
`--replay FILE` a CAN log (or a bag's raw frames, can/rx) stands in for the bus: the frames' own timestamps become the
graph's clock (/clock, use_sim_time), so the controller judges staleness and timing on the
recorded time line exactly as it did live, at recorded speed or as fast as possible, and the
program ends when the log does. SIGINT and SIGTERM stop it cleanly; the bag is closed.
At the end it prints the share of the run spent in fail-safe and why, and how much of the
run the bag holds: exit 1 when the recorder stopped early (disk reserve, write failure).
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from boom_roll_bridge.errors import BridgeError
from boom_roll_bringup.graph_runner import running_graph
from boom_roll_bringup.publish_counts import PublishCounts
from boom_roll_bringup.replay_end import Consumer, end_replay
from boom_roll_bringup.ros_args import (
    Composition,
    RosArgs,
    RosArgsError,
    known_names,
    parse_ros_args,
    resolve,
    split_argv,
)
from boom_roll_bringup.run_summary import ReplayCut, StatusListener, bag_end_seconds, recording_line
from boom_roll_common.cli_args import regular_file
from boom_roll_common.config_files import config_file
from boom_roll_common.graph_guard import LockstepConflict
from boom_roll_common.guard import contained
from boom_roll_common.lockstep import LockstepDriver
from boom_roll_common.lockstep_node import LockstepEdge
from boom_roll_common.program import Interrupted, spin_once, spin_or_raise, stop_on_signals
from boom_roll_common.stamps import ns_to_seconds, seconds_to_ns, stamp_ns
from boom_roll_controller.errors import ControllerError
from boom_roll_controller.ros_conversions import params_to_ros
from boom_roll_msgs.msg import BoomHeights, BoomState, ChassisState
from boom_roll_recorder.errors import RecordingError
from boom_roll_sim.errors import SimError

# Relative: a namespace (--ros-args -r __ns:=/sprayer1) moves them with the nodes.
SENSOR_TOPICS = ('chassis/state', 'boom/state', 'boom/heights')


MAX_REPLAY_RATE = 1000.0  # the bridge's replay_rate parameter range


def replay_rate(text: str) -> float:
    """argparse type of --replay-rate: a finite number in [0, MAX_REPLAY_RATE]."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0.0 <= value <= MAX_REPLAY_RATE:  # also refuses nan
        raise argparse.ArgumentTypeError(
            f'{text!r}: allowed a number in [0, {MAX_REPLAY_RATE:g}] (1 recorded timing, 0 as fast as possible)')
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='vehicle', description='CAN bridge + boom roll controller (+ rosbag2 recorder) '
        'in one process: the program for the vehicle computer.',
        epilog='ROS arguments: --ros-args [-r __ns:=/NS] [-r NODE:__node:=NAME] [--params-file FILE] '
        '[-p NAME:=VALUE] [--log-level ...]. A namespace moves every node and topic (and the '
        'summary); a params file\'s entries reach the nodes they name (/**/controller, /**/bridge); '
        '-p reaches every node that has the parameter. The controller\'s parameters: the preset '
        '(--params, default constant), then --ros-args, then --set; the bridge\'s: --ros-args, '
        'then the options above. What cannot be applied (a parameter no node has, one vehicle '
        'sets itself, one name for all nodes) is refused.')
    parser.add_argument('--params', type=regular_file,
                        help='controller params YAML (default: the production constant preset '
                        'share/boom_roll_controller/config/controller_constant.yaml)')
    parser.add_argument('--set', dest='overrides', action='append', default=[],
                        metavar='NAME=VALUE', help='a controller parameter (repeatable)')
    parser.add_argument('--bridge-config', type=regular_file,
                        help='bridge mapping YAML (default: share/boom_roll_bridge/config/bridge.yaml)')
    parser.add_argument('--interface', help='python-can interface (default: the mapping file\'s)')
    parser.add_argument('--channel', help='CAN channel, e.g. can0 (default: the mapping file\'s)')
    parser.add_argument('--replay', type=Path, metavar='FILE',
                        help='feed a CAN log (.asc .blf .log .trc) or the raw frames (can/rx) of '
                        'a rosbag2 bag (directory, .mcap, .db3) instead of a live bus')
    parser.add_argument('--replay-rate', type=replay_rate, default=1.0,
                        help='1.0 recorded timing (default), 2.0 twice as fast, 0 as fast as possible '
                        f'(0 to {MAX_REPLAY_RATE:g})')
    parser.add_argument('--machine', help='30m, 30m_imu, 36m or a machine YAML: the geometry of the '
                        'frames on /tf_static and robot_description (default 30m)')
    parser.add_argument('--bag', type=Path, help='record every topic to this bag directory')
    parser.add_argument('--storage', default='mcap', choices=('mcap', 'sqlite3'))
    parser.add_argument('--log-file', type=Path,
                        help='also write all CAN traffic to this log file (.asc .blf .log .trc)')
    parser.add_argument('--managed', action='store_true',
                        help='leave the bridge and the controller unconfigured with their lifecycle '
                        'services up (<node>/change_state, get_state, ...) for an external lifecycle '
                        'manager: configure and activate the bridge, then the controller; a stop still '
                        'deactivates them (0 A). Not with --replay')
    parser.add_argument('--no-raw-frames', dest='raw_frames', action='store_false',
                        help='do not publish (so not record) the raw CAN frames on can/rx, can/tx '
                        '(default: publish them, so a bag replays with --replay like a CAN log)')
    return parser


def main(args: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if args is None else args)
    try:
        user_args, ros_tokens = split_argv(argv, 'vehicle')
    except RosArgsError as error:
        print(f'vehicle: refusing to start: {error}', file=sys.stderr)
        return 2
    opts = build_parser().parse_args(user_args)
    if opts.managed and opts.replay is not None:  # a replay's start and end are the program's
        print('vehicle: refusing to start: --managed with --replay: a replay runs its own '
              'lifecycle; --managed is for a live bus', file=sys.stderr)
        return 2
    try:
        ros = parse_ros_args(ros_tokens)
        check_rcl_args(ros)
        opts.ros_nodes, notes = resolve(ros, composition(opts))
        params = _controller_params(opts)
    except (RosArgsError, ControllerError) as error:
        print(f'vehicle: refusing to start: {error}', file=sys.stderr)
        return 2
    for note in notes:
        print(f'vehicle: {note}', file=sys.stderr)
    print(f'vehicle: controller style {params.style!r} from {_params_origin(opts)}')
    with stop_on_signals():
        return _run(opts, params, ros.init_args())


def composition(opts: argparse.Namespace) -> Composition:
    """The nodes of this run, the parameters each takes from --ros-args, and those the program
    sets itself."""
    from boom_roll_bridge.bridge_params import PARAMETERS as BRIDGE_PARAMETERS
    from boom_roll_bringup.tf_broadcaster import PARAMETERS as TF_PARAMETERS
    from boom_roll_controller.node import FRAME_PARAMETERS, PRESET
    from boom_roll_controller.params import ROS_OWN_PARAMETERS, SPECS

    helpers = ['run_summary']
    if opts.replay is not None:
        helpers.append('replay_lockstep' if opts.replay_rate == 0 else 'replay_clock')
    if opts.bag is not None:
        helpers.append('recorder')
    nodes = {'bridge': known_names([*(spec.name for spec in BRIDGE_PARAMETERS), *ROS_OWN_PARAMETERS],
                                   ('j1939.', 'qos_overrides.')),
             'controller': known_names([*SPECS, *FRAME_PARAMETERS, PRESET, *ROS_OWN_PARAMETERS], ('qos_overrides.',)),
             'tf_broadcaster': known_names([*TF_PARAMETERS, *ROS_OWN_PARAMETERS]),
             **{name: known_names(()) for name in helpers}}
    return Composition(nodes, reserved=RESERVED_PARAMETERS)


# What vehicle sets on its nodes itself, and the option to use instead.
RESERVED_PARAMETERS = {
    'use_sim_time': 'true with --replay (the log\'s clock), false live',
    'autostart': 'vehicle configures and activates its nodes; --managed leaves that to a lifecycle manager',
    'replay_file': 'use --replay FILE (the replay needs the program\'s clock and end)',
    'replay_rate': 'use --replay-rate R',
}


def check_rcl_args(ros: RosArgs) -> None:
    """rcl's own verdict on the arguments vehicle passes to rclpy.init (a remap rule rcl cannot
    parse), as a RosArgsError instead of a traceback from rclpy.init."""
    from rclpy.utilities import remove_ros_args

    try:
        remove_ros_args(['vehicle', *ros.init_args()])
    except RuntimeError as error:  # rcl's RCLInvalidROSArgsError, its first line is the verdict
        reason = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise RosArgsError(f'--ros-args {" ".join(ros.rcl_args)}: {reason}') from None


def _run(opts: argparse.Namespace, params: Any, ros_args: list[str]) -> int:
    code = 0
    recorder = summary = lockstep = ending = None
    replay_finished = False
    with running_graph(['vehicle', *ros_args]) as graph:
        context = graph.context
        try:
            from boom_roll_bridge.node import BridgeNode
            from boom_roll_controller.node import ControllerNode

            replaying = opts.replay is not None
            sim_time = [Parameter('use_sim_time', value=True)] if replaying else []
            # Unless --managed, this program is their lifecycle manager: no lifecycle services
            # (nobody else may switch the actuator path, and fewer endpoints to discover).
            bridge = graph.add(BridgeNode(context=context, parameter_overrides=_bridge_parameters(opts),
                                          autostart_replay=False, autostart=False,
                                          enable_communication_interface=opts.managed))
            controller = graph.add(ControllerNode(
                context=context, autostart=False, enable_communication_interface=opts.managed,
                parameter_overrides=[*sim_time, *_controller_overrides(opts, params)]))
            managed = [bridge, controller]  # configured, activated in this order; stopped in reverse
            # the controller's fail-safe command, then the bridge's 0 A frame
            graph.before_stop.append(lambda: stop_managed(managed))
            start_managed(managed, opts.managed)
            summary = graph.add(StatusListener(context=context))  # the fail-safe share for the summary
            frames = graph.add(_frames(opts, context, sim_time))
            consumers = [Consumer('controller', lambda: int(controller.controller.messages_received[0]),
                                  SENSOR_TOPICS),
                         Consumer.of(summary, ('controller/status',)), Consumer.of(frames, ('boom/state',))]
            if replaying and opts.replay_rate == 0:
                lockstep = graph.add(ReplayLockstep(bridge, opts.replay, params.control_period,
                                                    context=context))
            elif replaying:
                consumers.append(Consumer.of(graph.add(ReplayClock(context=context)), SENSOR_TOPICS))
            if opts.bag is not None:
                from boom_roll_recorder.node import RecorderConfig, RecorderNode

                recorder = graph.add(RecorderNode(RecorderConfig(output=opts.bag, storage=opts.storage),
                                                  context=context, parameter_overrides=sim_time))
            # managed: the bridge is configured (and makes its guard condition) later
            executor = graph.start(nodes_may_add_guards=opts.managed)
            if replaying:
                counts = PublishCounts().tap(graph.nodes)
                counts.add(frames.latched_published)
                _wait_until_connected(executor, context, bridge, recorder, lockstep is None)
                counts.mark_start()
                if lockstep is not None:
                    lockstep.start()
                else:
                    bridge.start_replay()
            while spin_once(executor, context):
                done = lockstep.finished if lockstep is not None else bridge.replay_finished
                if replaying and done:
                    ending = end_replay(executor, context, counts, recorder,
                                        [c.resolved(bridge) for c in consumers])
                    code = bridge.finish_replay()  # its summary; 1 lost lines or no usable frame
                    replay_finished = True
                    break
        except (BridgeError, ControllerError, RecordingError, SimError) as error:
            print(f'vehicle: refusing to start: {error}', file=sys.stderr)
            code = 2
        except LockstepConflict as error:  # another graph in this domain: the run would mix
            print(f'vehicle: stopped: {error}', file=sys.stderr)
            code = 2
        except Interrupted:
            pass
    code = _summarize(summary, opts.bag if recorder is not None else None,
                      graph.recorder_error(recorder), code,
                      lockstep.driver if lockstep is not None else None,
                      replay_cut(graph.nodes, opts.replay, replay_finished, code))
    if ending is None:
        return code
    # A recorder that stopped (disk reserve, write error) is already the bag's INCOMPLETE line.
    return ending.account(None if graph.recorder_error(recorder) else opts.bag, recorder, code)


def transition_or_raise(node: Any, transition: str) -> None:
    """Trigger one lifecycle transition of a managed node; raise why it failed (its own error:
    BridgeError, ControllerError) so the program refuses to start in one line."""
    from rclpy.lifecycle import TransitionCallbackReturn

    node.report_transition_errors = False  # the program prints the refusal itself
    if getattr(node, f'trigger_{transition}')() != TransitionCallbackReturn.SUCCESS:
        error = node.transition_error
        if isinstance(error, (BridgeError, ControllerError)):
            raise error
        raise BridgeError(f'{node.get_name()}: {transition} failed' + (f': {error}' if error else ''))


def start_managed(managed: Sequence[Any], external: bool) -> None:
    """Configure then activate the nodes in order; with an external manager (--managed) leave
    them unconfigured, their transitions reported by the nodes themselves."""
    if external:
        names = ', '.join(node.get_fully_qualified_name() for node in managed)
        print(f'vehicle: managed: {names} unconfigured, waiting for a lifecycle manager '
              '(change_state: configure, activate; bridge first)', flush=True)
        return
    for transition in ('configure', 'activate'):
        for node in managed:
            transition_or_raise(node, transition)


def stop_managed(managed: Sequence[Any]) -> None:
    """Deactivate (active ones) then clean up the managed nodes, last started first."""
    for node in reversed(managed):
        for transition, label in (('deactivate', 'active'), ('cleanup', 'inactive')):
            # A stop never raises: the rest still stops.
            with contained(lambda error, t=transition, n=node: print(
                    f'vehicle: {n.get_name()}: {t}: {error}', file=sys.stderr)):
                if node._state_machine.current_state[1] == label:
                    getattr(node, f'trigger_{transition}')()


def _summarize(summary: StatusListener | None, bag: Path | None, recording_error: str | None,
               code: int, driver: LockstepDriver | None = None, cut: ReplayCut | None = None) -> int:
    """The run's fail-safe share, a lock-step replay's ticks and missed answers, a replay
    stopped before its log's end, and how much of the run the bag holds. Exit 1 for any loss:
    a bag that does not hold all of it, ticks without an answer, a replay cut short."""
    if summary is None:
        return code
    print(f'vehicle: {summary.tally.summary()}')
    lost = bool(recording_error)
    if driver is not None:  # a missed answer: that tick may have seen later samples
        print(f'vehicle: lock-step: {driver.ticks} ticks, {driver.misses} without a controller '
              f'answer within {driver.answer_timeout_s:g} s', file=sys.stderr if driver.misses else sys.stdout)
        lost = lost or driver.misses > 0
    if cut is not None:
        print(f'vehicle: INCOMPLETE: {cut.summary()}', file=sys.stderr)
        lost = True
    if bag is not None and summary.first_ns is not None and summary.last_ns is not None:
        end = ns_to_seconds(summary.last_ns)
        until = bag_end_seconds(bag) if recording_error else None
        error = recording_error
        if cut is not None:  # the bag holds the run up to the stop, of the log's whole span
            end, until = max(end, cut.log_end_s), until if recording_error else end
            error = error or 'the replay was interrupted before the end of its log'
        line = recording_line(bag, ns_to_seconds(summary.first_ns), end, error, until)
        print(f'vehicle: {line}', file=sys.stderr if error else sys.stdout)
    elif bag is not None and cut is not None:  # stopped before the controller's first status
        error = recording_error or ('the replay was interrupted before the end of its log, '
                                    "before the controller's first status")
        line = recording_line(bag, cut.log_start_s, cut.log_end_s, error, None)
        print(f'vehicle: {line}', file=sys.stderr)
    elif recording_error is not None:
        print(f'vehicle: bag {bag}: INCOMPLETE: {recording_error}', file=sys.stderr)
    return code or (1 if lost else 0)


def replay_cut(nodes: Sequence[Any], path: Path | None, finished: bool, code: int) -> ReplayCut | None:
    """A replay that a signal stopped before the end of its log (None: no replay, it finished,
    or the program refused to run it)."""
    bridges = [node for node in nodes if hasattr(node, 'replay_summary')]
    if path is None or finished or code == 2 or not bridges:
        return None
    return ReplayCut.of_log(path, bridges[0].replay_summary()[0])


def _controller_params(opts: argparse.Namespace) -> Any:
    """The controller's parameters: the preset (--params, or the constant one), under the values
    --ros-args gives the controller, under --set."""
    from boom_roll_controller.params import SPECS, check_value, load_params_file, parse_assignments

    path = opts.params or config_file('boom_roll_controller', 'controller_constant.yaml')
    given = opts.ros_nodes['controller']
    values = {name: check_value(name, value, given.origins[name])
              for name, value in given.values.items() if name in SPECS}
    overrides = parse_assignments(opts.overrides)
    for name, value in overrides.items():  # a range error names --set, not the preset file
        check_value(name, value, '--set')
    return load_params_file(path, {**values, **overrides})


def _params_origin(opts: argparse.Namespace) -> str:
    """Where the controller's parameters came from, in the order they apply."""
    path = opts.params or config_file('boom_roll_controller', 'controller_constant.yaml')
    origins: dict[str, list[str]] = {}
    for name, origin in opts.ros_nodes['controller'].origins.items():
        origins.setdefault(origin, []).append(name)
    layers = [str(path), *(f'{origin} ({", ".join(names)})' for origin, names in origins.items())]
    if opts.overrides:
        layers.append('--set ' + ' '.join(opts.overrides))
    return ', then '.join(layers)


def _controller_overrides(opts: argparse.Namespace, params: Any) -> list[Any]:
    """The controller node's parameter overrides: its core parameters as resolved, then the
    others --ros-args gives it (frame id, QoS)."""
    from boom_roll_controller.node import PRESET
    from boom_roll_controller.params import SPECS

    extra = opts.ros_nodes['controller'].values
    # the preset's name on the controller's start line, so the bag says which one ran
    preset = [] if PRESET in extra else [Parameter(PRESET, value=_params_origin(opts))]
    return [*params_to_ros(params), *preset,
            *(Parameter(name, value=value) for name, value in extra.items() if name not in SPECS)]


def _bridge_parameters(opts: argparse.Namespace) -> list[Any]:
    """The bridge's parameter overrides: what --ros-args gives it, under vehicle's options."""
    params = [Parameter(name, value=value) for name, value in opts.ros_nodes['bridge'].values.items()]
    for name, value in (('config_file', opts.bridge_config), ('interface', opts.interface),
                        ('channel', opts.channel), ('replay_file', opts.replay),
                        ('log_file', opts.log_file)):
        if value is not None:
            params.append(Parameter(name, value=str(value)))
    if opts.replay is not None:
        params.append(Parameter('replay_rate', value=float(opts.replay_rate)))
    if not opts.raw_frames:
        params.append(Parameter('publish_raw_frames', value=False))
    return params

def _frames(opts: argparse.Namespace, context: Context, sim_time: list[Any]) -> Node:
    """The TF broadcaster of the machine's frames: its --ros-args values under --machine."""
    from boom_roll_bringup.tf_broadcaster import FrameBroadcaster

    given = [Parameter(name, value=value) for name, value in opts.ros_nodes['tf_broadcaster'].values.items()]
    machine = [Parameter('machine', value=opts.machine)] if opts.machine is not None else []
    return FrameBroadcaster(context=context, parameter_overrides=[*sim_time, *given, *machine])


def _wait_until_connected(executor: Any, context: Context, bridge: Any, recorder: Any,
                          clock_listens: bool, timeout_s: float = 20.0) -> None:
    """Before a replay: the controller (and the recorder) hear every sensor topic."""
    wanted = 1 + clock_listens + (recorder is not None)  # controller, replay clock, recorder
    raw = {p.topic_name for p in bridge.raw_frame_publishers}
    topics = [bridge.resolve_topic_name(topic) for topic in SENSOR_TOPICS]  # namespace, remaps
    readers = {topic: wanted + (topic == bridge.resolve_topic_name('boom/state')) for topic in topics}  # + TF
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        heard = all(bridge.count_subscribers(topic) >= n for topic, n in readers.items())
        recorded = recorder is None or {*topics, '/clock', '/tf', '/tf_static', *raw} <= set(recorder.recorded_topics)
        if heard and recorded:
            return
        spin_or_raise(executor, context, 0.05)
    raise BridgeError(f'replay: the graph did not connect within {timeout_s:.0f} s')


class ReplayClock(Node):
    """/clock from the newest sensor stamp the bridge published: the log's own time line."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('replay_clock', **kwargs)
        self._pub = self.create_publisher(Clock, '/clock', 10)
        self._latest = -1
        self.taken = 0  # sensor samples handled
        for msg_type, topic in zip((ChassisState, BoomState, BoomHeights), SENSOR_TOPICS, strict=True):
            self.create_subscription(msg_type, topic, self._on_sample, 100)

    def _on_sample(self, msg: Any) -> None:
        self.taken += 1
        stamp = stamp_ns(msg.header.stamp)
        if stamp > self._latest:
            self._latest = stamp
            self._pub.publish(Clock(clock=msg.header.stamp))


class ReplayLockstep(Node):
    """A log as fast as possible, with the result it gives at recorded timing.

    Per control period of log time: the period's frames go through the bridge, /clock moves
    to the period's end, and the next period starts once the controller's status shows it
    ticked there having consumed every sample (the simulator's lock-step, on a log). The
    periods count in integer ns from the first frame (`driver`: ticks and misses)."""

    def __init__(self, bridge: Any, path: Path, period_s: float, answer_timeout_s: float = 2.0,
                 **kwargs: Any) -> None:
        super().__init__('replay_lockstep', **kwargs)
        self._bridge = bridge
        self._frames = bridge.replay_frames()  # `path`'s frames, counted in the bridge's summary
        self._next: Any = next(self._frames, None)
        origin = seconds_to_ns(self._next.timestamp) if self._next is not None else 0
        self.driver = LockstepDriver(seconds_to_ns(period_s), origin,
                                     answer_timeout_s=answer_timeout_s)
        self.finished = self._next is None
        self._edge = LockstepEdge(self, self.driver, published=lambda: bridge.published,
                                  on_answer=lambda _current: self._advance(),
                                  on_miss=self._advance)

    def start(self) -> None:
        self._advance()

    def _advance(self) -> None:
        self.driver.stop_waiting()
        if self._next is None:
            self._edge.finish()
            self.finished = True
            return
        t_k = self.driver.advance()
        while self._next is not None and seconds_to_ns(self._next.timestamp) <= t_k:
            self._bridge.feed(self._next)
            self._next = next(self._frames, None)
        self._edge.publish_clock(t_k, self._bridge.sensor_publishers)


if __name__ == '__main__':
    sys.exit(main())
