"""`replay LOG`: a CAN log (or a bag's can/rx) through the bridge's codec and the controller core
without DDS, with the result of `vehicle --replay LOG --replay-rate 0` and the same bag topics,
at the core's speed (offline_replay). Prints the run's summary as vehicle does; exit 0 all of
the log replayed and recorded, 1 a line or frame of the log lost or no usable frame, 2 bad input.
"""
from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from boom_roll_bridge.errors import BridgeError
from boom_roll_bringup.offline_replay import OfflineReplay, OfflineReplayConfig, OfflineReplayResult
from boom_roll_bringup.run_summary import recording_line
from boom_roll_common.config_files import config_file
from boom_roll_common.stamps import ns_to_seconds
from boom_roll_controller.errors import ControllerError
from boom_roll_recorder.errors import RecordingError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='replay', description='A CAN log through the bridge codec and the controller core, '
        'without DDS: the result and bag of `vehicle --replay LOG --replay-rate 0`, faster.')
    parser.add_argument('log', type=Path, metavar='LOG',
                        help='CAN log (.asc .blf .log .trc) or a rosbag2 bag with can/rx frames')
    parser.add_argument('--params', type=Path,
                        help='controller params YAML (default: the production constant preset)')
    parser.add_argument('--set', dest='overrides', action='append', default=[],
                        metavar='NAME=VALUE', help='a controller parameter (repeatable)')
    parser.add_argument('--bridge-config', type=Path,
                        help='bridge mapping YAML (default: share/boom_roll_bridge/config/bridge.yaml)')
    parser.add_argument('--bag', type=Path, help='write the run to this bag directory')
    parser.add_argument('--storage', default='mcap', choices=('mcap', 'sqlite3'))
    parser.add_argument('--no-raw-frames', dest='raw_frames', action='store_false',
                        help='keep can/rx out of the bag')
    return parser


def _controller_params(opts: argparse.Namespace) -> Any:
    """The preset (--params, or the production constant one) under the --set values."""
    from boom_roll_controller.params import check_value, load_params_file, parse_assignments

    path = opts.params or config_file('boom_roll_controller', 'controller_constant.yaml')
    overrides = parse_assignments(opts.overrides)
    for name, value in overrides.items():  # a range error names --set, not the preset file
        check_value(name, value, '--set')
    return load_params_file(path, overrides)


def main(args: Sequence[str] | None = None) -> int:
    opts = build_parser().parse_args(list(sys.argv[1:] if args is None else args))
    try:
        config = OfflineReplayConfig(log=opts.log, params=_controller_params(opts),
                                     bridge_config=opts.bridge_config, bag=opts.bag,
                                     storage=opts.storage, raw_frames=opts.raw_frames)
        result = OfflineReplay(config).run()
    except (BridgeError, ControllerError, RecordingError) as error:  # ReplayError: a BridgeError
        print(f'replay: refusing to start: {error}', file=sys.stderr)
        return 2
    return _summarize(result, opts.bag)


def _summarize(result: OfflineReplayResult, bag: Path | None) -> int:
    s = result.codec.stats
    text = result.report.summary(s.decoded, s.unknown_id, s.wrong_length + s.undecodable)
    ok = s.decoded > 0 and not result.report.lost
    print(f'replay: {text}' + ('' if s.decoded else '; no usable frame in the log'),
          file=sys.stdout if ok else sys.stderr)
    print(f'replay: {result.failsafe.summary()}')
    speed = ''
    if result.first_ns is not None and result.last_ns is not None and result.wall_seconds > 0:
        span = ns_to_seconds(result.last_ns - result.first_ns + seconds_period(result))
        speed = f' ({span:.1f} s of log in {result.wall_seconds:.2f} s wall, ' \
                f'{span / result.wall_seconds:.0f}x real time)'
    print(f'replay: lock-step: {result.ticks} ticks{speed}')
    if bag is not None and result.first_ns is not None and result.last_ns is not None:
        line = recording_line(bag, ns_to_seconds(result.first_ns), ns_to_seconds(result.last_ns),
                              None, None)
        print(f'replay: {line}')
    return 0 if ok else 1


def seconds_period(result: OfflineReplayResult) -> int:
    """The first tick is one period after the log's first frame (ns)."""
    if result.ticks < 2 or result.first_ns is None or result.last_ns is None:
        return 0
    return (result.last_ns - result.first_ns) // (result.ticks - 1)


if __name__ == '__main__':
    sys.exit(main())
