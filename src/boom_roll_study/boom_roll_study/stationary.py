"""`stationary-test`: the study's repeatable wing-raise test (it replaced a CANoe script).

Per replicate: the boom level and at rest, the left wing raised at full valve current until
the cylinder has moved 0.15 m or for 1.0 s (at 90 mm/s the 1.0 s limit comes first: 0.09 m),
6 s recorded from the start of the raise; then the study's metrics per replicate and the
group table (mean, sigma, 95 % CI, ANOVA, Tukey letters) over the controller settings.

In the simulator by default (batch runs, one seed per replicate). The machine path needs a
wing valve command ID configured AND --allow-wing-commands; without both it is refused,
because the bridge otherwise transmits damper command frames only. Driving the real valve
is not implemented in this version: even with both, the command stops after the checks.
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional, Sequence

from boom_roll_controller.errors import ControllerError

from boom_roll_study.report.analysis import group_rows, group_table
from boom_roll_study.report.errors import ReportError, WingCommandRefused
from boom_roll_study.report.render import Document
from boom_roll_study.report.settings import Condition, conditions
from boom_roll_study.report.tables import GROUP_METRICS, fmt, label, text_table

SCENARIO = 'wing_raise'
REPLICATE_METRICS = ('std_r2_height_m', 'std_boom_roll_rad', 'std_boom_roll_rate_rad_s',
                     'std_chassis_roll_rate_rad_s', 'trigger_duty_cycle')
EXIT_REFUSED = 3


@dataclass(frozen=True)
class MachinePermission:
    """What the machine path was given: the wing valve command frame ID (None = not
    configured), where it came from, and the operator's explicit flag."""

    wing_valve_id: Optional[int]
    source: str
    allow_wing_commands: bool


def wing_valve_id_from_mapping(path: Optional[Path]) -> tuple[Optional[int], str]:
    """The `wing_valve: {id: ...}` entry of a bridge mapping YAML (None when absent)."""
    if path is None:
        return None, ''
    import yaml

    try:
        doc = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as e:
        raise ReportError(f'{path}: cannot read the bridge mapping: {e}') from None
    entry = doc.get('wing_valve') if isinstance(doc, dict) else None
    if entry is None:
        return None, str(path)
    raw = entry.get('id') if isinstance(entry, dict) else None
    value = parse_can_id(raw, f'{path}: field wing_valve.id')
    return value, f'{path}: wing_valve.id'


def parse_can_id(raw: Any, where: str) -> int:
    """A CAN identifier (int, or '0x..' / decimal text) in [0, 0x1FFFFFFF]."""
    try:
        value = int(raw, 0) if isinstance(raw, str) else int(raw)
        if isinstance(raw, bool) or raw is None:
            raise ValueError
    except (TypeError, ValueError):
        raise ReportError(f'{where} = {raw!r} is not a CAN identifier (e.g. 0x0CFE2051)') from None
    if not 0 <= value <= 0x1FFFFFFF:
        raise ReportError(f'{where} = {raw!r} outside [0, 0x1FFFFFFF]')
    return value


def check_machine_permission(p: MachinePermission) -> None:
    """Raise WingCommandRefused unless a wing valve command ID is configured AND the operator
    passed --allow-wing-commands. Both are needed: the ID says which frame would move the
    wing, the flag says a person accepts that the wing will move."""
    missing = []
    if p.wing_valve_id is None:
        missing.append('no wing valve command ID is configured (--wing-valve-id, or '
                       'wing_valve.id in the bridge mapping)')
    if not p.allow_wing_commands:
        missing.append('--allow-wing-commands was not given')
    if missing:
        raise WingCommandRefused(
            'stationary-test on the machine refused: ' + '; '.join(missing) + '. Without both '
            'the bridge transmits damper command frames only and never moves a wing.')


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='stationary-test', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--replicates', type=int, default=5, help='replications per setting (5)')
    ap.add_argument('--seed', type=int, default=0, help='seed of the first replicate (0); '
                    'replicate i uses seed + i')
    ap.add_argument('--style', action='append', default=None,
                    help='controller style (repeat or comma list; default constant); picks '
                    'its preset from config/ like the bench')
    ap.add_argument('--params', type=Path, help='controller params YAML instead of the preset')
    ap.add_argument('--set', dest='overrides', action='append', default=[],
                    metavar='NAME=VALUE', help='any controller parameter (repeat)')
    ap.add_argument('--group-by', action='append', default=[], metavar='NAME=V1,V2',
                    help="a grid axis of settings, e.g. current=0,0.5,1 ('current' is the "
                    "style's current: default_current for constant, wing_triggered_current "
                    'for wing, triggered_current otherwise)')
    ap.add_argument('--machine', default='30m', help='machine (30m, 36m or a YAML)')
    ap.add_argument('--alpha', type=float, default=0.05, help='significance level (0.05)')
    ap.add_argument('--out', type=Path, help='write a Markdown/HTML report here')
    ap.add_argument('--format', choices=('md', 'html'), default='md')
    ap.add_argument('--bags', type=Path, help='also write every replicate as a bag under this '
                    'directory (readable by report)')
    ap.add_argument('--no-progress', action='store_true', help='no progress bar')
    m = ap.add_argument_group('machine (NOT IMPLEMENTED beyond the safety checks)')
    m.add_argument('--on-machine', action='store_true',
                   help='run on the machine through the bridge instead of the simulator: '
                   'refused unless a wing valve command ID is configured and '
                   '--allow-wing-commands is given; driving the real valve is out of scope of '
                   'this version, so even then it stops after the checks')
    m.add_argument('--bridge-config', type=Path, help='bridge mapping YAML with wing_valve.id')
    m.add_argument('--wing-valve-id', help='CAN ID of the wing valve command frame (0x...)')
    m.add_argument('--allow-wing-commands', action='store_true',
                   help='the operator accepts that the test moves the left wing')
    return ap


def run_sim(conds: Sequence[Condition], replicates: int, seed: int, machine: str,
            progress: bool) -> dict[str, list[Any]]:
    """condition name -> its replicates' RunResults (batch simulator)."""
    from boom_roll_sim.batch import Case, run_batch

    cases = [Case(SCENARIO, controller=c.params, seed=seed + i, machine=machine)
             for c in conds for i in range(replicates)]
    results = run_batch(cases, progress=progress)
    return {c.name: results[j * replicates:(j + 1) * replicates] for j, c in enumerate(conds)}


def main(args: Optional[Sequence[str]] = None) -> int:
    ap = build_parser()
    opts = ap.parse_args(sys.argv[1:] if args is None else args)
    if opts.replicates < 1:
        ap.error(f'--replicates {opts.replicates}: must be >= 1')
    try:
        if opts.on_machine:
            vid, src = wing_valve_id_from_mapping(opts.bridge_config)
            if opts.wing_valve_id is not None:
                vid, src = parse_can_id(opts.wing_valve_id, '--wing-valve-id'), '--wing-valve-id'
            check_machine_permission(MachinePermission(vid, src, opts.allow_wing_commands))
            print(f'stationary-test: wing valve command ID 0x{vid:X} ({src}) and '
                  '--allow-wing-commands given, but driving the real wing valve is not '
                  'implemented in this version; nothing was sent.', file=sys.stderr)
            return EXIT_REFUSED
        styles: list[Optional[str]] = ([s.strip() for item in opts.style for s in item.split(',')
                                        if s.strip()] if opts.style else [None])
        conds = conditions(styles, opts.params, opts.overrides, opts.group_by)
        import time

        started = time.monotonic()
        per = run_sim(conds, opts.replicates, opts.seed, opts.machine, not opts.no_progress)
        wall = time.monotonic() - started
    except WingCommandRefused as e:
        print(f'stationary-test: {e}', file=sys.stderr)
        return EXIT_REFUSED
    except (ReportError, ControllerError) as e:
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
        for j, (name, runs) in enumerate(per.items()):
            for r in runs:
                write_series_bag(opts.bags / f'setting{j}_seed{r.case.seed}', r.series)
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
        path = doc.write(opts.out / f'stationary.{opts.format}', opts.format)
        print(f'stationary-test: wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
