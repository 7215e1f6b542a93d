"""One tuning study: design, evaluation, Pareto front, local optimisation, held-out check.

    result = run_study(StudyConfig(samples=200, seed=0, suite='full'), Evaluator(cache))

Everything follows from the config (the seed fixes the design, the suite fixes the terrain
seeds), so the same config gives the same result, and, with a cache, costs nothing the second
time.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from boom_roll_controller.params import CHASSIS_STYLES, ControllerParams
from boom_roll_study.tuning.design import DIM_NAMES, USED_DIMS, SearchSpace, Setting, latin_hypercube, search_space
from boom_roll_study.tuning.errors import SearchSpaceError
from boom_roll_study.tuning.evaluate import Evaluator
from boom_roll_study.tuning.optimise import StartResult, minimise_batched
from boom_roll_study.tuning.pareto import pareto_front
from boom_roll_study.tuning.suites import Item, Scores, Suite, get_suite, score

BASELINE_NAME = 'constant 0 A'
# The study's own settings, the yardstick for the tuned one, and a stiff damper.
REFERENCES: Mapping[str, ControllerParams] = {
    'study style 5 field (2.0 A, hold 0.5 s, ramp 0.1 s, dead band 0.5 deg/s)': ControllerParams(
        style='5', triggered_current=2.0, hold_time=0.5, ramp_time=0.1,
        chassis_rate_deadband=round(math.radians(0.5), 6)),
    'study style 5 (2.0 A, hold 0.5 s, ramp 0.5 s, no dead band)': ControllerParams(
        style='5', triggered_current=2.0, hold_time=0.5, ramp_time=0.5),
    # Not a trigger: shows whether a trigger does more than a stiff damper would (with the GPS
    # style 5 fires nearly all the time, docs/model.md). Not a candidate (style not searched).
    'constant 2.0 A': ControllerParams(style='constant', default_current=2.0),
}


# Objective difference below which two settings count as equal: 0.1 % of height ratio, far
# below the spread between terrain seeds (tens of %).
TIE = 1e-3


@dataclass(frozen=True)
class StudyConfig:
    """What a study does. max_chassis_increase is a fraction (0.05 = 5 %)."""

    samples: int = 200
    seed: int = 0
    suite: str = 'full'
    machine: str = '30m'
    max_chassis_increase: float = 0.05
    styles: tuple[str, ...] = CHASSIS_STYLES
    ranges: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    starts: int = 3
    opt_evals: int = 40
    max_duration: float | None = None


@dataclass(frozen=True)
class Point:
    """One evaluated setting: where it came from ('sample', 'study' (one of REFERENCES) or
    'optimiser'), its scores."""

    setting: Setting
    params: ControllerParams
    scores: Scores
    origin: str


@dataclass(frozen=True)
class StudyResult:
    config: StudyConfig
    suite: Suite
    space: SearchSpace
    points: tuple[Point, ...]
    front: tuple[int, ...]
    starts: tuple[StartResult, ...]
    optimiser_style: str
    chosen: int
    references: Mapping[str, Scores]
    heldout: Mapping[str, Scores]
    evaluated: int
    reused: int

    @property
    def best(self) -> Point:
        return self.points[self.chosen]


def _score_many(ev: Evaluator, suite: Suite, items: Sequence[Item],
                params: Sequence[ControllerParams], desc: str) -> list[Scores]:
    """Scores of each params on `items`, all in one evaluator call (baseline first)."""
    base = ControllerParams(style='constant')
    allp = [base] + list(params)
    cases = [c for p in allp for c in suite.cases(items, p)]
    m = ev.metrics(cases, desc=desc)
    k = len(items)
    rows = [m[i * k:(i + 1) * k] for i in range(len(allp))]
    return [score(items, r, rows[0]) for r in rows[1:]]


def choose(points: Sequence[Point], objective: np.ndarray) -> int:
    """Index of the chosen point: the lowest objective, except that a study setting within
    TIE of it wins (on a plateau, e.g. a trigger that fires all the time whatever its hold, the
    optimiser's last digit is no reason to replace the known setting)."""
    best = int(np.argmin(objective))
    ties = [i for i, pt in enumerate(points)
            if pt.origin == 'study' and objective[i] <= objective[best] + TIE]
    return min(ties, key=lambda i: objective[i]) if ties else best


def run_study(config: StudyConfig, evaluator: Evaluator | None = None) -> StudyResult:
    """Run the study of `config`; `evaluator` carries the cache and progress settings."""
    ev = evaluator or Evaluator()
    ev0, re0 = ev.evaluated, ev.reused
    if config.starts < 0 or config.opt_evals < 0:
        raise SearchSpaceError(f'starts {config.starts} and optimiser evaluations '
                               f'{config.opt_evals} must be >= 0')
    suite = get_suite(config.suite, config.machine, config.max_duration)
    space = search_space(config.styles, config.ranges)
    limit = config.max_chassis_increase
    settings = latin_hypercube(space, config.samples, config.seed)
    params = [s.params() for s in settings]
    ref_names = list(REFERENCES)
    scored = _score_many(ev, suite, suite.tuning, [REFERENCES[n] for n in ref_names] + params,
                         desc='design')
    references = {BASELINE_NAME: Scores(1.0, 0.0, ())}
    references.update(dict(zip(ref_names, scored[:len(ref_names)])))
    points = [Point(s, p, sc, 'sample') for s, p, sc in zip(settings, params,
                                                            scored[len(ref_names):])]
    # The study's settings are candidates too (already scored): a Latin hypercube rarely lands
    # on a corner such as dead band 0 and gate 0, and a tuned setting worse than a known one on
    # its own suite would be no result. They can also be optimiser starts.
    for n, sc in zip(ref_names, scored[:len(ref_names)]):
        ref_setting = space.setting_of(REFERENCES[n])
        if ref_setting is not None:
            points.append(Point(ref_setting, REFERENCES[n], sc, 'study'))

    j = np.array([pt.scores.scalarised(limit) for pt in points])
    style = points[int(np.argmin(j))].setting.style
    same = [i for i in np.argsort(j, kind='stable') if points[i].setting.style == style]
    starts_idx = same[:config.starts]
    starts: list[StartResult] = []
    if starts_idx and config.opt_evals > 0:
        rounds = [0]
        # Only the dims the style reads are searched; the rest do not reach the params.
        used = [k for k, n in enumerate(DIM_NAMES) if n in USED_DIMS[style]]

        def _embed(x: np.ndarray) -> np.ndarray:
            full = np.zeros(len(DIM_NAMES))
            full[used] = x
            return full
        seen = {pt.params for pt in points}

        def evaluate_many(xs: list[np.ndarray]) -> list[float]:
            rounds[0] += 1
            ss = [space.setting(style, _embed(x)) for x in xs]
            ps = [s.params() for s in ss]
            sc = _score_many(ev, suite, suite.tuning, ps, desc=f'optimiser {rounds[0]}')
            for s, p, c in zip(ss, ps, sc):
                # Nelder-Mead revisits its start and rounding merges near points: one row each.
                if p not in seen:
                    seen.add(p)
                    points.append(Point(s, p, c, 'optimiser'))
            return [c.scalarised(limit) for c in sc]

        starts = minimise_batched(evaluate_many, [space.unit(points[i].setting)[used]
                                                  for i in starts_idx], config.opt_evals)

    j_all = np.array([pt.scores.scalarised(limit) for pt in points])
    chosen = choose(points, j_all)
    obj = np.array([[pt.scores.height_ratio, pt.scores.chassis_increase] for pt in points])
    front = tuple(int(i) for i in pareto_front(obj))

    held_names = ['tuned'] + [BASELINE_NAME] + ref_names
    held_params = [points[chosen].params, ControllerParams(style='constant')] + \
        [REFERENCES[n] for n in ref_names]
    held = _score_many(ev, suite, suite.heldout, held_params, desc='held-out')
    heldout = dict(zip(held_names, held))
    return StudyResult(config, suite, space, tuple(points), front, tuple(starts), style, chosen,
                       references, heldout, ev.evaluated - ev0, ev.reused - re0)
