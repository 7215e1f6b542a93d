"""sim_batch: scenario x controller-parameter grids closed-loop without ROS, a metrics table."""
from __future__ import annotations

import argparse
import itertools
import math
import sys
from collections.abc import Sequence

from boom_roll_controller.errors import ControllerError
from boom_roll_controller.params import ControllerParams, check_value

from .batch import Case, run_batch
from .errors import SimError
from .metrics import format_metric, metric_spec
from .sweep import run_cases

MAX_DURATION_S = 86400.0  # the sim node's range for a run's length
# The table's metric columns; names, units and formats: metrics.METRICS.
COLUMNS = ('std_r2_height_m', 'std_boom_roll_rad', 'std_boom_roll_rate_rad_s',
           'std_chassis_roll_rate_rad_s', 'rms_height_error_m', 'trigger_duty_cycle')


def _grid(items: Sequence[str]) -> list[dict[str, object]]:
    """name=v1,v2 ... -> every combination as a dict of checked controller parameters."""
    axes = []
    for item in items:
        if '=' not in item:
            raise SimError(f'--param {item!r} must be name=value[,value...]')
        name, values = item.split('=', 1)
        vals = []
        for v in values.split(','):
            raw: object = v
            for conv in (int, float):
                try:
                    raw = conv(v)
                    break
                except ValueError:
                    pass
            if v in ('true', 'false'):
                raw = v == 'true'
            if name == 'style':
                raw = v
            vals.append((name, check_value(name, raw, '--param')))
        axes.append(vals)
    return [dict(c) for c in itertools.product(*axes)] if axes else [{}]


def main(args: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='sim_batch', description=__doc__)
    ap.add_argument('--scenario', '-s', action='append', required=True,
                    help='scenario name (repeat): wing_raise, sine_<A>deg_<P>s, step_5deg, ...')
    ap.add_argument('--param', '-p', action='append', default=[],
                    help='controller parameter grid axis name=v1,v2 (repeat), e.g. style=constant,5')
    ap.add_argument('--seed', type=int, action='append', help='seed (repeat; default 0)')
    ap.add_argument('--machine', default='30m', help='machine name or file (default 30m)')
    ap.add_argument('--duration', type=float, help='s, run length (default: the scenario\'s)')
    ap.add_argument('--no-progress', action='store_true', help='no progress bar')
    ap.add_argument('--workers', type=int, metavar='N',
                    help='local processes to spread the cases over (0: all cores; default: this '
                    'process only); with --scheduler, tasks per group (default: the cluster\'s '
                    'threads)')
    ap.add_argument('--scheduler', metavar='ADDRESS',
                    help='run the cases on a Dask cluster, e.g. tcp://127.0.0.1:8786 (its workers '
                    'need the same boom_roll packages)')
    ns = ap.parse_args(args)
    if ns.workers is not None and ns.workers < 0:
        ap.error(f'--workers {ns.workers}: must be >= 0')
    # 0 or less would run no tick at all and print n/a as if it were a result.
    if ns.duration is not None and not (math.isfinite(ns.duration) and 0 < ns.duration <= MAX_DURATION_S):
        ap.error(f'--duration {ns.duration:g}: must be s of sim time in (0, {MAX_DURATION_S:g}]')
    for seed in ns.seed or []:
        if not 0 <= seed < 2**32:
            ap.error(f'--seed {seed}: must be an integer in [0, {2**32 - 1}]')
    try:
        grid = _grid(ns.param)
        cases = [Case(scenario=s, controller=ControllerParams(**g), seed=seed, machine=ns.machine,
                      duration=ns.duration)
                 for s in ns.scenario for g in grid for seed in (ns.seed or [0])]
        if ns.workers is None and ns.scheduler is None:
            results = run_batch(cases, progress=not ns.no_progress)
        else:
            results = run_cases(cases, progress=not ns.no_progress,
                                workers=ns.workers or None, scheduler=ns.scheduler)
    except (SimError, ControllerError, TypeError) as e:
        print(f'sim_batch: {e}', file=sys.stderr)
        return 2
    specs = [metric_spec(k) for k in COLUMNS]
    head = ['scenario', 'params', 'seed'] + [f'{s.name} [{s.unit}]' for s in specs]
    rows = [[r.case.scenario, ' '.join(f'{k}={v}' for k, v in g.items()) or 'defaults',
             str(r.case.seed)] + [format_metric(k, r.metrics[k]) for k in COLUMNS]
            for r, g in zip(results, [g for _ in ns.scenario for g in grid
                                      for _ in (ns.seed or [0])], strict=True)]
    widths = [max(len(x) for x in col) for col in zip(head, *rows, strict=True)]
    for row in [head] + rows:
        print('  '.join(x.ljust(w) for x, w in zip(row, widths, strict=True)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
