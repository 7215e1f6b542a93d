"""The reading sentences follow the numbers: synthetic numbers both ways, the sentence flips."""
from __future__ import annotations

import math

from boom_roll_study.experiments import verdicts as v


def test_stiff_damper_flips_with_duty_and_distance_to_2a():
    stiff = v.stiff_damper('style 5', 0.98, 0.610, 0.607)
    assert 'fires 98 % of the time' in stiff and 'within 0.5 % of constant 2 A' in stiff
    assert 'acts as a stiff damper' in stiff
    better = v.stiff_damper('style 5', 0.65, 0.458, 0.515)
    assert 'below constant 2 A' in better and 'better than the stiff damper' in better
    assert 'acts as a stiff damper' not in better
    worse = v.stiff_damper('style 5', 0.50, 0.700, 0.515)
    assert 'above constant 2 A' in worse and 'worse than the stiff damper' in worse
    low_duty = v.stiff_damper('style 5', 0.60, 0.516, 0.515)
    assert 'as good as the stiff damper, with less damping' in low_duty


def test_ramp_release_flips():
    same = v.ramp_release('GPS', (-0.38, 0.99), (-0.38, 0.99))
    assert 'changes nothing' in same
    lets_go = v.ramp_release('IMU', (-0.48, 0.68), (-0.44, 0.91))
    assert 'lets go more and cuts more' in lets_go
    lets_go_worse = v.ramp_release('IMU', (-0.30, 0.68), (-0.44, 0.91))
    assert 'lets go more but cuts less' in lets_go_worse


def test_timings_flip():
    flat = v.timings('GPS', {'a': 73.0, 'b': 73.2, 'c': 72.9}, (0.97, 0.99))
    assert 'hardly differ' in flat and 'no timing is better' in flat
    steep = v.timings('IMU', {'a': 74.0, 'b': 74.0, 'c': 37.0}, (0.47, 1.0))
    assert 'the timing matters: c is best' in steep and '47-100 %' in steep
    assert 'still above constant 0 A on average' in steep
    assert 'below constant 0 A on average' in v.timings('IMU', {'a': -10.0, 'b': -30.0},
                                                         (0.5, 0.9))


def test_stiffer_flips_with_sign_and_significance():
    assert 'worse, as in the field' in v.stiffer('terrain_medium', 0.190, 0.230, True)
    assert 'better, the opposite of the field' in v.stiffer('terrain_medium', 0.196, 0.094, True)
    assert 'no significant change' in v.stiffer('terrain_mild', 0.066, 0.067, False)
    assert v.stiffer_word(0.19, 0.23, True) == 'worse'
    assert v.stiffer_word(0.19, 0.09, True) == 'better'
    assert v.stiffer_word(0.19, 0.09, False) == 'no significant change'
    assert v.stiffer_word(math.nan, 0.09, True) == 'no significant change'


def test_terrain_tally_flips():
    allworse = {'mild': 'worse', 'medium': 'worse', 'aggressive': 'worse'}
    assert 'agrees with the field (worse).' in v.terrain_tally(allworse)
    allbetter = {'mild': 'better', 'medium': 'better', 'aggressive': 'better'}
    assert 'contradicts the field' in v.terrain_tally(allbetter)
    mixed = {'mild': 'worse', 'medium': 'no significant change', 'aggressive': 'better'}
    t = v.terrain_tally(mixed)
    assert 'worse on 1 and better on 1 of the 3' in t and 'only on mild' in t
    none = v.terrain_tally({'mild': 'better', 'medium': 'no significant change'})
    assert "does not show the field's finding (worse) on any class" in none


FIELD = {0.0: 107.0, 0.25: 72.0, 0.5: 65.0, 0.75: 58.0, 1.0: 58.0, 1.5: 60.0, 2.0: 63.0}


def test_wing_current_shape_flips():
    like = v.wing_current_shape({0.0: 110, 0.25: 75, 0.5: 66, 0.75: 60, 1.0: 59, 1.5: 61, 2.0: 64},
                                FIELD)
    assert like.count('as on the machine') == 2 and 'unlike' not in like
    linear = v.wing_current_shape({0.0: 116, 0.25: 109, 0.5: 100, 0.75: 90, 1.0: 77, 1.5: 66,
                                   2.0: 58}, FIELD)
    assert 'less than half of it' in linear and linear.count('unlike the machine') == 2
    assert '2 A is better than 1 A' in linear


def test_boom_rate_vs_field_flips():
    assert '2.8x the field' in v.boom_rate_vs_field('medium', 1.19, 0.42)
    assert 'close to the field' in v.boom_rate_vs_field('medium', 0.45, 0.42)


def test_ramp_reading_flips():
    sooner = v.ramp_reading({'GPS': (9.0, 7.0)}, {'GPS': -0.02}, {'GPS': -0.3})
    assert 'ends the oscillation sooner' in sooner and 'hardly moves' in sooner
    assert '-30 % on average' in sooner
    later = v.ramp_reading({'GPS': (7.0, 9.0)}, {'GPS': 0.12}, {'GPS': math.nan})
    assert 'ends the oscillation later' in later and 'rises by 12 %' in later
    assert 'no later peaks' in later


def test_skyhook_lag_flips():
    assert 'makes no difference' in v.skyhook_lag(-0.22, -0.21)
    assert "the GPS chain's lag acting on the law" in v.skyhook_lag(-0.55, -0.22)


def test_raised_lowered_lists():
    s = v.raised_lowered('GPS', ['1deg_2s'], [], 'style 5')
    assert 'raises the error against constant 0 A on 1deg_2s; lowers it on none.' in s


def test_experiment4_covers_every_terrain_class_at_the_summary_currents():
    from boom_roll_study.experiments import constant_current as cc

    assert cc.TERRAINS == ('terrain_mild', 'terrain_medium', 'terrain_aggressive')
    assert set(cc.SUMMARY_CURRENTS) == {0.0, 0.5, 1.0, 2.0}
    assert set(cc.SUMMARY_CURRENTS) <= set(cc.TERRAIN_CURRENTS)
    assert set(cc.FIELD_WING_R2_MM) <= set(cc.WING_CURRENTS)  # the machine comparison runs


def test_paired_test_flips_with_the_seeds():
    from types import SimpleNamespace

    from boom_roll_study.experiments.constant_current import _paired

    def runs(values):
        return [SimpleNamespace(metrics={'k': x}) for x in values]

    soft = runs([0.20, 0.15, 0.27, 0.19, 0.17])
    worse = runs([0.23, 0.17, 0.29, 0.22, 0.19])
    sep, test = _paired(soft, worse, 'k')
    assert sep and 'higher at 2 A on 5 of 5' in test
    mixed = runs([0.23, 0.13, 0.29, 0.17, 0.18])
    sep, test = _paired(soft, mixed, 'k')
    assert not sep and 'paired t-test over 5 seeds' in test
    line = v.stiffer('terrain_medium', 0.196, 0.22, True, test=test)
    assert '(paired t-test over 5 seeds' in line and 'worse, as in the field' in line
