"""The bench's node graph against the batch: same protocol, same numbers."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from boom_roll_bringup.bench import BenchConfig, run_bench
from boom_roll_controller.presets import controller_params
from boom_roll_sim.batch import Case, run_batch

pytestmark = pytest.mark.slow

KEYS = ('std_r2_height_m', 'std_boom_roll_rad', 'std_boom_roll_rate_rad_s',
        'std_chassis_roll_rate_rad_s', 'trigger_duty_cycle', 'mean_current_a')


def _graph(style: str, scenario: str, seconds: float, bag: Path | None = None, **config):
    return run_bench(BenchConfig(scenario=scenario, style=style, duration=seconds, bag=bag,
                                 **config))


def _batch(style: str, scenario: str, seconds: float, overrides: tuple[str, ...] = ()):
    params, _ = controller_params(style, None, list(overrides))
    return run_batch([Case(scenario, params, seed=0, duration=seconds)])[0]


@pytest.mark.parametrize('style,scenario', [('wing', 'wing_raise'), ('5', 'sine_3.5deg_4s')])
def test_graph_run_equals_batch_run(style: str, scenario: str) -> None:
    graph = _graph(style, scenario, 4.0)
    batch = _batch(style, scenario, 4.0)
    assert graph.metrics['trigger_duty_cycle'] > 0.05, 'the trigger never fired: vacuous check'
    for key in KEYS:
        assert graph.metrics[key] == pytest.approx(batch.metrics[key], rel=1e-9, abs=1e-12), key
    # Sample for sample, not only in the aggregate.
    # One command per control tick, as in the batch (no extra at-once publishes on sim time).
    assert len(graph.series.command_t) == len(batch.series.command_t)
    # Stamps cross ROS as integer nanoseconds.
    assert np.allclose(graph.series.boom_t, batch.series.boom_t, rtol=0, atol=1e-9)
    assert np.allclose(graph.series.boom_roll, batch.series.boom_roll, rtol=0, atol=1e-12)


def test_graph_through_can_matches_batch_to_can_resolution() -> None:
    graph = _graph('wing', 'wing_raise', 4.0, through_can=True)
    batch = _batch('wing', 'wing_raise', 4.0)
    # The DBC quantises roll to 0.002 deg and heights to 1 mm: metrics agree to well under 1 %.
    for key in ('std_r2_height_m', 'std_boom_roll_rad', 'std_boom_roll_rate_rad_s'):
        assert graph.metrics[key] == pytest.approx(batch.metrics[key], rel=0.01), key
    assert abs(graph.metrics['trigger_duty_cycle'] - batch.metrics['trigger_duty_cycle']) < 0.05


def test_overrides_reach_the_controller() -> None:
    long_hold = _graph('5', 'sine_3.5deg_4s', 4.0, overrides=('hold_time=1.5',))
    short_hold = _graph('5', 'sine_3.5deg_4s', 4.0, overrides=('hold_time=0.0', 'ramp_time=0.0'))
    assert long_hold.metrics['trigger_duty_cycle'] > short_hold.metrics['trigger_duty_cycle']


def test_bag_of_a_run_reads_back_to_the_same_metrics(tmp_path: Path) -> None:
    from boom_roll_sim.metrics import study_metrics
    from boom_roll_study.report.bagio import read_bag

    # keep_series=False, as the bench command runs: the metrics come from the compact
    # metrics-only collector, the bag's from the whole series; they agree bit for bit.
    run = _graph('wing', 'wing_raise', 3.0, bag=tmp_path / 'bag', keep_series=False)
    assert run.series is None
    bag = read_bag(tmp_path / 'bag')
    assert bag.counts['/damper/command'] >= round(3.0 / 0.02)
    assert bag.counts['/boom/state'] == round(3.0 / 0.01)
    again = study_metrics(bag.series, (0.0, 3.0))
    assert again.keys() == run.metrics.keys()
    differ = {k: (v, run.metrics[k]) for k, v in again.items()
              if v != run.metrics[k] and not (math.isnan(v) and math.isnan(run.metrics[k]))}
    assert not differ, differ
    assert not math.isnan(again['std_r2_height_m'])
