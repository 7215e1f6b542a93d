"""Statistics against textbook values: CI, one-way ANOVA, Tukey HSD letters."""
from __future__ import annotations

import math

import pytest

from boom_roll_study.report.errors import StatsError
from boom_roll_study.report.stats import compare_groups, letter_display, one_way_anova, summarize

# McDonald, Handbook of Biological Statistics: Mytilus trossulus AAM length / total length at
# five locations; the book gives F(4, 34) = 7.12, P = 2.8e-4.
MUSSELS = {
    'tillamook': [0.0571, 0.0813, 0.0831, 0.0976, 0.0817, 0.0859, 0.0735, 0.0659, 0.0923, 0.0836],
    'newport': [0.0873, 0.0662, 0.0672, 0.0819, 0.0749, 0.0649, 0.0835, 0.0725],
    'petersburg': [0.0974, 0.1352, 0.0817, 0.1016, 0.0968, 0.1064, 0.105],
    'magadan': [0.1033, 0.0915, 0.0781, 0.0685, 0.0677, 0.0697, 0.0764, 0.0689],
    'tvarminne': [0.0703, 0.1026, 0.0956, 0.0973, 0.1039, 0.1045],
}
# Hollander & Wolfe (the scipy.stats.tukey_hsd docs example): Tukey HSD p 0.014 (0-1) and
# 0.980 (0-2); 1-2 is significant too: group 1 differs from both others, which do not differ.
HW = {'g0': [24.5, 23.5, 26.4, 27.1, 29.9], 'g1': [28.4, 34.2, 29.5, 32.2, 30.1],
      'g2': [26.1, 28.3, 24.3, 26.2, 27.8]}


def test_anova_matches_the_textbook():
    res = one_way_anova(MUSSELS)
    assert res.f == pytest.approx(7.12, abs=0.005)
    assert res.p == pytest.approx(2.8e-4, rel=0.02)
    assert (res.df_between, res.df_within) == (4, 34)


def test_confidence_interval_uses_the_t_distribution():
    # mean 5, s = sqrt(32/7), t(0.975, 7) = 2.365 (tables): half width 1.787
    s = summarize('x', [2, 4, 4, 4, 5, 5, 7, 9])
    assert (s.n, s.mean) == (8, 5.0)
    assert s.sigma == pytest.approx(math.sqrt(32 / 7))
    assert s.ci_half_width == pytest.approx(2.365 * math.sqrt(32 / 7) / math.sqrt(8), rel=1e-3)
    assert s.ci_low == pytest.approx(5.0 - s.ci_half_width)


def test_tukey_letters_on_the_textbook_case():
    c = compare_groups(HW)
    assert c.tukey_p[0, 1] == pytest.approx(0.014, abs=0.001)
    assert c.tukey_p[0, 2] == pytest.approx(0.980, abs=0.001)
    assert c.tukey_p[1, 2] < 0.05
    assert c.letters == {'g1': 'a', 'g0': 'b', 'g2': 'b'}


def test_letters_of_clearly_separated_and_overlapping_groups():
    groups = {'low': [1.0, 1.1, 0.9, 1.05], 'mid': [5.0, 5.1, 4.9, 5.05],
              'mid2': [5.05, 5.15, 4.95, 5.0], 'high': [9.0, 9.1, 8.9, 9.05]}
    c = compare_groups(groups)
    assert c.letters == {'high': 'a', 'mid': 'b', 'mid2': 'b', 'low': 'c'}
    assert c.anova is not None and c.anova.p < 1e-6


def test_letter_display_keeps_an_intermediate_group_in_two_letters():
    # a differs from c only: b shares a letter with each
    means = {'a': 3.0, 'b': 2.0, 'c': 1.0}
    assert letter_display(means, {('a', 'c'): True}) == {'a': 'a', 'b': 'ab', 'c': 'b'}


def test_noise_free_groups_differ_whenever_their_means_do():
    c = compare_groups({'x': [1.0, 1.0], 'y': [2.0, 2.0], 'z': [1.0, 1.0]})
    assert c.anova is None
    assert c.letters == {'y': 'a', 'x': 'b', 'z': 'b'}


@pytest.mark.parametrize('call,match', [
    (lambda: summarize('empty', [float('nan')]), "group 'empty': no finite values"),
    (lambda: one_way_anova({'only': [1.0, 2.0]}), 'at least 2 groups'),
    (lambda: one_way_anova({'a': [1.0, 2.0], 'b': [3.0]}), "group 'b': ANOVA needs at least 2"),
    (lambda: compare_groups(HW, alpha=1.5), 'alpha = 1.5'),
    (lambda: summarize('x', [1, 2], confidence=0.0), 'confidence = 0.0'),
])
def test_errors_name_the_group_or_value(call, match):
    with pytest.raises(StatsError, match=match):
        call()


def test_single_replicates_give_no_test_and_one_letter():
    c = compare_groups({'a': [1.0], 'b': [2.0]})
    assert c.anova is None and c.tukey_p is None
    assert c.letters == {'a': 'a', 'b': 'a'}
    assert math.isnan(c.summaries[0].sigma)
