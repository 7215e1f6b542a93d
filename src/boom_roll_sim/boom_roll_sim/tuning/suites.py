"""The terrain suites a setting is scored on, and the two objectives.

Each suite has a tuning part (what the design and the optimiser see) and a held-out part
(sinusoids of other periods, terrain passes with other seeds) used only for the final check.

Objectives, both relative to constant damping at the default current (0 A) on the same items:
- height ratio: mean over the items of StDev R2 / StDev R2 at 0 A (ramp: StDev of the boom
  angle to ground, since the ultrasonics go out of range there and the ground under the boom
  is level); 1.0 = no better than constant damping, lower is better.
- chassis increase: mean over the items of StDev chassis roll / StDev chassis roll at 0 A - 1
  (fraction; 0.05 = the chassis rolls 5 % more).
Means of ratios weight every item the same whatever its size in mm or degrees.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Optional, Sequence

from boom_roll_controller.params import ControllerParams

from ..batch import Case
from .errors import SuiteError

HEIGHT_METRIC = 'std_r2_height_m'
CHASSIS_METRIC = 'std_chassis_roll_rad'
# Scenarios scored on the boom angle to ground instead of R2 (DOMAIN: ultrasonics out of range).
ANGLE_SCORED = {'ramp': 'std_boom_angle_to_ground_rad'}
# Weight of the chassis constraint violation in the scalarised objective: one percentage point
# over the limit costs as much as 0.1 of height ratio, so the optimiser stays feasible.
PENALTY = 10.0


@dataclass(frozen=True)
class Item:
    """One scenario run of a suite: scenario name and seed (terrain profile and sensor noise)."""

    scenario: str
    seed: int = 0

    @property
    def label(self) -> str:
        return self.scenario if self.seed == 0 else f'{self.scenario} (seed {self.seed})'

    @property
    def height_metric(self) -> str:
        return ANGLE_SCORED.get(self.scenario, HEIGHT_METRIC)


def _sines(amplitudes: Sequence[str], periods: Sequence[str]) -> tuple[Item, ...]:
    return tuple(Item(f'sine_{a}deg_{p}s') for a in amplitudes for p in periods)


_TERRAIN = ('terrain_mild', 'terrain_medium', 'terrain_aggressive')


@dataclass(frozen=True)
class Suite:
    """Named tuning and held-out items on one machine; max_duration (s) caps every run
    (None = each scenario's own duration; a cap is for smoke tests, it changes the scores)."""

    name: str
    tuning: tuple[Item, ...]
    heldout: tuple[Item, ...]
    machine: str = '30m'
    max_duration: Optional[float] = None

    def cases(self, items: Sequence[Item], params: ControllerParams) -> list[Case]:
        return [Case(scenario=i.scenario, controller=params, seed=i.seed, machine=self.machine,
                     duration=self.max_duration) for i in items]


SUITES: Mapping[str, Suite] = {
    'quick': Suite(
        'quick',
        tuning=_sines(('1.0', '3.5'), ('2', '4')) + (
            Item('ramp'), Item('terrain_medium'), Item('terrain_aggressive'), Item('wing_raise')),
        heldout=_sines(('2.0', '3.5'), ('3', '5')) + (
            Item('terrain_medium', 1), Item('terrain_aggressive', 1), Item('wing_raise', 1))),
    'full': Suite(
        'full',
        tuning=_sines(('1.0', '2.0', '3.5'), ('2', '4')) + (Item('ramp'),)
        + tuple(Item(t) for t in _TERRAIN) + (Item('wing_raise'),),
        heldout=_sines(('1.0', '2.0', '3.5'), ('3', '5'))
        + tuple(Item(t, s) for s in (1, 2) for t in _TERRAIN) + (Item('wing_raise', 1),)),
}


def get_suite(name: str, machine: str = '30m', max_duration: Optional[float] = None) -> Suite:
    """The suite called `name` ('quick' or 'full') on `machine`. Raises SuiteError."""
    if name not in SUITES:
        raise SuiteError(f'unknown suite {name!r}: allowed {", ".join(SUITES)}')
    if max_duration is not None and not (max_duration > 0 and math.isfinite(max_duration)):
        raise SuiteError(f'max duration {max_duration!r} s invalid: must be > 0')
    s = SUITES[name]
    return Suite(s.name, s.tuning, s.heldout, machine, max_duration)


@dataclass(frozen=True)
class ItemScore:
    """One item: height metric (m or rad, see Item.height_metric) and chassis roll StDev (rad),
    for the setting and for constant damping."""

    item: Item
    height: float
    height_base: float
    chassis: float
    chassis_base: float

    @property
    def height_ratio(self) -> float:
        return self.height / self.height_base

    @property
    def chassis_increase(self) -> float:
        return self.chassis / self.chassis_base - 1.0


@dataclass(frozen=True)
class Scores:
    """The two objectives of one setting on a list of items (see the module docstring)."""

    height_ratio: float
    chassis_increase: float
    items: tuple[ItemScore, ...]

    def scalarised(self, max_chassis_increase: float) -> float:
        """Height ratio plus PENALTY x the chassis increase above the limit (fractions);
        inf when a score is not finite (a run without a usable metric)."""
        j = self.height_ratio + PENALTY * max(0.0, self.chassis_increase - max_chassis_increase)
        return j if math.isfinite(j) else math.inf

    def feasible(self, max_chassis_increase: float) -> bool:
        return self.chassis_increase <= max_chassis_increase


def score(items: Sequence[Item], metrics: Sequence[Mapping[str, float]],
          baseline: Sequence[Mapping[str, float]]) -> Scores:
    """Scores from per-item metrics of a setting and of constant damping (same item order)."""
    if not (len(items) == len(metrics) == len(baseline)) or not items:
        raise SuiteError(f'score needs one metrics dict per item: {len(items)} items, '
                         f'{len(metrics)} metrics, {len(baseline)} baseline')
    per = tuple(ItemScore(i, m[i.height_metric], b[i.height_metric], m[CHASSIS_METRIC],
                          b[CHASSIS_METRIC]) for i, m, b in zip(items, metrics, baseline))
    for p in per:
        if not (p.height_base > 0 and p.chassis_base > 0):
            raise SuiteError(f'{p.item.label}: constant damping gives {p.item.height_metric} = '
                             f'{p.height_base!r}, {CHASSIS_METRIC} = {p.chassis_base!r}: need > 0 '
                             'to score against it (is the run too short?)')
    n = len(per)
    return Scores(sum(p.height_ratio for p in per) / n,
                  sum(p.chassis_increase for p in per) / n, per)
