"""The bracket experiment's tables (experiments.bracket): per machine, family x plant, each
controller's change of StDev R2 and of StDev chassis roll against constant 0 A, mean and worst
over a plant's members, and the estimated preset's targets. Pure: numpy only."""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from boom_roll_study.report.tables import md_table

BASE = 'constant 0 A'
TIE = 0.005      # a change within +0.5 % of 0 A is a tie
BEST_SLACK = 0.02  # no more than 2 % above the best constant
CHASSIS_LIMIT = 0.10  # chassis roll no more than +10 %
R2, CHASSIS, CURRENT = 0, 1, 2  # the value tuple's fields: m (ramp: rad), rad, A


@dataclass(frozen=True)
class Results:
    """(machine, plant, member, controller, family) -> (StDev R2 m, or on the ramp StDev boom
    angle to ground rad; StDev chassis roll rad; mean current A)."""

    values: dict[tuple[str, ...], tuple[float, ...]]

    def axis(self, i: int, **fixed: str) -> list[str]:
        names = ('machine', 'plant', 'member', 'controller', 'family')
        sel = [k for k in self.values if all(k[names.index(n)] == v for n, v in fixed.items())]
        return list(dict.fromkeys(k[i] for k in sel))

    def changes(self, mach: str, plant: str, ctl: str, fam: str, field: int = R2,
                ref: str = BASE) -> list[float]:
        """Each member's relative change of `ctl` against `ref` on the same member."""
        out = []
        for mem in self.axis(2, machine=mach, plant=plant):
            a = self.values.get((mach, plant, mem, ctl, fam))
            b = self.values.get((mach, plant, mem, ref, fam))
            if a is not None and b is not None:
                out.append(a[field] / b[field] - 1.0)
        return out

    def best_constant(self, mach: str, plant: str, fam: str) -> str:
        """The constant current with the least StDev R2, mean over the plant's members."""
        consts = [c for c in self.axis(3, machine=mach, plant=plant) if c.startswith('constant ')]
        means = {c: float(np.mean([v[R2] for k, v in self.values.items()
                                   if k[:2] == (mach, plant) and k[3:] == (c, fam)]))
                 for c in consts}
        return min(means, key=lambda c: means[c])


def _mw(ch: Sequence[float], digits: int = 1) -> str:
    if not ch:
        return '-'
    return f'{100 * np.mean(ch):+.{digits}f} / {100 * max(ch):+.{digits}f}'


def _estimated(ctls: Sequence[str]) -> list[str]:
    return [c for c in ctls if c.startswith('estimated')]


def verdict(vs0: Sequence[float], vs_best: Sequence[float], chassis: Sequence[float]) -> str:
    """'meets' or what it misses (worst over the members)."""
    miss = []
    w0 = max(vs0)
    if w0 >= TIE:
        miss.append('above 0 A')
    elif w0 >= 0.0:
        miss.append('tie with 0 A')
    if max(vs_best) > BEST_SLACK:
        miss.append('> best constant + 2 %')
    if max(chassis) > CHASSIS_LIMIT:
        miss.append('chassis > +10 %')
    return 'meets' if not miss else ', '.join(miss)


def _value(mach: str, plant: str, fam: str, res: Results) -> str:
    v = res.values.get((mach, plant, 'nominal', BASE, fam))
    if v is None:
        return '-'
    return f'{math.degrees(v[R2]):.3f} deg' if fam == 'ramp' else f'{v[R2] * 1e3:.0f} mm'


def machine_tables(res: Results, mach: str) -> str:
    plants = res.axis(1, machine=mach)
    ctls = [c for c in res.axis(3, machine=mach) if c != BASE]
    others = [c for c in ctls if not c.startswith('constant ')]
    fams = res.axis(4, machine=mach)
    n = len(res.axis(2, machine=mach, plant=plants[0]))
    head = ['plant', 'family', '0 A (nominal)', 'best constant', *others]
    rows, checks, chassis = [], [], []
    for p in plants:
        for f in fams:
            best = res.best_constant(mach, p, f)
            rows.append([p, f, _value(mach, p, f, res),
                         f'{best[len("constant "):]}: {_mw(res.changes(mach, p, best, f))}',
                         *(_mw(res.changes(mach, p, c, f)) for c in others)])
            chassis.append([p, f, *(_mw(res.changes(mach, p, c, f, CHASSIS)) for c in others),
                            _mw(res.changes(mach, p, best, f, CHASSIS))])
            for e in _estimated(ctls):
                vs0, vsb = res.changes(mach, p, e, f), res.changes(mach, p, e, f, ref=best)
                ch = res.changes(mach, p, e, f, CHASSIS)
                checks.append([p, f, e, _mw(vs0), _mw(vsb), _mw(ch), verdict(vs0, vsb, ch)])
    text = [f'### machine {mach}: StDev R2 (ramp: boom angle to ground), change against '
            f'constant 0 A, mean / worst over {n} plant(s) each (nominal + ensemble), %',
            md_table(head, rows),
            f'\n### machine {mach}: StDev chassis roll, change against constant 0 A, mean / worst, %',
            md_table(['plant', 'family', *others, 'best constant'], chassis),
            f'\n### machine {mach}: targets (worst over the members: below 0 A, within 2 % of the '
            'best constant, chassis roll within +10 %)',
            md_table(['plant', 'family', 'controller', 'vs 0 A', 'vs best constant',
                      'chassis roll vs 0 A', 'verdict'], checks)]
    return '\n'.join(text)


def tables(res: Results) -> str:
    """Every machine's tables, in the order the results hold them."""
    return '\n\n'.join(machine_tables(res, m) for m in res.axis(0))
