"""tune: find trigger settings that cut boom height error without rocking the chassis.

A seeded Latin hypercube over the chassis trigger parameters, scored on a terrain suite with
the batch simulator, a Pareto front (height error vs chassis roll increase), Nelder-Mead from
the best samples, a held-out check and, with --write-preset, a ready controller params file.
Results are cached per case: rerun the same command after an interruption to continue.
"""
from __future__ import annotations

import argparse
import shlex
import sys
import time
from collections.abc import Sequence

from boom_roll_common.cli_args import SEED_MAX, float_in, int_in, positive_float, seed
from boom_roll_controller.errors import ControllerError
from boom_roll_controller.params import CHASSIS_STYLES, load_params_file
from boom_roll_sim.errors import SimError
from boom_roll_sim.machine import config_dir, load_machine
from boom_roll_study.tuning.cache import CaseCache
from boom_roll_study.tuning.design import DIM_NAMES
from boom_roll_study.tuning.evaluate import DEFAULT_CHUNK, Evaluator
from boom_roll_study.tuning.preset import write_preset
from boom_roll_study.tuning.report import preset_comments, write_outputs
from boom_roll_study.tuning.study import StudyConfig, run_study
from boom_roll_study.tuning.suites import SUITES


def _range(text: str) -> tuple[str, tuple[float, float]]:
    try:
        name, values = text.split('=', 1)
        lo, hi = (float(v) for v in values.split(','))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f'--range {text!r} must be NAME=LO,HI with NAME one of {", ".join(DIM_NAMES)}') from None
    return name, (lo, hi)


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='tune', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--samples', type=int_in(1, 100_000), default=200,
                    help='Latin hypercube samples, 1..100000 (default 200)')
    ap.add_argument('--seed', type=seed, default=0, help=f'design seed, 0..{SEED_MAX} (default 0)')
    ap.add_argument('--suite', choices=sorted(SUITES), default='full',
                    help='terrain suite (default full; quick for a first look)')
    known = ', '.join(sorted(f.stem[len('machine_'):] for f in config_dir().glob('machine_*.yaml')))
    ap.add_argument('--machine', default='30m',
                    help=f'machine name ({known}) or machine file (default 30m: GPS roll 10 Hz; '
                    '30m_imu: 100 Hz IMU)')
    ap.add_argument('--cache', default='tune_out/cache',
                    help='case cache directory (default tune_out/cache)')
    ap.add_argument('--no-cache', action='store_true', help='keep results in memory only')
    ap.add_argument('--out', default='tune_out', help='report directory (default tune_out)')
    ap.add_argument('--write-preset', metavar='PATH',
                    help='write the chosen setting as a controller params YAML here')
    ap.add_argument('--max-chassis-increase', type=float_in(-100.0, None, lo_open=True),
                    default=5.0, metavar='PERCENT',
                    help='constraint: chassis roll StDev increase over constant 0 A (family-weighted '
                    'geometric mean, wing raise left out), %% '
                    '(default 5)')
    ap.add_argument('--styles', default=','.join(CHASSIS_STYLES),
                    help=f'comma-separated styles to search (default {",".join(CHASSIS_STYLES)})')
    ap.add_argument('--range', type=_range, action='append', default=[], metavar='NAME=LO,HI',
                    help='narrow a search range inside the parameter\'s allowed one (repeat); '
                    f'names: {", ".join(DIM_NAMES)}')
    ap.add_argument('--starts', type=int_in(0, 100), default=3, help='optimiser starts, 0..100 (default 3)')
    ap.add_argument('--opt-evals', type=int_in(0, 100_000), default=40,
                    help='optimiser evaluations per start (default 40; 0 = no optimiser)')
    ap.add_argument('--max-duration', type=positive_float,
                    help='s, cap every run (smoke tests only: it changes the scores)')
    ap.add_argument('--chunk-size', type=int_in(1, 100_000), default=DEFAULT_CHUNK,
                    help=f'cases per batch call, 1..100000 (default {DEFAULT_CHUNK})')
    ap.add_argument('--no-progress', action='store_true', help='no progress bar')
    return ap


def main(args: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if args is None else args)
    ns = _parser().parse_args(argv)
    command = 'tune ' + shlex.join(argv) if argv else 'tune'
    config = StudyConfig(samples=ns.samples, seed=ns.seed, suite=ns.suite, machine=ns.machine,
                         max_chassis_increase=ns.max_chassis_increase / 100.0,
                         styles=tuple(s for s in ns.styles.split(',') if s),
                         ranges=dict(ns.range), starts=ns.starts, opt_evals=ns.opt_evals,
                         max_duration=ns.max_duration)
    cache: CaseCache | None = None
    t0 = time.perf_counter()
    try:
        load_machine(ns.machine)  # a bad name fails here, not after the first chunk
        cache = CaseCache(None if ns.no_cache else ns.cache)
        ev = Evaluator(cache, ns.chunk_size, progress=not ns.no_progress)
        result = run_study(config, ev)
        paths = write_outputs(result, ns.out, command, time.perf_counter() - t0)
        if ns.write_preset:
            header, footer = preset_comments(result, command)
            preset = write_preset(ns.write_preset, result.best.params, header, footer)
            # The file must load back as exactly the evaluated setting.
            if load_params_file(preset) != result.best.params:
                print(f'tune: {preset}: written preset does not load back as the chosen '
                      'setting', file=sys.stderr)
                return 1
            paths['preset'] = preset
    except KeyboardInterrupt:
        done = len(cache) if cache is not None else 0
        where = f' in {cache.path}' if cache is not None and cache.path else ''
        print(f'\ntune: interrupted; {done} cases cached{where}. Run the same command again '
              'to continue.', file=sys.stderr)
        return 130
    except (SimError, ControllerError) as e:
        print(f'tune: {e}', file=sys.stderr)
        return 2
    b = result.best
    h = result.heldout['tuned']
    print(f'chosen: {b.setting.label()}')
    print(f'  tuning suite: height ratio {b.scores.height_ratio:.3f}, chassis roll '
          f'{b.scores.chassis_increase * 100:+.2f} %')
    print(f'  held-out:     height ratio {h.height_ratio:.3f}, chassis roll '
          f'{h.chassis_increase * 100:+.2f} %')
    print(f'cases simulated {result.evaluated}, from cache {result.reused}, '
          f'{time.perf_counter() - t0:.0f} s')
    for name, p in paths.items():
        print(f'{name}: {p}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
