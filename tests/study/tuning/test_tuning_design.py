"""The design: boxes from the controller's specs, seeded Latin hypercube, settings -> params."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_common.damper import current_to_rate
from boom_roll_controller.params import CHASSIS_STYLES, SPECS, ControllerParams
from boom_roll_study.tuning.design import DIM_NAMES, RATE_DIM, SEARCH_CAPS, USED_DIMS, latin_hypercube, search_space
from boom_roll_study.tuning.errors import SearchSpaceError


def test_boxes_come_from_the_parameter_specs():
    space = search_space()
    for d in space.dims:
        if d.name == RATE_DIM:
            spec = SPECS['triggered_current']
            assert (d.lo, d.hi) == (current_to_rate(spec.min) / 1e3, current_to_rate(spec.max) / 1e3)
        else:
            spec = SPECS[d.name]
            assert d.lo == spec.min
            assert d.hi == min(spec.max, SEARCH_CAPS.get(d.name, math.inf))
            assert d.unit == spec.unit
    assert space.styles == CHASSIS_STYLES


@pytest.mark.parametrize('n,seed', [(1, 0), (12, 3), (60, 11)])
def test_samples_stay_inside_the_boxes_and_validate(n, seed):
    space = search_space()
    settings = latin_hypercube(space, n, seed)
    assert len(settings) == n
    for s in settings:
        for d, v in zip(space.dims, s.values):
            assert d.lo <= v <= d.hi
        p = s.params()
        assert isinstance(p, ControllerParams) and p.style == s.style
        assert SPECS['triggered_current'].min <= p.triggered_current <= SPECS['triggered_current'].max


def test_latin_hypercube_is_stratified_in_every_dim_and_in_style():
    n = 36
    space = search_space()
    settings = latin_hypercube(space, n, seed=5)
    u = np.array([space.unit(s) for s in settings])
    for k in range(len(DIM_NAMES)):
        # Latin hypercube: exactly one sample per 1/n stratum of every axis.
        strata = np.floor(np.clip(u[:, k], 0, 1 - 1e-12) * n).astype(int)
        assert sorted(strata) == list(range(n))
    counts = {st: sum(s.style == st for s in settings) for st in CHASSIS_STYLES}
    assert set(counts.values()) == {n // len(CHASSIS_STYLES)}


def test_same_seed_same_design_other_seed_other_design():
    space = search_space()
    a, b, c = (latin_hypercube(space, 20, seed) for seed in (7, 7, 8))
    assert a == b
    assert a != c


def test_narrowed_range_is_respected():
    space = search_space(styles=('5',), ranges={'hold_time': (0.2, 0.8), RATE_DIM: (60.0, 123.0)})
    for s in latin_hypercube(space, 30, 1):
        assert 0.2 <= s.get('hold_time') <= 0.8
        assert 60.0 <= s.get(RATE_DIM) <= 123.0
        assert s.params().triggered_rate >= 59.9e3


def test_skyhook_setting_leaves_unused_dims_at_their_defaults():
    space = search_space(styles=('skyhook',))
    s = space.setting('skyhook', [0.5, 0.9, 0.9, 0.9, 0.5])
    p = s.params()
    d = ControllerParams()
    assert (p.hold_time, p.ramp_time, p.chassis_rate_deadband) == (
        d.hold_time, d.ramp_time, d.chassis_rate_deadband)
    assert p.severity_gate == pytest.approx(s.get('severity_gate'), abs=1e-5)
    assert USED_DIMS['skyhook'] == (RATE_DIM, 'severity_gate')
    assert 'hold' not in s.label()


@pytest.mark.parametrize('kwargs,match', [
    (dict(styles=('constant',)), r"styles \['constant'\] invalid: allowed .*2, 3, 4, 5, 6, skyhook"),
    (dict(styles=()), r'styles \[\] invalid'),
    (dict(ranges={'wing_hold_time': (0, 1)}), r"unknown search dimension\(s\) \['wing_hold_time'\]"),
    (dict(ranges={'hold_time': (1.0, 11.0)}), r"range of 'hold_time' = \[1, 11\] invalid: .*\[0, 10\] s"),
    (dict(ranges={'ramp_time': (1.0, 0.5)}), r"range of 'ramp_time' = \[1, 0.5\] invalid: need lo < hi"),
    (dict(ranges={RATE_DIM: (1.0, 50.0)}), r"range of 'triggered_rate_kNs_m' = \[1, 50\] invalid: .*\[5, 123\]"),
])
def test_bad_search_space_is_refused(kwargs, match):
    with pytest.raises(SearchSpaceError, match=match):
        search_space(**kwargs)


def test_bad_sample_count_and_style_are_refused():
    space = search_space(styles=('5',))
    with pytest.raises(SearchSpaceError, match='number of samples 0 invalid'):
        latin_hypercube(space, 0, 0)
    with pytest.raises(SearchSpaceError, match=r"style '2' not in the search space: allowed 5"):
        space.setting('2', [0.5] * 5)


@pytest.mark.parametrize('params,styles,expected', [
    (ControllerParams(style='5', triggered_current=2.0, hold_time=0.5, ramp_time=0.5),
     CHASSIS_STYLES, ('5', (123.0, 0.5, 0.5, 0.0, 0.0))),
    (ControllerParams(style='5', triggered_current=2.0, hold_time=0.5), ('2', '3'), None),
    (ControllerParams(style='5', triggered_current=2.0, hold_time=5.0), CHASSIS_STYLES, None),
    (ControllerParams(style='5', triggered_current=2.0, filter='lowlag'), CHASSIS_STYLES, None),
], ids=['study-style5', 'style-not-searched', 'hold-outside-box', 'other-param-differs'])
def test_setting_of_a_known_params_set(params, styles, expected):
    s = search_space(styles).setting_of(params)
    if expected is None:
        assert s is None
    else:
        assert (s.style, s.values) == (expected[0], pytest.approx(expected[1], abs=0.05))
        assert s.params() == params
