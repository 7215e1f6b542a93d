"""`experiment NAME`: the study's simulation experiments on the batch simulator, written as
sections of docs/results.md (with PNGs under docs/results/), the study's figures beside ours.

  1 wing-trigger      triggered rate 0..175 kN*s/m during the wing raise -> StDev R2
  2 styles            constant vs styles 2-6 on the 3.5 deg / 4 s sinusoid
  3 timing            style 5 (hold, ramp) over amplitudes x periods
  4 constant-current  0..2 A constant on the wing raise and on medium terrain (replicates)
  5 ramp              constant vs style 5 (field) over the ramp: overshoot events
  6 skyhook           skyhook vs style 5 vs constant across the scenarios above
  all                 every experiment; docs/results.md is rebuilt from the sections

Each run writes DOCS/results/exp<N>.md and rebuilds DOCS/results.md from the sections there,
so one experiment can be re-run alone. DOCS is --docs, by default ./experiment_results (beside
the command); the committed results are rewritten only when named, --docs docs in the source
tree. --machine M runs every experiment on that one machine instead of the GPS and IMU
machines (30m, 30m_imu); its results go to --docs DIR only, never to the committed ones.
--quick runs a reduced grid (for tests). The fixed text of the sections is in
docs/experiments.md.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from boom_roll_common.cli_args import int_in
from boom_roll_controller.errors import ControllerError
from boom_roll_sim.errors import SimError
from boom_roll_study.experiments import (
    bracket,
    constant_current,
    field_plan,
    ramp,
    skyhook,
    styles,
    timing,
    wing_trigger,
)
from boom_roll_study.experiments.common import Context, block, machine_set, source_docs_dir, text
from boom_roll_study.experiments.graph import GRAPH_HEADER, graph_summary
from boom_roll_study.report.errors import ReportError
from boom_roll_study.report.render import Document
from boom_roll_study.report.tables import md_table

DEFAULT_DOCS = 'experiment_results'
EXPERIMENTS = {m.ID: m for m in (wing_trigger, styles, timing, constant_current, ramp, skyhook)}
NAMES = {k: m.NAME for k, m in EXPERIMENTS.items()}
TITLES = {k: m.TITLE for k, m in EXPERIMENTS.items()}
ALIASES = {v: k for k, v in NAMES.items()}


def experiment_id(name: str) -> list[str]:
    """'3' or 'timing' -> ['3']; 'all' -> every id."""
    if name == 'all':
        return list(NAMES)
    if name in NAMES:
        return [name]
    if name in ALIASES:
        return [ALIASES[name]]
    raise ReportError(f'unknown experiment {name!r}; known: all, '
                      + ', '.join(f'{k} ({v})' for k, v in NAMES.items()))


def assemble(docs_dir: Path, machine: str | None = None) -> Path:
    """docs/results.md from the header and every docs/results/exp<N>.md present (and the
    estimated style's section, expestimated.md, written from boom_roll_study.experiments.estimated's
    tables: docs/controller2.md); with `machine`, a line saying the sections ran on it alone."""
    parts = [block('header')]
    if machine is not None:
        parts.append(f'**This run: every section on the machine `{machine}` alone** (`experiment '
                     f'--machine {machine}`), not on the two sensor set-ups the header names.\n')
    for k in [*NAMES, 'graph', 'estimated']:
        f = docs_dir / 'results' / f'exp{k}.md'
        if f.is_file():
            parts.append(f.read_text(encoding='utf-8'))
    out = docs_dir / 'results.md'
    out.write_text('\n'.join(p.rstrip() + '\n' for p in parts), encoding='utf-8')
    return out


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='experiment', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('name', help='1..6, a name (wing-trigger, styles, timing, constant-current, '
                    'ramp, skyhook) or all')
    ap.add_argument('--quick', action='store_true', help='reduced grid and short runs (tests)')
    ap.add_argument('--replicates', type=int_in(2, 100), help='seeds per replicated condition, '
                    '2..100 (default 5, --quick 2)')
    ap.add_argument('--docs', type=Path, default=Path(DEFAULT_DOCS),
                    help='directory to write results.md and results/ into (default '
                    f'./{DEFAULT_DOCS}; the committed ones: --docs {source_docs_dir()})')
    ap.add_argument('--machine', help='run on this machine alone (a name, e.g. 30m_terrain, or '
                    'a machine file) instead of 30m and 30m_imu; not with --docs '
                    f'{source_docs_dir()}')
    ap.add_argument('--with-graph', action='store_true', help='also run one case per experiment '
                    'through the full node graph (bench) and print batch vs graph metrics')
    ap.add_argument('--no-progress', action='store_true', help='no progress bar')
    return ap


def _section(ctx: Context, k: str, command: str, quick: bool) -> float:
    """Run experiment `k` and write its section docs/results/exp<k>.md; its wall time (s)."""
    started = time.monotonic()
    title = TITLES[k]
    doc = Document(title)
    EXPERIMENTS[k].run(ctx, doc)
    wall = time.monotonic() - started
    md = doc.markdown().replace(f'# {title}', f'## {title}', 1)
    md = md.replace('\n## ', '\n### ').replace('\n### ' + title, '\n## ' + title)
    md += (f'\nProduced by `{command}`{" (quick grid)" if quick else ""}; '
           f'{wall:.1f} s wall for this section.\n')
    (ctx.results_dir / f'exp{k}.md').write_text(md, encoding='utf-8')
    return wall


def _graph_section(ctx: Context, command: str) -> None:
    """docs/results/expgraph.md: the batch vs graph rows of this run."""
    table = md_table(list(GRAPH_HEADER), ctx.graph_rows)
    print(table)
    (ctx.results_dir / 'expgraph.md').write_text(
        '## Batch simulator vs the full node graph\n\n' + text('graph.intro') + '\n\n' + table
        + '\n\n' + graph_summary(ctx.graph_rows) + f'\n\nProduced by `{command}`.\n',
        encoding='utf-8')


def main(args: Sequence[str] | None = None) -> int:
    ap = build_parser()
    argv = list(sys.argv[1:] if args is None else args)
    if argv[:1] == ['field-plan']:  # a command with its own options (experiments.field_plan)
        return field_plan.main(argv[1:])
    if argv[:1] == ['bracket']:  # experiments.bracket: the presets on the plants of the bracket
        return bracket.main(argv[1:])
    opts = ap.parse_args(argv)
    try:
        ids = experiment_id(opts.name)
        reps = opts.replicates or (2 if opts.quick else 5)
        docs = opts.docs
        if docs.exists() and not docs.is_dir():
            raise ReportError(f'--docs {docs}: not a directory')
        if opts.machine is not None and docs.resolve() == source_docs_dir().resolve():
            raise ReportError(f'--machine {opts.machine}: writes to ./{DEFAULT_DOCS} or another '
                              f'--docs DIR, not over the committed {docs / "results.md"}')
        machines, machine_text = machine_set(opts.machine)
        replaced = [k for k in ids if (docs / 'results' / f'exp{k}.md').exists()]
        ctx = Context(quick=opts.quick, replicates=reps, results_dir=docs / 'results',
                      progress=not opts.no_progress, with_graph=opts.with_graph,
                      machines=machines, machine_text=machine_text)
        ctx.results_dir.mkdir(parents=True, exist_ok=True)
        command = 'experiment ' + ' '.join(a for a in argv if not a.startswith('--docs')
                                           and a != str(opts.docs))
        total = time.monotonic()
        for k in ids:
            wall = _section(ctx, k, command, opts.quick)
            print(f'experiment {k} ({NAMES[k]}): {wall:.1f} s wall')
        if ctx.graph_rows:
            _graph_section(ctx, command)
        elif opts.name == 'all':
            # a graph section from an earlier run would not be this run's
            (ctx.results_dir / 'expgraph.md').unlink(missing_ok=True)
        out = assemble(docs, opts.machine)
        print(f'experiment: {len(ctx.cache)} batch cases, {time.monotonic() - total:.1f} s wall '
              f'({os.cpu_count()} cores); wrote {out}'
              + (f', replacing section(s) {", ".join(replaced)} of an earlier run' if replaced else ''))
    except (ReportError, SimError, ControllerError) as e:
        print(f'experiment: {e}', file=sys.stderr)
        return 2
    except OSError as e:  # the docs directory cannot be written
        print(f'experiment: --docs {opts.docs}: {e.strerror}: {e.filename}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
