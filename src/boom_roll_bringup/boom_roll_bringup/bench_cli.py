"""`bench`: simulator + controller (+ recorder) in one process, on one executor, on sim time.

Lock-step as fast as the graph goes by default (`--realtime` against the wall clock). With
`--through-can` the loop closes through CAN exactly as on the machine: sim -> frames on a
python-can virtual bus -> bridge -> controller -> bridge -> command frame -> sim.
Prints the study's metrics of the run; `--compare A,B,...` runs one style after the other
on the same scenario and seed and prints them side by side.
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from boom_roll_bringup.bench import (
    DEFAULT_SCENARIO,
    DEFAULT_STYLE,
    ROS_DOMAIN_CHOICES,
    STORAGES,
    BenchConfig,
    BenchConfigError,
    BenchResult,
    run_bench,
)
from boom_roll_bringup.bench_report import print_runs
from boom_roll_bringup.ros_args import Composition, RosArgsError, known_names, parse_ros_args, resolve, split_argv
from boom_roll_common.cli_args import regular_file
from boom_roll_common.domains import AUTO_DOMAINS, MAX_DOMAIN_ID
from boom_roll_common.program import stop_on_signals, stop_requested
from boom_roll_controller.errors import ControllerError
from boom_roll_controller.params import SPECS, STYLES, check_value
from boom_roll_sim.errors import SimError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='bench', description='Run the simulator and the controller in lock-step on sim time '
        'and print the metrics of the run.',
        epilog='ROS arguments: --ros-args [--params-file FILE] [-p NAME:=VALUE] for the controller '
        '(entries keyed /**/controller; over the style preset or --params, under --set). Remaps, '
        'namespaces and other nodes\' parameters are refused: the bench graph runs in a domain of '
        'its own (--ros-domain) and its other nodes are set by the options above.')
    parser.add_argument('--scenario', default=DEFAULT_SCENARIO,
                        help=f'scenario name (default {DEFAULT_SCENARIO}); see sim_batch --list')
    parser.add_argument('--style', default=DEFAULT_STYLE, choices=STYLES,
                        help=f'controller style; picks its preset from config/ (default {DEFAULT_STYLE})')
    parser.add_argument('--compare', metavar='STYLE,STYLE',
                        help='run each of these styles in turn and print them side by side')
    parser.add_argument('--params', type=regular_file,
                        help='controller params YAML, instead of the style preset')
    parser.add_argument('--set', dest='overrides', action='append', default=[],
                        metavar='NAME=VALUE', help='any controller parameter (repeatable)')
    parser.add_argument('--duration', type=float, help='s of sim time (default: the scenario)')
    parser.add_argument('--seed', type=int, default=0, help='noise/terrain seed (default 0)')
    parser.add_argument('--machine', default='30m',
                        help='30m (10 Hz GPS, default), 30m_imu (100 Hz IMU), 36m or a machine YAML')
    parser.add_argument('--bag', type=Path,
                        help='record the run to this bag directory (with --compare: a parent '
                        'directory DIR holding one bag DIR/<DIR name>_<style> per style)')
    parser.add_argument('--storage', default='mcap', choices=STORAGES)
    parser.add_argument('--through-can', action='store_true',
                        help='close the loop through the CAN bridge on a virtual bus')
    parser.add_argument('--realtime', action='store_true', help='run against the wall clock')
    parser.add_argument('--ros-domain', default='auto', type=_ros_domain, metavar='auto|env|ID',
                        help='ROS domain of the graph: auto (default) reserves a free one of its own '
                        f'in {AUTO_DOMAINS.start}-{AUTO_DOMAINS.stop - 1}, so runs started at once never '
                        'mix; env takes ROS_DOMAIN_ID, or an id: each reserved like auto (refused when held)')
    return parser


def _ros_domain(text: str) -> str | int:
    if text in ROS_DOMAIN_CHOICES:
        return text
    if text.isdigit() and int(text) <= MAX_DOMAIN_ID:
        return int(text)
    raise argparse.ArgumentTypeError(f"{text!r}: must be auto, env or a domain id in [0, {MAX_DOMAIN_ID}]")


def configs_from_args(opts: argparse.Namespace) -> list[BenchConfig]:
    """The bench runs the options ask for: one, or one per --compare style (BenchConfigError
    names the field)."""
    styles = [s.strip() for s in opts.compare.split(',')] if opts.compare else [opts.style]
    # The command prints metrics only: its runs keep no series, so an hour's run stays small.
    base = BenchConfig(scenario=opts.scenario, style=styles[0], params_file=opts.params,
                       overrides=tuple(opts.overrides), machine=opts.machine, seed=opts.seed,
                       ros_parameters=getattr(opts, 'ros_parameters', ()),
                       duration=opts.duration, bag=opts.bag, storage=opts.storage,
                       through_can=opts.through_can, realtime=opts.realtime,
                       ros_domain=opts.ros_domain, keep_series=False)
    if len(styles) == 1:
        configs = [base]
    else:
        # A style named twice (a repeatability check) gets its own bag: <name>_<style>_<n>.
        names = [style if styles[:i].count(style) == 0 else f'{style}_{styles[:i].count(style) + 1}'
                 for i, style in enumerate(styles)]
        configs = [dataclasses.replace(base, style=style, bag=None if opts.bag is None
                                       else opts.bag / f'{opts.bag.name}_{name}')
                   for style, name in zip(styles, names, strict=True)]
    for config in configs:  # before the first run, not after it
        if config.bag is not None and config.bag.exists():
            raise BenchConfigError(f'--bag {config.bag}: exists already; a bag is never overwritten')
    return configs


# The bench's nodes other than the controller, and where their settings come from instead.
_OPTION_NODES = {
    'sim': 'the bench\'s sim is set by --scenario, --machine, --seed, --duration, --realtime',
    'bridge': 'the bench\'s bridge (--through-can) runs on its mapping file as shipped',
    'recorder': 'the bench\'s recorder is set by --bag and --storage',
    'bench_collector': 'bench_collector takes no parameters',
}


def controller_ros_parameters(tokens: Sequence[str]) -> tuple[tuple[str, Any], ...]:
    """The controller parameters of --ros-args (-p, --params-file entries for the controller),
    checked; RosArgsError for anything else, which the bench cannot apply: remaps (its graph
    has a domain of its own and fixed names), log options, other nodes' parameters."""
    ros = parse_ros_args(tokens)
    if ros.rcl_args and not ros.remaps:
        raise RosArgsError(f'--ros-args {" ".join(ros.rcl_args)}: not supported by bench '
                           '(it takes -p and --params-file for the controller)')
    nodes = {'controller': known_names(SPECS)}
    resolved, notes = resolve(ros, Composition(
        nodes, reserved={'use_sim_time': 'the bench runs on sim time'},
        unsupported_nodes=_OPTION_NODES, remaps_supported=False, prog='bench'))
    if notes:  # an entry the bench has no node for: say so rather than run without it
        raise RosArgsError(notes[0])
    given = resolved['controller']
    try:
        return tuple((name, check_value(name, value, given.origins[name]))
                     for name, value in given.values.items())
    except ControllerError as error:
        raise RosArgsError(str(error)) from None


def main(args: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        user_args, ros_tokens = split_argv(sys.argv[1:] if args is None else args, 'bench')
        ros_parameters = controller_ros_parameters(ros_tokens)
    except RosArgsError as error:
        print(f'bench: refusing to start: {error}', file=sys.stderr)
        return 2
    opts = parser.parse_args(user_args)
    if ros_parameters and opts.compare and 'style' in dict(ros_parameters):
        print('bench: refusing to start: --compare runs its own styles: no style in --ros-args',
              file=sys.stderr)
        return 2
    opts.ros_parameters = ros_parameters
    try:
        configs = configs_from_args(opts)
    except BenchConfigError as error:
        parser.error(str(error))
    runs: list[BenchResult] = []
    try:
        with stop_on_signals():  # one stop flag for all the runs: a signal ends the bench
            for config in configs:
                runs.append(run_bench(config))
                if runs[-1].interrupted or stop_requested():
                    break
    except SimError as error:
        print_runs(runs)  # the runs before the failed one: their results stand
        print(f'bench: {error}', file=sys.stderr)
        return 2
    print_runs(runs)
    return report_losses(runs, configs)


def report_losses(runs: Sequence[BenchResult], configs: Sequence[BenchConfig]) -> int:
    """One stderr line per loss (a run interrupted before its end, a bag that does not hold
    the run asked for, styles of --compare never run); exit 1 with any, else 0."""
    losses = []
    for run in runs:
        if run.interrupted:
            losses.append(f'style {run.style}: {run.loss_summary()}')
        if not run.recording_complete:
            losses.append(f'style {run.style}: {run.recording_summary()}')
    if len(runs) < len(configs):
        skipped = [config.style for config in configs[len(runs):]]
        losses.append(f'{len(skipped)} of {len(configs)} runs not run (style {", ".join(skipped)}): interrupted')
    for line in losses:  # exit 1: it ran, but not all of what was asked
        print(f'bench: {line}', file=sys.stderr)
    return 1 if losses else 0


if __name__ == '__main__':
    sys.exit(main())
