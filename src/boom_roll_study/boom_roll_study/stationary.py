"""`stationary-test`: the study's repeatable wing-raise test (it replaced a CANoe script).

Per replicate: the boom level and at rest, the left wing raised at full valve current until
the cylinder has moved 0.15 m or for 1.0 s (at 90 mm/s the 1.0 s limit comes first: 0.09 m),
6 s recorded from the start of the raise; then the study's metrics per replicate and the
group table (mean, sigma, 95 % CI, ANOVA, Tukey letters) over the controller settings.

In the batch simulator, one seed per replicate. (On the machine the bridge transmits damper
command frames only: it has no wing valve command, so this test has no machine path.)
"""
from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from boom_roll_common.cli_args import (
    SEED_MAX,
    int_in,
    output_dir,
    regular_file,
    seed,
    significance_level,
)
from boom_roll_controller.errors import ControllerError
from boom_roll_sim.errors import SimError
from boom_roll_sim.machine import load_machine
from boom_roll_study.report.analysis import group_rows, group_table
from boom_roll_study.report.errors import ReportError
from boom_roll_study.report.render import Document
from boom_roll_study.report.settings import Condition, conditions
from boom_roll_study.report.tables import GROUP_METRICS, fmt, label, text_table

SCENARIO = 'wing_raise'
REPLICATE_METRICS = ('std_r2_height_m', 'std_boom_roll_rad', 'std_boom_roll_rate_rad_s',
                     'std_chassis_roll_rate_rad_s', 'trigger_duty_cycle')


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='stationary-test', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--replicates', type=int_in(1, 1000), default=5,
                    help='replications per setting, 1..1000 (5)')
    ap.add_argument('--seed', type=seed, default=0, help='seed of the first replicate (0); '
                    f'replicate i uses seed + i, at most {SEED_MAX}')
    ap.add_argument('--style', action='append', default=None,
                    help='controller style (repeat or comma list; default constant); picks '
                    'its preset from config/ like the bench')
    ap.add_argument('--params', type=regular_file,
                    help='controller params YAML instead of the preset')
    ap.add_argument('--set', dest='overrides', action='append', default=[],
                    metavar='NAME=VALUE', help='any controller parameter (repeat)')
    ap.add_argument('--group-by', action='append', default=[], metavar='NAME=V1,V2',
                    help="a grid axis of settings, e.g. current=0,0.5,1 ('current' is the "
                    "style's current: default_current for constant, wing_triggered_current "
                    'for wing, triggered_current otherwise)')
    ap.add_argument('--machine', default='30m', help='machine (30m, 36m or a YAML)')
    ap.add_argument('--alpha', type=significance_level, default=0.05,
                    help='significance level, in (0, 1) (0.05)')
    ap.add_argument('--out', type=output_dir, help='write a Markdown/HTML report here')
    ap.add_argument('--format', choices=('md', 'html'), help='of the --out report (default md)')
    ap.add_argument('--bags', type=output_dir, help='also write every replicate as a bag under this '
                    'directory (readable by report)')
    ap.add_argument('--no-progress', action='store_true', help='no progress bar')
    return ap


def _bag_paths(root: Path | None, n_settings: int, seed0: int,
               replicates: int) -> dict[tuple[int, int], Path]:
    """(setting, seed) -> the bag of that replicate under `root`; ReportError when `root` is no
    directory or a bag exists already (a bag is never overwritten), before any simulation."""
    if root is None:
        return {}
    if root.exists() and not root.is_dir():
        raise ReportError(f'--bags {root}: not a directory')
    paths = {(j, seed0 + i): root / f'setting{j}_seed{seed0 + i}'
             for j in range(n_settings) for i in range(replicates)}
    used = [p.name for p in paths.values() if p.exists()]
    if used:
        raise ReportError(f'--bags {root}: holds {len(used)} of these bags already ({used[0]}, ...); '
                          'a bag is never overwritten: give a new directory')
    return paths


def run_sim(conds: Sequence[Condition], replicates: int, seed: int, machine: str,
            progress: bool) -> dict[str, list[Any]]:
    """condition name -> its replicates' RunResults (batch simulator)."""
    from boom_roll_sim.batch import Case, run_batch

    cases = [Case(SCENARIO, controller=c.params, seed=seed + i, machine=machine)
             for c in conds for i in range(replicates)]
    results = run_batch(cases, progress=progress)
    return {c.name: results[j * replicates:(j + 1) * replicates] for j, c in enumerate(conds)}


def main(args: Sequence[str] | None = None) -> int:
    ap = build_parser()
    opts = ap.parse_args(sys.argv[1:] if args is None else args)
    if opts.format is not None and opts.out is None:
        ap.error(f'--format {opts.format} needs --out DIR')
    if opts.seed + opts.replicates - 1 > SEED_MAX:
        ap.error(f'--seed {opts.seed} with --replicates {opts.replicates}: the last seed would '
                 f'be above {SEED_MAX}')
    try:
        styles: list[str | None] = ([s.strip() for item in opts.style for s in item.split(',')
                                        if s.strip()] if opts.style else [None])
        conds = conditions(styles, opts.params, opts.overrides, opts.group_by)
        load_machine(opts.machine)  # a bad name fails here, before any simulation
        bags = _bag_paths(opts.bags, len(conds), opts.seed, opts.replicates)
        import time

        started = time.monotonic()
        per = run_sim(conds, opts.replicates, opts.seed, opts.machine, not opts.no_progress)
        wall = time.monotonic() - started
    except (ReportError, ControllerError, SimError) as e:
        print(f'stationary-test: {e}', file=sys.stderr)
        return 2
    rows = [[name, str(r.case.seed)] + [fmt(k, r.metrics[k]) for k in REPLICATE_METRICS]
            for name, runs in per.items() for r in runs]
    rep_header = ['setting', 'seed'] + [label(k) for k in REPLICATE_METRICS]
    print(text_table(rep_header, rows))
    print()
    table = group_table({n: [r.metrics for r in runs] for n, runs in per.items()},
                        GROUP_METRICS if len(per) > 1 else REPLICATE_METRICS, alpha=opts.alpha)
    gh, gr = group_rows(table)
    print(text_table(gh, gr))
    print(f'\n{sum(len(v) for v in per.values())} runs of {SCENARIO} in {wall:.1f} s wall; '
          f'mean +- sigma [95 % CI] letters (Tukey HSD, alpha {opts.alpha:g})')
    if opts.bags is not None:
        from boom_roll_study.report.bagio import write_series_bag

        opts.bags.mkdir(parents=True, exist_ok=True)
        for j, runs in enumerate(per.values()):
            for r in runs:
                write_series_bag(bags[j, r.case.seed], r.series)
        print(f'stationary-test: bags under {opts.bags}')
    if opts.out is not None:
        opts.out.mkdir(parents=True, exist_ok=True)
        doc = Document('Stationary wing-raise test')
        doc.para(f'{opts.replicates} replicates per setting, scenario {SCENARIO} (left wing at '
                 'full valve speed for 1.0 s, metrics over 6 s), batch simulator.')
        doc.code('stationary-test ' + ' '.join(sys.argv[1:] if args is None else args))
        doc.heading('Groups')
        doc.table(gh, gr)
        doc.heading('Replicates')
        doc.table(rep_header, rows)
        fmt_out = opts.format or 'md'
        path = doc.write(opts.out / f'stationary.{fmt_out}', fmt_out)
        print(f'stationary-test: wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
