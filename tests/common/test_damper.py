"""The MR damper table, both ways."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_common.damper import (
    CURRENT_TABLE_A,
    RATE_TABLE_NS_M,
    current_to_rate,
    rate_to_current,
    rate_to_current_one,
)


@pytest.mark.parametrize('current, rate', list(zip(CURRENT_TABLE_A, RATE_TABLE_NS_M)))
def test_table_points_both_ways(current: float, rate: float) -> None:
    assert current_to_rate(current) == pytest.approx(rate)
    assert rate_to_current(rate) == pytest.approx(current)


@pytest.mark.parametrize('current, rate', [
    (0.125, 9e3),          # halfway 0 -> 0.25 A
    (1.25, 78.5e3),        # halfway 1.0 -> 1.5 A
    (1.75, 108e3),
])
def test_linear_between_points(current: float, rate: float) -> None:
    assert current_to_rate(current) == pytest.approx(rate)
    assert rate_to_current(rate) == pytest.approx(current)


@pytest.mark.parametrize('current, rate', [
    (-1.0, 5e3), (3.0, 123e3), (math.inf, 123e3), (-math.inf, 5e3), (math.nan, 5e3),
])
def test_current_clamped(current: float, rate: float) -> None:
    assert current_to_rate(current) == pytest.approx(rate)


@pytest.mark.parametrize('rate, current', [
    (0.0, 0.0), (1e6, 2.0), (math.nan, 0.0), (math.inf, 2.0), (-math.inf, 0.0),
])
def test_rate_clamped(rate: float, current: float) -> None:
    assert rate_to_current(rate) == pytest.approx(current)


def test_arrays_round_trip() -> None:
    currents = np.linspace(0.0, 2.0, 41)
    rates = current_to_rate(currents)
    assert isinstance(rates, np.ndarray) and rates.shape == (41,)
    assert np.all(np.diff(rates) > 0)
    np.testing.assert_allclose(rate_to_current(rates), currents, atol=1e-12)


def test_scalar_in_scalar_out() -> None:
    assert isinstance(current_to_rate(1.0), float)
    assert isinstance(rate_to_current(64e3), float)


def test_the_scalar_form_is_the_array_forms_bits() -> None:
    rng = np.random.default_rng(0)
    table = np.array(RATE_TABLE_NS_M)
    rates = np.concatenate([rng.uniform(-1e4, 140e3, 20_000), table, np.nextafter(table, 0.0),
                            np.nextafter(table, np.inf), [math.nan, math.inf, -math.inf, 0.0, -0.0]])
    expected = rate_to_current(rates)
    got = np.array([rate_to_current_one(float(r)) for r in rates])
    assert got.tobytes() == expected.tobytes()
