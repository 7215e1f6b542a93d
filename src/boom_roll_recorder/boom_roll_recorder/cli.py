"""The ``record`` program: argv -> RecorderConfig -> a RecorderNode spun until a stop signal."""
from __future__ import annotations

import argparse
import sys
import time
from datetime import datetime
from pathlib import Path

import rclpy
from rclpy.exceptions import InvalidTopicNameException
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from rclpy.validate_topic_name import validate_topic_name

from boom_roll_common.cli_args import int_in, non_negative_float, positive_float
from boom_roll_common.program import ROS_ARGS_ERRORS, spin_once, stop_on_signals
from boom_roll_recorder.errors import BagOpenError, RecordingError
from boom_roll_recorder.node import RecorderConfig, RecorderNode, StampSource
from boom_roll_recorder.recover import recover_bag
from boom_roll_recorder.writer import DEFAULT_MIN_FREE_BYTES, StorageFormat, check_bag_path


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='record',
        description='Record topics of a running ROS 2 graph into a rosbag2 bag '
        '(MCAP by default). All topics unless some are named. Stop with Ctrl-C or SIGTERM: '
        'the bag is then closed and complete.',
    )
    parser.add_argument('topics', nargs='*', type=_topic_name, metavar='TOPIC',
                        help='topics to record (default: all)')
    parser.add_argument(
        '-o', '--output', type=Path, metavar='DIR',
        help='bag directory to create (default: rosbag2_YYYY_MM_DD-HH_MM_SS)',
    )
    parser.add_argument(
        '-s', '--storage', choices=[s.value for s in StorageFormat], default='mcap',
        help='storage format (default: mcap)',
    )
    parser.add_argument('-x', '--exclude', metavar='REGEX', help='skip topics matching REGEX')
    parser.add_argument(
        '--include-system-topics', action='store_true',
        help='also record /parameter_events (/rosout is recorded by default, as by ros2 bag record -a)',
    )
    parser.add_argument(
        '--include-hidden-topics', action='store_true', help="also record topics with a '_' part"
    )
    parser.add_argument(
        '--max-duration', type=positive_float, metavar='S',
        help='stop after S seconds (wall clock), > 0'
    )
    parser.add_argument(
        '--stamp', choices=[s.value for s in StampSource], default='receive',
        help='log time: receive (node clock, default) or header (header.stamp where present)',
    )
    parser.add_argument('--use-sim-time', action='store_true', help='node clock follows /clock')
    parser.add_argument(
        '--qos-depth', type=int_in(1, 100_000), default=RecorderConfig.qos_depth, metavar='N',
        help=f'subscription queue depth per topic (default {RecorderConfig.qos_depth})',
    )
    parser.add_argument(
        '--no-fsync', action='store_true',
        help='do not fsync at checkpoints (survives a crash, not a power cut)',
    )
    parser.add_argument(
        '--min-free-mb', type=non_negative_float, default=DEFAULT_MIN_FREE_BYTES / 2**20,
        metavar='MB',
        help='refuse to start, or close the bag, below this free space (default %(default)g)',
    )
    parser.add_argument(
        '--recover', type=Path, metavar='BAG',
        help='repair a bag whose recorder died mid-checkpoint, then exit',
    )
    return parser


def _topic_name(text: str) -> str:
    """argparse type of TOPIC: a valid ROS topic name (relative ones are resolved by the node)."""
    try:
        validate_topic_name(text)
    except InvalidTopicNameException as err:
        reason = str(err).splitlines()[0]
        raise argparse.ArgumentTypeError(f'{text!r}: not a ROS topic name ({reason})') from None
    return text


def _config_from_args(ns: argparse.Namespace) -> RecorderConfig:
    output = ns.output or Path(datetime.now().strftime('rosbag2_%Y_%m_%d-%H_%M_%S'))
    return RecorderConfig(
        output=output,
        storage=StorageFormat(ns.storage),
        topics=tuple(ns.topics),
        exclude=ns.exclude,
        include_system_topics=ns.include_system_topics,
        include_hidden_topics=ns.include_hidden_topics,
        qos_depth=ns.qos_depth,
        stamp=StampSource(ns.stamp),
        fsync=not ns.no_fsync,
        min_free_bytes=int(ns.min_free_mb * 2**20),
    )


def main(args: list[str] | None = None) -> int:
    argv = sys.argv if args is None else ['record', *args]
    parser = build_parser()
    ns = parser.parse_args(remove_ros_args(argv)[1:])
    if ns.recover is not None:
        if not ns.recover.exists():
            print(f'record: --recover {ns.recover}: no such bag', file=sys.stderr)
            return 2
        try:
            count = recover_bag(ns.recover)
        except RecordingError as err:  # it tried and could not: the bag stays as it was
            print(f'record: {err}', file=sys.stderr)
            return 1
        print(f'{ns.recover}: {count} messages')
        return 0
    try:
        config = _config_from_args(ns)
        check_bag_path(config.output, config.min_free_bytes)
    except BagOpenError as err:  # a refusal to start, as everywhere: exit 2
        print(f'record: {err}', file=sys.stderr)
        return 2
    except ValueError as err:
        parser.error(str(err))

    with stop_on_signals():
        return _run(argv, config, ns)


def _run(argv: list[str], config: RecorderConfig, ns: argparse.Namespace) -> int:
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except ROS_ARGS_ERRORS as err:  # rcl's own parse of --ros-args
        print(f'record: cannot start ROS: {str(err).splitlines()[0]}', file=sys.stderr)
        return 2
    node: RecorderNode | None = None
    executor = SingleThreadedExecutor()
    code = 0
    try:
        overrides = [Parameter('use_sim_time', value=True)] if ns.use_sim_time else []
        try:
            node = RecorderNode(config, parameter_overrides=overrides)
        except BagOpenError as err:  # checked above; the disk can fill in between
            print(f'record: {err}', file=sys.stderr)
            return 2
        executor.add_node(node)
        deadline = None if ns.max_duration is None else time.monotonic() + ns.max_duration
        while node.error is None:
            if deadline is not None and time.monotonic() >= deadline:
                break
            if not spin_once(executor, node.context):
                break
    except RecordingError as err:
        print(f'record: {err}', file=sys.stderr)
        code = 1
    finally:
        if node is not None:
            try:
                node.destroy_node()
            except RecordingError as err:
                print(f'record: {err}', file=sys.stderr)
            if node.error is not None:
                print(f'record: {node.error}', file=sys.stderr)
                code = 1
            stats = node.stats
            print(
                f'record: {config.output}: {stats.durable} messages on '
                f'{len(node.recorded_topics)} topics',
                file=sys.stderr,
            )
        executor.shutdown()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
