"""The model card: every field figure (docs/field_figures.md) against the model, one row each.

    python -m boom_roll_sim.model_card [--machine 30m] [--seeds 2] [--markdown]

Each row: target, field value, model value, relative error, tolerance (+-20 %), pass. The
wing raise vs current also gets a shape row (most of the drop by 0.25 A, flat from 0.75 A).
Rows the model does not meet are listed in UNMET with the measured reason (docs/model.md,
model card); tests/sim/test_model_card.py asserts that the failing rows are exactly those.
The figures are measured as in the field (boom_roll_sim.identify: the study's filters and
sensors, the same windows).
"""
from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass

from boom_roll_common.cli_args import int_in

from .errors import MachineError
from .identify import DEFAULT_SEEDS, FIGURES, MAX_SEEDS, figure_error, figures, shape_ok
from .machine import MachineParams, load_machine

# Rows not met on the default machine, with what was measured (docs/model.md, model card).
UNMET: dict[str, str] = {
    'wing_settling_0A': 'the boom comes to rest on the friction after its first swing back '
                        '(sliding 600 N*m: 1.1 s; 3000 N*m: 3.3 s but 0.33 deg roll); the previous '
                        'linear model: 5.0 s',
    'wing_r2_0.25A': 'the 0.25 A yield torque (1.2 kN*m) is small against the raise reaction '
                     '(~20 kN*m); more friction lowers it (3000 N*m: 82 mm) but breaks the 0 A raise',
    'terrain_boom_rate_mild': 'the boom is isolated above its mode: only a 2 A-level lock (medium '
                              '0.35 deg/s) or 8 kN*m friction (0.87) moves it, both break the '
                              'wing raise',
    'terrain_boom_rate_medium': 'as mild; the cab under the GPS matches the ratio only on a '
                                'terrain 6.7x milder in Gd, where StDev R2 is 73 mm',
    'wing_shape': 'drop by 0.25 A 42 % of the drop to 0.75 A (field 71 %); 0.75-2 A within 11 % '
                  '(criterion 10 %)',
    'wing_table': '0.25 A at +26 %',
}


@dataclass(frozen=True)
class Row:
    key: str
    target: str
    field: float
    model: float
    error: float  # relative, model / field - 1 ('below' rows: excess over the bound)
    tolerance: float
    passed: bool
    unit: str
    note: str = ''


def rows(machine: MachineParams | None = None, seeds: Sequence[int] = DEFAULT_SEEDS,
         model: dict[str, float] | None = None) -> list[Row]:
    """The card's rows for `machine` (default: the 30 m machine file). `model`: figures
    already computed (boom_roll_sim.identify.figures)."""
    m = machine if machine is not None else load_machine('30m')
    fig = model if model is not None else figures(m, seeds)
    out = []
    for f in FIGURES:
        err = figure_error(f, fig)
        if f.kind == 'below':
            target = f'{f.label}: below medium ({fig["terrain_chassis_rate_medium"]:.2f})'
            passed = err <= 0.0
        else:
            target = f.label
            passed = abs(err) <= f.tol
        out.append(Row(f.key, target, f.field, fig[f.key], err, f.tol, passed, f.unit,
                       UNMET.get(f.key, '')))
    ok, how = shape_ok(fig)
    out.append(Row('wing_shape', 'wing raise vs current: drop by 0.25 A, flat from 0.75 A',
                   float('nan'), float('nan'), float('nan'), float('nan'), ok, '-',
                   how + ('; ' + UNMET['wing_shape'] if 'wing_shape' in UNMET else '')))
    levels = [r for r in out if r.key.startswith('wing_r2_') and r.key.endswith('A')
              and r.key != 'wing_r2_0A']
    out.append(Row('wing_table', 'wing raise vs current: every level within 20 %',
                   float('nan'), float('nan'), max(abs(r.error) for r in levels), 0.20,
                   all(r.passed for r in levels), '-', UNMET.get('wing_table', '')))
    return out


def format_rows(card: Sequence[Row], markdown: bool = False) -> str:
    head = ('figure', 'field', 'model', 'error', 'tol', 'pass')
    lines = []

    def num(x: float, unit: str) -> str:
        return '' if x != x else f'{x:.3g} {unit}'

    body = [(r.target, num(r.field, r.unit), num(r.model, r.unit),
             '' if r.error != r.error else f'{r.error * 100:+.0f} %',
             '' if r.tolerance != r.tolerance else f'+-{r.tolerance * 100:.0f} %',
             ('yes' if r.passed else 'NO') + (' (known)' if r.key in UNMET else ''))
            for r in card]
    if markdown:
        lines.append('| ' + ' | '.join(head) + ' |')
        lines.append('| ' + ' | '.join('---' for _ in head) + ' |')
        lines += ['| ' + ' | '.join(b) + ' |' for b in body]
    else:
        w = [max(len(x) for x in col) for col in zip(head, *body)]
        lines += ['  '.join(x.ljust(n) for x, n in zip(row, w)) for row in [head, *body]]
    return '\n'.join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='model_card', description=__doc__.split('\n')[0])
    ap.add_argument('--machine', default='30m', help='machine name or file')
    ap.add_argument('--seeds', type=int_in(1, MAX_SEEDS), default=len(DEFAULT_SEEDS),
                    help=f'terrain seeds 0..N-1 (N in 1..{MAX_SEEDS})')
    ap.add_argument('--markdown', action='store_true', help='a markdown table')
    ns = ap.parse_args(argv)
    try:
        machine = load_machine(ns.machine)
    except MachineError as e:
        print(f'model_card: --machine: {e}', file=sys.stderr)
        return 2
    card = rows(machine, tuple(range(ns.seeds)))
    print(format_rows(card, ns.markdown))
    n_fail = sum(not r.passed for r in card)
    print(f'{len(card) - n_fail} of {len(card)} rows met; not met: '
          + (', '.join(r.key for r in card if not r.passed) or 'none'))
    return 0


if __name__ == '__main__':
    sys.exit(main())
