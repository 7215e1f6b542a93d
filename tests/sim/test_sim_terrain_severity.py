"""Terrain passes against the study's field severity figures (docs/field_figures.md), at 0 A with the
production height control on, metrics as the study computed them (study_metrics: 10 Hz,
MA5, difference, MA5; R2 from the ultrasonic readings, as in the field)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_controller.params import ControllerParams as P
from boom_roll_sim.batch import Case, run_batch

NAMES = ('terrain_mild', 'terrain_medium', 'terrain_aggressive')
SEEDS = (0, 1, 2, 3)  # terrain and noise realisations; the StDevs vary about 10 % between seeds
DEG = math.pi / 180.0


@pytest.fixture(scope='module')
def severity():
    """{scenario: {metric: mean over SEEDS}}."""
    cases = [Case(n, P(), seed=s) for n in NAMES for s in SEEDS]
    res = run_batch(cases)
    out: dict[str, dict[str, float]] = {}
    for n in NAMES:
        ms = [r.metrics for r in res if r.case.scenario == n]
        out[n] = {k: float(np.mean([m[k] for m in ms])) for k in ms[0]}
    return out


def test_severity_ordering_mild_below_medium_about_aggressive(severity):
    rate = {n: severity[n]['std_chassis_roll_rate_rad_s'] for n in NAMES}
    assert rate['terrain_mild'] < 0.5 * rate['terrain_medium'], rate
    # field: aggressive 1.04 vs medium 0.94 deg/s, +11 %
    assert 1.0 < rate['terrain_aggressive'] / rate['terrain_medium'] < 1.3, rate
    boom = {n: severity[n]['std_boom_roll_rate_rad_s'] for n in NAMES}
    assert boom['terrain_mild'] < 0.5 * boom['terrain_medium'], boom  # field 0.15 / 0.42


@pytest.mark.parametrize('name,metric,field,factor', [
    ('terrain_medium', 'std_chassis_roll_rate_rad_s', 0.94 * DEG, 1.5),
    ('terrain_aggressive', 'std_chassis_roll_rate_rad_s', 1.04 * DEG, 1.5),
    ('terrain_medium', 'std_r2_height_m', 0.234, 1.5),  # docs/field_figures.md: 234 mm at 0 A
    # Shortfall (docs/model.md, terrain severity): the model's boom is isolated from the
    # chassis in the 0.2-1.5 Hz band, so its relative rate comes out about 2-3x the field's
    # (mild 0.15, medium 0.42 deg/s) when the chassis rate matches. Bounded, not matched.
    # The 2D ground (docs/terrain.md) has less track coherence at 5-20 m wavelengths than the
    # old two-track model: chassis rate +15 %, medium boom rate 3.5-3.7x the field's.
    ('terrain_mild', 'std_boom_roll_rate_rad_s', 0.15 * DEG, 3.0),
    ('terrain_medium', 'std_boom_roll_rate_rad_s', 0.42 * DEG, 4.0),
])
def test_magnitudes_near_the_field(severity, name, metric, field, factor):
    value = severity[name][metric]
    assert field / factor <= value <= field * factor, (name, metric, value, field)


def test_r2_stays_in_range_on_terrain(severity):
    # the ultrasonic R2 is the field's metric; out-of-range readings would bias it low
    for n in NAMES:
        assert severity[n]['r2_dropouts'] <= 10, (n, severity[n]['r2_dropouts'])
