"""The open-loop fast path (one compiled run, sensors from the stored states) against the
stepping closed loop it stands for: equal to the bit."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from boom_roll_controller.core import Controller
from boom_roll_controller.params import ControllerParams
from boom_roll_sim import compiled_plant
from boom_roll_sim.batch import Case, closed_loop, run_batch
from boom_roll_sim.errors import SimulationError
from boom_roll_sim.machine import load_machine
from boom_roll_sim.metrics import RunSeries
from boom_roll_sim.open_loop import HeldCommand, holds_constant, open_loop
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.simulation import Simulation

needs_numba = pytest.mark.skipif(not compiled_plant.available(), reason='numba does not import here')

M30 = load_machine('30m')
# the IMU's own stream (rate, latency), differenced pot rates, every nonlinear term on
IMU = load_machine('30m_imu').replace(pot_rates_differenced=True, mr_model='bouc_wen',
                                      friction_model='lugre', wing_flex_enabled=True,
                                      cab_enabled=True)


def _equal(a: RunSeries, b: RunSeries) -> None:
    for f in dataclasses.fields(RunSeries):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert x.shape == y.shape, f.name
            assert np.array_equal(x, y, equal_nan=True), f'{f.name}: max diff {np.nanmax(np.abs(x - y))}'
        else:
            assert x == y, f.name


def _sims(m, name: str, n: int, **replace):
    s = dataclasses.replace(load_scenario(name, m), **replace)
    return [Simulation(m, [s] * n, seed=list(range(n)), n_cases=n, plant='compiled') for _ in range(2)]


# wing raise: scripted cylinders; terrain with height control: the ultrasonics in the loop,
# the boom over the 2D surface; 25 s crosses a ground table chunk (20 s)
@needs_numba
@pytest.mark.parametrize('m, name, currents, duration, replace', [
    (M30, 'wing_raise', [0.0, 0.25, 2.0], 8.0, {}),
    (M30, 'terrain_medium', [0.0, 0.75], 25.0, {'height_control': True}),
    (IMU, 'terrain_medium_plane', [1.5], 4.0, {'height_control': True}),
    (IMU, 'sine_3.5deg_4s', [0.5, 0.0], 4.0, {}),
], ids=['wing_raise', 'terrain_hc_chunks', 'imu_one_case', 'imu_sine'])
def test_open_loop_equals_the_stepping_closed_loop(m, name, currents, duration, replace):
    step_sim, fast_sim = _sims(m, name, len(currents), **replace)
    held = currents[0] if len(currents) == 1 else np.array(currents)
    ref = closed_loop(step_sim, HeldCommand(currents, 0.02), duration, truth=True)
    got = open_loop(fast_sim, duration, held, 0.02, truth=True)
    assert len(got) == len(currents)
    for a, b in zip(ref, got):
        _equal(a, b)
        assert b.heights.shape == (round(duration * m.ultrasonic_rate), m.n_sensors)
        assert b.truth_heights is not None and b.truth_heights.shape == (round(duration / 0.02), m.n_sensors)


@needs_numba
def test_open_loop_equals_a_constant_current_controller():
    step_sim, fast_sim = _sims(M30, 'wing_raise', 2)
    ctl = Controller([ControllerParams(default_current=c, triggered_current=c) for c in (0.0, 1.0)])
    ref = closed_loop(step_sim, ctl, 6.0)
    got = open_loop(fast_sim, 6.0, ctl.peek(0.0).current, ctl.control_period)
    for a, b in zip(ref, got):
        _equal(a, b)


def test_on_the_numpy_plant_it_is_the_stepping_loop():
    s = load_scenario('wing_raise', M30)
    sims = [Simulation(M30, s, plant='numpy') for _ in range(2)]
    ref = closed_loop(sims[0], HeldCommand([0.5], 0.02), 1.0)
    _equal(ref[0], open_loop(sims[1], 1.0, 0.5)[0])


@needs_numba
def test_integrate_is_once_and_ends_the_stepping():
    sim = Simulation(M30, load_scenario('wing_raise', M30), plant='compiled')
    sim.advance(0.02, 0.0)
    with pytest.raises(SimulationError, match='open_loop starts a fresh simulation at t = 0, not 0.02 s'):
        open_loop(sim, 1.0, 0.0)
    traj = sim.integrate(np.zeros((10, 1)))
    assert traj.states.shape == (11, 19, 1) and traj.step0 == 2
    with pytest.raises(SimulationError, match='integrated without its sensors'):
        sim.advance(1.0, 0.0)
    with pytest.raises(SimulationError, match='integrated already'):
        sim.integrate(np.zeros((1, 1)))


def test_integrate_needs_the_compiled_plant():
    sim = Simulation(M30, load_scenario('wing_raise', M30), plant='numpy')
    with pytest.raises(SimulationError, match=r'integrate\(\) needs the compiled plant'):
        sim.integrate(np.zeros((1, 1)))


@needs_numba
def test_run_batch_runs_the_held_cases_apart_with_the_same_results(monkeypatch):
    monkeypatch.setenv(compiled_plant.ENV_VAR, 'compiled')
    ctl = [ControllerParams(), ControllerParams(style='5'),
           ControllerParams(default_current=1.0, triggered_current=1.0),
           ControllerParams(style='wing')]
    cases = [Case(s, c, duration=3.0) for s in ('wing_raise', 'sine_3.5deg_4s') for c in ctl]
    assert [holds_constant(c.controller) for c in cases] == [True, False, True, False] * 2
    got = run_batch(cases, truth=True)
    scen = [load_scenario(c.scenario, M30) for c in cases]
    whole = Simulation(M30, scen, seed=[0] * len(cases), n_cases=len(cases))
    ref = closed_loop(whole, Controller([c.controller for c in cases]), 3.0, truth=True)
    for r, s in zip(got, ref):
        _equal(r.series, s)
