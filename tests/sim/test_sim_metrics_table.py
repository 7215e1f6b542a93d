"""The one table of metric names, units and formats (metrics.METRICS): every metric a run gives
is in it, and the bench, sim_batch and the report show a metric the same way."""
from __future__ import annotations

import math

import pytest

from boom_roll_controller.params import ControllerParams
from boom_roll_sim.batch import Case, run_batch
from boom_roll_sim.metrics import METRIC_SPECS, METRICS, format_metric, metric_spec


def test_every_metric_of_a_run_is_in_the_table():
    run = run_batch([Case('wing_raise', ControllerParams(), duration=1.0)], truth=True)[0]
    assert set(run.metrics) - set(METRIC_SPECS) == set()
    assert len(METRIC_SPECS) == len(METRICS)  # no key twice


@pytest.mark.parametrize('key,value,shown', [
    ('std_r2_height_m', 0.11549, '115.5'),
    ('std_boom_roll_rad', math.radians(0.25), '0.250'),
    ('trigger_duty_cycle', 0.4213, '42.1'),
    ('mean_current_a', 1.25, '1.250'),
    ('r2_dropouts', 12.0, '12'),
    ('std_r2_height_m', math.nan, 'n/a'),
    ('std_r2_height_m', None, 'n/a'),
    ('not_in_the_table', 1.5, '1.500'),
])
def test_format_metric(key, value, shown):
    assert format_metric(key, value) == shown


def test_a_key_outside_the_table_is_shown_as_it_is():
    spec = metric_spec('something_else')
    assert (spec.name, spec.label, spec.unit, spec.factor) == ('something_else', 'something_else', '', 1.0)


def test_the_three_tools_show_the_table():
    from boom_roll_bringup.bench_report import display
    from boom_roll_sim.batch_cli import COLUMNS
    from boom_roll_study.report.tables import fmt, label

    assert display('std_r2_height_m') == 'std_r2_height [mm]'
    assert display('mean_current_a') == 'mean_current [A]'
    assert label('std_r2_height_m') == 'StDev R2 height [mm]'
    assert fmt('std_boom_roll_rad', 0.01) == format_metric('std_boom_roll_rad', 0.01)
    assert all(k in METRIC_SPECS for k in COLUMNS)
