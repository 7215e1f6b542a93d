"""The model card on the default machine: every field figure, measured as the field did.
The rows the card marks as not met (model_card.UNMET, each with its measured reason in
docs/model.md) are asserted to be exactly the failing rows: nothing is hidden, and a row that
starts to pass (or to fail) must be re-documented."""
from __future__ import annotations

import math

import pytest

from boom_roll_sim import model_card
from boom_roll_sim.identify import FIGURES
from boom_roll_sim.machine import load_machine


@pytest.fixture(scope='module')
def card():
    return model_card.rows()


def test_every_field_figure_has_a_row(card):
    keys = [r.key for r in card]
    assert keys[:len(FIGURES)] == [f.key for f in FIGURES]
    assert {'wing_shape', 'wing_table'} <= set(keys)


def test_pass_is_the_tolerance(card):
    for r in card:
        if r.key in ('wing_shape',):
            continue
        if r.key == 'terrain_chassis_rate_mild':
            assert r.passed == (r.error <= 0.0), r
        elif r.key == 'wing_table':
            assert r.passed == (r.error <= r.tolerance), r
        else:
            assert math.isfinite(r.model), r
            assert r.passed == (abs(r.error) <= r.tolerance), r
            assert r.tolerance == pytest.approx(0.20)


# The exact set is a property of the model on the pinned libraries (`make test`), not of the
# libraries: with Ubuntu 24.04's numpy 1.26 / scipy 1.11 the same seeds give other terrain
# surfaces, and medium-terrain StDev R2 (183.2 vs 191.0 mm against the field's 234 mm) falls
# on the other side of the row's 20 % edge. `make test-noble` leaves the slow tests out.
@pytest.mark.slow
def test_unmet_rows_are_exactly_the_documented_ones(card):
    failing = {r.key for r in card if not r.passed}
    assert failing == set(model_card.UNMET), (failing, set(model_card.UNMET))


def test_card_prints(card, capsys):
    text = model_card.format_rows(card, markdown=True)
    assert text.count('\n') == len(card) + 1


# The bracket's cards as docs/model.md shows them (slow for the same reason as above).
BRACKET_UNMET = {
    '30m_balanced': {'wing_roll_0A', 'terrain_boom_rate_mild', 'terrain_boom_rate_medium'},
    '30m_terrain': {'wing_r2_0A', 'wing_roll_0A', 'wing_rate_0A', 'wing_r2_0.00A',
                    'terrain_chassis_rate_medium', 'wing_shape', 'wing_table'},
    '30m_wing': {'wing_roll_0A', 'wing_rate_0A', 'terrain_chassis_rate_medium',
                 'terrain_boom_rate_mild', 'terrain_boom_rate_medium', 'terrain_r2_medium',
                 'wing_shape'},
}


@pytest.mark.slow
@pytest.mark.parametrize('machine', sorted(BRACKET_UNMET))
def test_the_bracket_cards_miss_exactly_the_documented_rows(machine):
    failing = {r.key for r in model_card.rows(load_machine(machine)) if not r.passed}
    assert failing == BRACKET_UNMET[machine]
