"""Suites and the two objectives, on constructed metrics."""
from __future__ import annotations

import math

import pytest

from boom_roll_controller.params import ControllerParams
from boom_roll_study.tuning.errors import SuiteError
from boom_roll_study.tuning.suites import PENALTY, SUITES, Item, family_weights, get_suite, score


def _m(r2: float, chassis: float, angle: float = 0.0) -> dict[str, float]:
    return {'std_r2_height_m': r2, 'std_chassis_roll_rad': chassis,
            'std_boom_angle_to_ground_rad': angle}


def test_objectives_are_family_weighted_geometric_means_and_ramp_uses_the_angle():
    items = [Item('sine_3.5deg_4s'), Item('sine_1.0deg_2s'), Item('ramp'), Item('wing_raise')]
    base = [_m(0.6, 0.04), _m(0.04, 0.01), _m(9.0, 0.03, angle=0.04), _m(0.12, 0.001)]
    setting = [_m(0.15, 0.044), _m(0.08, 0.01), _m(0.1, 0.03, angle=0.02), _m(0.06, 0.0015)]
    s = score(items, setting, base)
    # sines: sqrt(0.25 * 2.0); ramp 0.5 (the angle, not R2); wing 0.5; one third each.
    sine = math.sqrt(0.25 * 2.0)
    assert s.height_ratio == pytest.approx((sine * 0.5 * 0.5) ** (1 / 3))
    assert [i.height_ratio for i in s.items] == pytest.approx([0.25, 2.0, 0.5, 0.5])
    # Chassis without the wing raise (+50 % of a tiny roll): sines sqrt(1.1 * 1.0), ramp 1.0.
    assert s.chassis_increase == pytest.approx(math.sqrt(math.sqrt(1.1)) - 1.0)


@pytest.mark.parametrize('ratios,expected', [
    # One large cut among many items of one family cannot carry the aggregate.
    ({'sine': [0.2] + [1.0] * 5, 'ramp': [1.0], 'terrain_medium': [1.0] * 4},
     0.2 ** (1 / 18)),
    # Halving one family and doubling another cancel.
    ({'ramp': [0.5], 'wing_raise': [2.0]}, 1.0),
    # A family's weight does not grow with its item count.
    ({'sine': [0.5] * 6, 'ramp': [1.0]}, 0.5 ** 0.5),
])
def test_aggregate_weights_families_not_items(ratios, expected):
    names = {'sine': 'sine_1.0deg_{}s', 'ramp': 'ramp', 'wing_raise': 'wing_raise',
             'terrain_medium': 'terrain_medium'}
    items, setting, base = [], [], []
    for fam, rs in ratios.items():
        for k, r in enumerate(rs):
            items.append(Item(names[fam].format(k + 2), seed=k if fam != 'sine' else 0))
            base.append(_m(0.1, 0.01, angle=0.1))
            setting.append(_m(0.1 * r, 0.01, angle=0.1 * r))
    assert score(items, setting, base).height_ratio == pytest.approx(expected)


def test_family_weights_sum_to_one_per_suite():
    for suite in SUITES.values():
        for part in (suite.tuning, suite.heldout):
            w = family_weights(part)
            assert sum(w) == pytest.approx(1.0)
            fams = {i.family for i in part}
            for f in fams:
                share = sum(x for x, i in zip(w, part) if i.family == f)
                assert share == pytest.approx(1 / len(fams))


@pytest.mark.parametrize('inc,limit,expected', [
    (0.02, 0.05, 0.8),                       # feasible: just the height ratio
    (0.07, 0.05, 0.8 + PENALTY * 0.02),      # 2 points over the limit
])
def test_scalarised_objective_penalises_only_above_the_limit(inc, limit, expected):
    s = score([Item('terrain_medium')], [_m(0.08, 0.01 * (1 + inc))], [_m(0.1, 0.01)])
    assert s.scalarised(limit) == pytest.approx(expected)
    assert s.feasible(limit) == (inc <= limit)


def test_wing_raise_chassis_is_left_out_of_the_chassis_objective():
    items = [Item('terrain_medium'), Item('wing_raise')]
    s = score(items, [_m(0.1, 0.0102), _m(0.1, 0.0015)], [_m(0.1, 0.01), _m(0.1, 0.001)])
    assert s.chassis_increase == pytest.approx(0.02)
    assert s.items[1].chassis_increase == pytest.approx(0.5)


def test_nan_score_is_infinitely_bad():
    s = score([Item('wing_raise')], [_m(float('nan'), 0.01)], [_m(0.1, 0.01)])
    assert s.scalarised(0.05) == float('inf')


@pytest.mark.parametrize('name', sorted(SUITES))
def test_held_out_items_are_not_tuning_items(name):
    suite = SUITES[name]
    assert not set(suite.tuning) & set(suite.heldout)
    held_sines = {i.scenario for i in suite.heldout if i.scenario.startswith('sine_')}
    assert held_sines and not held_sines & {i.scenario for i in suite.tuning}
    assert any(i.seed != 0 and i.scenario.startswith('terrain_') for i in suite.heldout)


def test_full_suite_has_every_scenario_family_and_several_terrain_seeds():
    tuning = SUITES['full'].tuning
    names = {i.scenario for i in tuning}
    assert {'ramp', 'terrain_mild', 'terrain_medium', 'terrain_aggressive', 'wing_raise'} <= names
    assert sum(n.startswith('sine_') for n in names) >= 4
    for t in ('terrain_mild', 'terrain_medium', 'terrain_aggressive'):
        assert len({i.seed for i in tuning if i.scenario == t}) >= 3
    held = SUITES['full'].heldout
    for t in ('terrain_medium', 'terrain_aggressive'):
        assert len({i.seed for i in held if i.scenario == t}) >= 2


def test_suite_cases_carry_machine_seed_and_duration_cap():
    suite = get_suite('quick', machine='36m', max_duration=4.0)
    p = ControllerParams(style='5')
    cases = suite.cases(suite.heldout, p)
    assert [(c.scenario, c.seed) for c in cases] == [(i.scenario, i.seed) for i in suite.heldout]
    assert {c.machine for c in cases} == {'36m'} and {c.duration for c in cases} == {4.0}
    assert all(c.controller is p for c in cases)


@pytest.mark.parametrize('call,match', [
    (lambda: get_suite('huge'), r"unknown suite 'huge': allowed quick, full"),
    (lambda: get_suite('quick', max_duration=0.0), r'max duration 0.0 s invalid: must be > 0'),
    (lambda: score([Item('ramp')], [], [_m(1, 1)]), r'one metrics dict per item: 1 items, 0 metrics'),
    (lambda: score([Item('wing_raise')], [_m(0.1, 0.01)], [_m(0.0, 0.01)]),
     r"wing_raise: constant damping gives std_r2_height_m = 0.0.*need > 0"),
])
def test_errors(call, match):
    with pytest.raises(SuiteError, match=match):
        call()
