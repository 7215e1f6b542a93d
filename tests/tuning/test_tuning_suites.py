"""Suites and the two objectives, on constructed metrics."""
from __future__ import annotations

import pytest

from boom_roll_controller.params import ControllerParams
from boom_roll_sim.tuning.errors import SuiteError
from boom_roll_sim.tuning.suites import PENALTY, SUITES, Item, get_suite, score


def _m(r2: float, chassis: float, angle: float = 0.0) -> dict[str, float]:
    return {'std_r2_height_m': r2, 'std_chassis_roll_rad': chassis,
            'std_boom_angle_to_ground_rad': angle}


def test_objectives_are_means_of_per_item_ratios_and_ramp_uses_the_angle():
    items = [Item('sine_3.5deg_4s'), Item('ramp'), Item('wing_raise')]
    base = [_m(0.6, 0.04), _m(9.0, 0.03, angle=0.04), _m(0.12, 0.001)]
    setting = [_m(0.3, 0.044), _m(0.1, 0.03, angle=0.02), _m(0.06, 0.0011)]
    s = score(items, setting, base)
    assert s.height_ratio == pytest.approx((0.5 + 0.5 + 0.5) / 3)
    assert s.chassis_increase == pytest.approx((0.1 + 0.0 + 0.1) / 3)
    assert [i.height_ratio for i in s.items] == pytest.approx([0.5, 0.5, 0.5])


@pytest.mark.parametrize('inc,limit,expected', [
    (0.02, 0.05, 0.8),                       # feasible: just the height ratio
    (0.07, 0.05, 0.8 + PENALTY * 0.02),      # 2 points over the limit
])
def test_scalarised_objective_penalises_only_above_the_limit(inc, limit, expected):
    s = score([Item('wing_raise')], [_m(0.08, 0.01 * (1 + inc))], [_m(0.1, 0.01)])
    assert s.scalarised(limit) == pytest.approx(expected)
    assert s.feasible(limit) == (inc <= limit)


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


def test_full_suite_has_every_scenario_family_of_the_study():
    names = {i.scenario for i in SUITES['full'].tuning}
    assert {'ramp', 'terrain_mild', 'terrain_medium', 'terrain_aggressive', 'wing_raise'} <= names
    assert sum(n.startswith('sine_') for n in names) >= 4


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
