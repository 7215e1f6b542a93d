"""run_batch's shortcuts (machines and scenarios loaded once, streams stacked once per column,
type-dict dispatch) change no number: a batch equals each case run alone, the plain way."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from boom_roll_controller.core import Controller
from boom_roll_controller.params import ControllerParams as P
from boom_roll_sim.batch import Case, RunResult, closed_loop, run_batch
from boom_roll_sim.machine import load_machine
from boom_roll_sim.metrics import RunSeries, study_metrics
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.simulation import Simulation

DUR = 6.0
CASES = [
    Case('sine_2deg_3s', P(), seed=1, duration=DUR),
    Case('sine_2deg_3s', P(style='5', triggered_current=1.5, hold_time=0.5, ramp_time=0.5),
         seed=1, duration=DUR),
    Case('sine_3.5deg_4s', P(default_current=1.0, triggered_current=1.0), seed=2, duration=DUR),
    Case('wing_raise', P(style='wing', wing_triggered_current=2.0), seed=3, duration=DUR),
    Case('wing_raise', P(), seed=3, duration=DUR),
]


def _alone(c: Case, truth: bool) -> tuple[RunSeries, dict[str, float]]:
    """The reference: one case, freshly loaded, through closed_loop with n_cases = 1."""
    m = load_machine(c.machine)
    s = load_scenario(c.scenario, m)
    sim = Simulation(m, s, seed=c.seed, n_cases=1)
    series = closed_loop(sim, Controller(c.controller), DUR, truth=truth)[0]
    w = (min(s.metric_window[0], DUR), min(s.metric_window[1], DUR))
    return series, study_metrics(series, w)


def _assert_same_series(got: RunSeries, ref: RunSeries) -> None:
    for f in dataclasses.fields(RunSeries):
        a, b = getattr(got, f.name), getattr(ref, f.name)
        if isinstance(b, np.ndarray):
            assert isinstance(a, np.ndarray) and a.shape == b.shape and a.dtype == b.dtype, f.name
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12, equal_nan=True, err_msg=f.name)
        else:
            assert a == b, f.name


@pytest.fixture(scope='module')
def batch() -> list[RunResult]:
    return run_batch(CASES, truth=True)


@pytest.mark.parametrize('i', range(len(CASES)))
def test_batch_case_equals_the_case_alone(batch, i):
    ref_series, ref_metrics = _alone(CASES[i], truth=True)
    r = batch[i]
    assert r.case == CASES[i]
    _assert_same_series(r.series, ref_series)
    assert r.metrics.keys() == ref_metrics.keys()
    for k, v in ref_metrics.items():
        assert r.metrics[k] == pytest.approx(v, rel=0, abs=1e-12, nan_ok=True), k
    assert r.series.truth_heights is not None and r.series.truth_heights.shape[1] == len(
        r.series.height_names)


def test_cases_of_a_batch_own_their_arrays(batch):
    # streams are stacked once for the whole batch; editing one case must not edit another
    a, b = batch[0].series, batch[1].series
    before = (b.chassis_t.copy(), b.boom_roll.copy(), b.heights.copy())
    a.chassis_t[:] = -1.0
    a.boom_roll[:] = -1.0
    a.heights[:] = -1.0
    assert np.array_equal(b.chassis_t, before[0])
    assert np.array_equal(b.boom_roll, before[1])
    assert np.array_equal(b.heights, before[2], equal_nan=True)


def test_no_record_gives_no_series_and_same_controller_state():
    m = load_machine('30m')
    s = load_scenario('wing_raise', m)
    ctl = [Controller(P(style='wing')) for _ in range(2)]
    sims = [Simulation(m, s, n_cases=1) for _ in range(2)]
    assert closed_loop(sims[0], ctl[0], 2.0, record=False) == []
    rec = closed_loop(sims[1], ctl[1], 2.0)[0]
    assert rec.command_t.size == round(2.0 / ctl[1].control_period)
    np.testing.assert_array_equal(sims[0].state(), sims[1].state())
