"""The terrain suites a setting is scored on, and the two objectives.

Each suite has a tuning part (what the design and the optimiser see) and a held-out part
(sinusoids of other periods, terrain passes with other seeds) used only for the final check.

Objectives, both relative to constant damping at the default current (0 A) on the same items,
aggregated so that no single scenario can carry them:
- per item, the ratio to 0 A: StDev R2 (ramp: StDev of the boom angle to ground, since the
  ultrasonics go out of range there and the ground under the boom is level), and StDev chassis
  roll;
- per family (all sinusoids are one family; ramp, wing_raise and each terrain class are one
  each), the geometric mean of its items' ratios;
- over the families, the geometric mean with equal weights.
So a family weighs 1/F whatever its item count (six sinusoids do not outvote one ramp), an
item 1/(F n_family), and halving one item's error counts as much as doubling another's (an
arithmetic mean of ratios rewards one large cut more than it punishes many small losses: the
previous aggregate let one sinusoid carry the result). height ratio < 1 = better than 0 A;
chassis increase = the chassis aggregate - 1 (0.05 = the chassis rolls 5 % more), over
CHASSIS_FAMILIES only.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from boom_roll_controller.params import ControllerParams
from boom_roll_sim.batch import Case
from boom_roll_study.tuning.errors import SuiteError

HEIGHT_METRIC = 'std_r2_height_m'
CHASSIS_METRIC = 'std_chassis_roll_rad'
# Scenarios scored on the boom angle to ground instead of R2 (DOMAIN: ultrasonics out of range).
ANGLE_SCORED = {'ramp': 'std_boom_angle_to_ground_rad'}
# Families the chassis objective is taken over. The wing raise has no ground input: its chassis
# roll (0.02 deg StDev at 0 A) is the boom's reaction alone, where +46 % is 0.01 deg, below
# what the GPS resolves and of no consequence in the field; as a ratio it would outweigh every
# terrain pass. Its chassis change is still shown per item in the reports.
NO_CHASSIS_FAMILIES = frozenset({'wing_raise'})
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

    @property
    def family(self) -> str:
        """Aggregation group: 'sine' for every sinusoid, else the scenario name."""
        return 'sine' if self.scenario.startswith('sine_') else self.scenario


def _sines(amplitudes: Sequence[str], periods: Sequence[str]) -> tuple[Item, ...]:
    return tuple(Item(f'sine_{a}deg_{p}s') for a in amplitudes for p in periods)


def _terrain(seeds: Mapping[str, Sequence[int]]) -> tuple[Item, ...]:
    return tuple(Item(t, k) for t, ks in seeds.items() for k in ks)


# Terrain seeds: every 60 s pass at 0 A has its own large chassis events (the profile is
# random; aggressive adds the waterway to every seed), and which pass shows how much the
# trigger gains varies from seed to seed (medium: 0.48-0.92x for the study's field setting over
# seeds 0-7), so the tuning part carries several per class and the held-out part others.
TUNING_TERRAIN = {'terrain_mild': (0, 1, 2), 'terrain_medium': (0, 1, 2, 3),
                  'terrain_aggressive': (0, 1, 2, 3)}
HELDOUT_TERRAIN = {'terrain_mild': (4, 5), 'terrain_medium': (4, 5, 6),
                   'terrain_aggressive': (4, 5, 6)}


@dataclass(frozen=True)
class Suite:
    """Named tuning and held-out items on one machine; max_duration (s) caps every run
    (None = each scenario's own duration; a cap is for smoke tests, it changes the scores)."""

    name: str
    tuning: tuple[Item, ...]
    heldout: tuple[Item, ...]
    machine: str = '30m'
    max_duration: float | None = None

    def cases(self, items: Sequence[Item], params: ControllerParams) -> list[Case]:
        return [Case(scenario=i.scenario, controller=params, seed=i.seed, machine=self.machine,
                     duration=self.max_duration) for i in items]


SUITES: Mapping[str, Suite] = {
    'quick': Suite(
        'quick',
        tuning=_sines(('1.0', '3.5'), ('2', '4')) + (Item('ramp'),)
        + _terrain({'terrain_medium': (0, 1), 'terrain_aggressive': (0, 1)}) + (Item('wing_raise'),),
        heldout=_sines(('2.0', '3.5'), ('3', '5'))
        + _terrain({'terrain_medium': (4,), 'terrain_aggressive': (4,)}) + (Item('wing_raise', 1),)),
    'full': Suite(
        'full',
        tuning=_sines(('1.0', '2.0', '3.5'), ('2', '4')) + (Item('ramp'),)
        + _terrain(TUNING_TERRAIN) + (Item('wing_raise'),),
        heldout=_sines(('1.0', '2.0', '3.5'), ('3', '5'))
        + _terrain(HELDOUT_TERRAIN) + (Item('wing_raise', 1),)),
}


def get_suite(name: str, machine: str = '30m', max_duration: float | None = None) -> Suite:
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
    return Scores(aggregate(per, lambda p: p.height_ratio),
                  aggregate([p for p in per if p.item.family not in NO_CHASSIS_FAMILIES],
                            lambda p: p.chassis / p.chassis_base) - 1.0, per)


def family_weights(items: Sequence[Item]) -> list[float]:
    """Weight of each item in the aggregate: 1 / (number of families x items in its family);
    they sum to 1."""
    count: dict[str, int] = {}
    for i in items:
        count[i.family] = count.get(i.family, 0) + 1
    return [1.0 / (len(count) * count[i.family]) for i in items]


def aggregate(per: Sequence[ItemScore], ratio: Callable[[ItemScore], float]) -> float:
    """Family-weighted geometric mean of `ratio` over `per` (see the module docstring); NaN if
    a ratio is not finite and > 0 (a run without a usable metric), 1.0 for no items."""
    if not per:
        return 1.0
    r = [ratio(p) for p in per]
    if not all(math.isfinite(x) and x > 0 for x in r):
        return math.nan
    return math.exp(sum(w * math.log(x) for w, x in zip(family_weights([p.item for p in per]), r)))
