"""`bench`: simulator + controller (+ recorder) in one process, on one executor, on sim time.

Lock-step as fast as the graph goes by default (`--realtime` against the wall clock). With
`--through-can` the loop closes through CAN exactly as on the machine: sim -> frames on a
python-can virtual bus -> bridge -> controller -> bridge -> command frame -> sim.
Prints the study's metrics of the run; `--compare A,B,...` runs one style after the other
on the same scenario and seed and prints them side by side.
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional, Sequence

from boom_roll_sim.errors import SimError

STYLES = ('constant', 'wing', '2', '3', '4', '5', '6', 'skyhook')
DEFAULT_SCENARIO = 'sine_3.5deg_4s'


@dataclass(frozen=True)
class BenchRun:
    style: str
    scenario: str
    bag: Optional[Path]
    metrics: dict[str, float]
    sim_seconds: float
    wall_seconds: float
    preset: Optional[Path] = None
    series: Any = None  # metrics.RunSeries of the run's topics


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='bench', description='Run the simulator and the controller in lock-step on sim time '
        'and print the metrics of the run.')
    parser.add_argument('--scenario', default=DEFAULT_SCENARIO,
                        help=f'scenario name (default {DEFAULT_SCENARIO}); see sim_batch --list')
    parser.add_argument('--style', default='5', choices=STYLES,
                        help='controller style; picks its preset from config/ (default 5)')
    parser.add_argument('--compare', metavar='STYLE,STYLE',
                        help='run each of these styles in turn and print them side by side')
    parser.add_argument('--params', type=Path,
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
    parser.add_argument('--storage', default='mcap', choices=('mcap', 'sqlite3'))
    parser.add_argument('--through-can', action='store_true',
                        help='close the loop through the CAN bridge on a virtual bus')
    parser.add_argument('--realtime', action='store_true', help='run against the wall clock')
    return parser


def main(args: Optional[Sequence[str]] = None) -> int:
    parser = build_parser()
    opts = parser.parse_args(sys.argv[1:] if args is None else args)
    styles = [s.strip() for s in opts.compare.split(',')] if opts.compare else [opts.style]
    for style in styles:
        if style not in STYLES:
            parser.error(f'--compare: unknown style {style!r}; choose from {", ".join(STYLES)}')
    from boom_roll_common.program import stop_on_signals, stop_requested
    from boom_roll_bringup.bench_graph import run_bench

    runs: list[BenchRun] = []
    try:
        with stop_on_signals():  # one stop flag for all the runs: a signal ends the bench
            for style in styles:
                bag = None
                if opts.bag is not None:
                    bag = opts.bag / f'{opts.bag.name}_{style}' if len(styles) > 1 else opts.bag
                runs.append(run_bench(style=style, opts=opts, bag=bag))
                if runs[-1].metrics.get('interrupted') or stop_requested():
                    break
    except SimError as error:
        print(f'bench: {error}', file=sys.stderr)
        return 2
    from boom_roll_bringup.bench_report import print_runs

    print_runs(runs)
    return 0


if __name__ == '__main__':
    sys.exit(main())
