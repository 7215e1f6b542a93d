"""Closed loop with the controller core, metrics, the sim_batch CLI."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_controller.params import ControllerParams as P
from boom_roll_sim.batch import Case, run_batch
from boom_roll_sim.batch_cli import main
from boom_roll_sim.metrics import RunSeries, study_metrics


def test_wing_trigger_2A_cuts_r2_by_40_percent_and_batch_equals_single():
    cases = [Case('wing_raise', P()), Case('wing_raise', P(style='wing', wing_triggered_current=2.0))]
    both = run_batch(cases)
    alone = run_batch(cases[1:])
    r0, r2 = (r.metrics['std_r2_height_m'] for r in both)
    assert r2 <= 0.6 * r0
    assert alone[0].metrics == pytest.approx(both[1].metrics, rel=1e-9, nan_ok=True)
    assert both[0].metrics['trigger_duty_cycle'] == 0.0 < both[1].metrics['trigger_duty_cycle']


def _series(t: np.ndarray, roll: np.ndarray, heights: np.ndarray) -> RunSeries:
    z = np.zeros_like(t)
    return RunSeries(chassis_t=t, chassis_roll=z, chassis_roll_rate=z, boom_t=t, boom_roll=roll,
                     boom_roll_rate=z, left_cylinder_extension=z, right_cylinder_extension=z,
                     heights_t=t, heights=heights, height_names=('L2', 'R2'), target_height=1.0,
                     command_t=t, current=z, mode=(t > 5).astype(np.int64))


def test_metrics_of_a_known_sine():
    t = np.arange(1, 2001) * 0.01
    A, w = 0.01, 2 * math.pi / 5.0
    roll = A * np.sin(w * t)
    h = np.stack([1.0 + 0.0 * t, 1.0 + 0.2 * np.sin(w * t)], axis=1)
    h[::10, 1] = np.nan  # out of range samples: excluded and counted
    m = study_metrics(_series(t, roll, h), (2.0, 17.0))
    assert m['std_boom_roll_rad'] == pytest.approx(A / math.sqrt(2), rel=0.05)
    assert m['std_boom_roll_rate_rad_s'] == pytest.approx(A * w / math.sqrt(2), rel=0.06)
    assert m['std_r2_height_m'] == pytest.approx(0.2 / math.sqrt(2), rel=0.05)
    assert m['r2_dropouts'] == 150 and m['l2_dropouts'] == 0
    assert m['trigger_duty_cycle'] == pytest.approx(12 / 15, abs=0.01)


def test_cli_table_and_errors(capsys):
    assert main(['-s', 'wing_raise', '-p', 'style=constant,wing', '--no-progress',
                 '--duration', '2']) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split()[:3] == ['scenario', 'params', 'seed'] and len(out) == 3
    assert main(['-s', 'bogus', '--no-progress']) == 2
    assert "unknown scenario 'bogus'" in capsys.readouterr().err
    assert main(['-s', 'wing_raise', '-p', 'hold_time=99', '--no-progress']) == 2
    assert "'hold_time' = 99.0 out of range" in capsys.readouterr().err
