"""`report`: the study's metrics of one or more bags over a window, as a terminal table and
optionally a Markdown/HTML report with PNG plots; `--group` compares replicates per condition
(mean, sigma, 95 % CI, one-way ANOVA, Tukey HSD letters)."""
from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

from boom_roll_common.cli_args import float_in, output_dir, significance_level
from boom_roll_sim.metrics import RunSeries
from boom_roll_study.report import events, plots
from boom_roll_study.report.analysis import group_rows, group_table, resolve_window, run_metrics
from boom_roll_study.report.bagio import BagRun, check_sensor, read_bag
from boom_roll_study.report.errors import ReportError
from boom_roll_study.report.provenance import read_settings
from boom_roll_study.report.render import Document
from boom_roll_study.report.tables import GROUP_METRICS, fmt, metric_rows, text_table

BAR_METRICS = ('std_r2_height_m', 'std_boom_roll_rate_rad_s', 'std_chassis_roll_rate_rad_s',
               'trigger_duty_cycle')


def parse_groups(items: Sequence[Sequence[str]]) -> dict[str, list[Path]]:
    """[['fast=a', 'b'], ['slow=c,d']] -> {'fast': [a, b], 'slow': [c, d]}."""
    groups: dict[str, list[Path]] = {}
    for item in items:
        if not item or '=' not in item[0]:
            raise ReportError(f'--group {" ".join(item)!r}: expected NAME=BAG [BAG ...]')
        name, first = item[0].split('=', 1)
        name = name.strip()
        if not name:
            raise ReportError(f'--group {item[0]!r}: empty group name')
        if name in groups:
            raise ReportError(f'--group {name!r} given twice')
        bags = [b for tok in [first, *item[1:]] for b in tok.split(',') if b]
        if not bags:
            raise ReportError(f'--group {name!r}: no bags')
        groups[name] = [Path(b) for b in bags]
    return groups


def _unique_names(runs: Sequence[BagRun]) -> list[str]:
    names: list[str] = []
    for r in runs:
        n = r.path.name or str(r.path)
        while n in names:
            n = f'{n}#{len(names)}'
        names.append(n)
    return names


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog='report', description=__doc__,
        epilog='Heights: out-of-range ultrasonic samples are excluded from every height metric '
        'and counted (dropouts). Times: sim bags keep sim time (t = 0 the event start); '
        'wall-clock bags count from their first sensor sample (--time-origin).')
    ap.add_argument('bags', nargs='*', type=Path, help='rosbag2 bags (directories or files)')
    ap.add_argument('--group', action='append', nargs='+', default=[], metavar='NAME=BAG',
                    help='a condition and its replicate bags: NAME=BAG [BAG ...] (repeat)')
    ap.add_argument('--start', type=float, help='window start, s (default: data start)')
    ap.add_argument('--end', type=float, help='window end, s (default: data end)')
    ap.add_argument('--time-origin', choices=('auto', 'first', 'stamp'), default='auto',
                    help='time zero: auto (default), first sensor sample, or raw stamps')
    ap.add_argument('--format', choices=('text', 'md', 'html'), default='text',
                    help='text (terminal only, default), md or html (needs --out)')
    ap.add_argument('--out', type=output_dir, help='directory for the report and its PNGs')
    ap.add_argument('--alpha', type=significance_level, default=0.05,
                    help='significance level, in (0, 1) (0.05)')
    ap.add_argument('--sensor', default='R2', help='height sensor plotted (default R2)')
    ap.add_argument('--peak-threshold-deg', type=float_in(0.0, 90.0, lo_open=True, what='an angle in deg'),
                    default=0.25, help='boom angle to ground beyond which an excursion is a peak '
                    'event, deg in (0, 90] (default 0.25)')
    return ap


def _window(s: RunSeries, opts: argparse.Namespace) -> tuple[float, float]:
    w = resolve_window(s, opts.start, opts.end)
    if not w[1] > w[0]:
        raise ReportError(f'window [{w[0]:g}, {w[1]:g}] s is empty (--start/--end)')
    return w


def report_runs(runs: Sequence[BagRun], opts: argparse.Namespace, out: TextIO | None = None) -> Document:
    out = out or sys.stdout
    names = _unique_names(runs)
    thr = math.radians(opts.peak_threshold_deg)
    windows = [_window(r.series, opts) for r in runs]
    metrics = [run_metrics(r.series, w, thr) for r, w in zip(runs, windows, strict=False)]
    cols = list(zip(names, metrics, strict=False))
    rows = metric_rows(cols, peak_threshold_deg=opts.peak_threshold_deg)
    print(text_table(['metric'] + names, rows), file=out)
    settings = [read_settings(r.path) for r in runs]
    for n, st in zip(names, settings, strict=True):
        print(f'{n}: {st.describe()}', file=out)
    doc = Document('Boom roll report')
    doc.para('Study metrics (filters of the study, docs/field_figures.md: 10 Hz hold, MA5 angles, '
             'rates by difference and MA5; sample StDev). Out-of-range ultrasonic samples are '
             'excluded and counted.')
    doc.table(['bag', 'window [s]', 'messages', 'style', 'preset'],
              [[n, f'{w[0]:.2f} - {w[1]:.2f}', str(sum(r.counts.values())), st.style, st.preset]
               for n, r, w, st in zip(names, runs, windows, settings, strict=False)])
    doc.heading('Metrics')
    doc.table(['metric'] + names, rows)
    if opts.out is not None and opts.format != 'text':
        for n, r, w, _m in zip(names, runs, windows, metrics, strict=False):
            doc.heading(f'Run {n}')
            img = f'{_slug(n)}_timeseries.png'
            plots.run_timeseries(opts.out / img, r.series, w, title=n, sensor=opts.sensor)
            doc.image(img, f'time series of {n}')
            peaks = events.peak_events(r.series, w, thr)
            if peaks:
                doc.table(['t [s]', 'boom angle to ground [deg]', 'chassis roll [deg]'],
                          [[f'{p.t:.1f}', f'{math.degrees(p.boom_angle_to_ground):.2f}',
                            f'{math.degrees(p.chassis_roll):.2f}'] for p in peaks])
            drops = events.height_dropouts(r.series, w)
            doc.para('Ultrasonic dropouts (excluded): ' + ', '.join(f'{k} {v}' for k, v in drops.items()))
        if len(runs) > 1:
            doc.heading('Comparison')
            for k in BAR_METRICS:
                img = f'bars_{k}.png'
                plots.bars(opts.out / img, names, [m[k] for m in metrics], k)
                doc.image(img, k)
    return doc


def report_groups(groups: dict[str, list[BagRun]], opts: argparse.Namespace,
                  out: TextIO | None = None) -> Document:
    out = out or sys.stdout
    thr = math.radians(opts.peak_threshold_deg)
    per: dict[str, list[dict[str, float]]] = {}
    rep_rows = []
    for g, runs in groups.items():
        per[g] = []
        for r in runs:
            m = run_metrics(r.series, _window(r.series, opts), thr)
            per[g].append(m)
            st = read_settings(r.path)
            rep_rows.append([g, r.path.name, st.style, st.preset] + [fmt(k, m[k]) for k in GROUP_METRICS])
    table = group_table(per, GROUP_METRICS, alpha=opts.alpha)
    header, rows = group_rows(table)
    print(text_table(header, rows), file=out)
    print(f'\nmean +- sigma [95 % CI] letters; groups sharing a letter do not differ '
          f'(Tukey HSD, alpha {opts.alpha:g})', file=out)
    for row in rep_rows:
        print(f'{row[0]} {row[1]}: style {row[2]}; preset {row[3]}', file=out)
    doc = Document('Boom roll group report')
    doc.para(f'Replicates per condition. Cells: mean +- sigma [95 % CI of the mean, t] and '
             f'Tukey HSD letters (alpha = {opts.alpha:g}): groups sharing a letter do not differ; '
             "'a' is the largest mean. ANOVA: one-way, F and p.")
    doc.heading('Groups')
    doc.table(header, rows)
    doc.heading('Replicates')
    from boom_roll_study.report.tables import label
    doc.table(['group', 'bag', 'style', 'preset'] + [label(k) for k in GROUP_METRICS], rep_rows)
    if opts.out is not None and opts.format != 'text':
        for k in BAR_METRICS:
            c = table.comparisons.get(k)
            if c is None:
                continue
            img = f'groups_{k}.png'
            plots.bars(opts.out / img, [s.name for s in c.summaries], [s.mean for s in c.summaries],
                       k, errors=[s.ci_half_width for s in c.summaries], letters=c.letters,
                       title='mean and 95 % CI')
            doc.image(img, k)
    return doc


def _slug(name: str) -> str:
    return ''.join(ch if ch.isalnum() or ch in '-_' else '_' for ch in name)


def main(args: Sequence[str] | None = None) -> int:
    ap = build_parser()
    opts = ap.parse_args(sys.argv[1:] if args is None else args)
    if opts.format != 'text' and opts.out is None:
        ap.error(f'--format {opts.format} needs --out DIR')
    if opts.group and opts.bags:
        ap.error('give bags either positionally or with --group, not both')
    if not opts.group and not opts.bags:
        ap.error('no bags given')
    try:
        if opts.out is not None:
            opts.out.mkdir(parents=True, exist_ok=True)
        if opts.group:
            spec = parse_groups(opts.group)
            groups = {g: [read_bag(b, opts.time_origin) for b in bags] for g, bags in spec.items()}
            check_sensor(opts.sensor, [r for runs in groups.values() for r in runs])
            doc = report_groups(groups, opts)
        else:
            runs = [read_bag(b, opts.time_origin) for b in opts.bags]
            check_sensor(opts.sensor, runs)
            doc = report_runs(runs, opts)
        if opts.out is not None and opts.format != 'text':
            path = doc.write(opts.out / f'report.{opts.format}', opts.format)
            print(f'report: wrote {path}')
    except ReportError as e:
        print(f'report: {e}', file=sys.stderr)
        return 2
    except OSError as e:
        print(f'report: {e}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
