"""The centring springs' preload (machine centering_preload, centering_preload_play): what it
does to the boom, its energy, and its integration."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_common.suspension import SCALAR
from boom_roll_sim.machine import load_machine
from boom_roll_sim.model import ITH, Plant
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.simulation import Simulation

M30 = load_machine('30m')
PRELOAD = dict(centering_preload=3000.0, centering_preload_play=0.002)


def _rest(plant, th, ph=0.0):
    m = plant.m
    one = np.ones(1)
    x0 = m.cylinder_rest_extension * one
    return np.array(plant.full_state(0.0 * one, 0.0 * one, ph * one, 0.0 * one, th * one,
                                     0.0 * one, 0.0 * one, x0, 0.0 * one, x0, 0.0 * one))


def test_preload_torque_is_the_preload_off_centre_and_odd():
    f = SCALAR.preload_torque
    assert f(0.0, 3000.0, 500.0) == 0.0
    assert f(0.01, 3000.0, 500.0) == pytest.approx(-3000.0, rel=1e-3)  # 5 plays out: the preload
    assert f(-0.01, 3000.0, 500.0) == pytest.approx(3000.0, rel=1e-3)
    # inside the play it is a stiff spring of p / w
    assert f(1e-5, 3000.0, 500.0) == pytest.approx(-3000.0 * 500.0 * 1e-5, rel=1e-3)


def test_preload_off_adds_nothing_to_the_rhs():
    m = M30
    X = _rest(Plant(m, scalar=False), th=0.01)
    g = (np.zeros(1),) * 4
    a = Plant(m, scalar=False).rhs(*X, *g, np.zeros(1), 0.0, 0.0)
    b = Plant(m.replace(centering_preload_play=0.05), scalar=False).rhs(*X, *g, np.zeros(1), 0.0, 0.0)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


def test_preload_recentres_the_boom_past_the_friction():
    # released 1.5 deg off centre at 0 A, no stops: the friction alone holds it off centre
    # (its static dead band), a preload above the sliding friction brings it back
    out = {}
    for name, extra in (('off', {}), ('on', PRELOAD)):
        plant = Plant(M30.replace(**extra), scalar=False, roll_stops=False)
        X = _rest(plant, th=math.radians(1.5))
        g = (np.zeros(1),) * 4
        for _ in range(1500):
            X = plant.step_array(X, 0.01, g, g, g, np.zeros(1), 0.0, 0.0)
        out[name] = abs(float(X[ITH, 0]))
    assert out['off'] > math.radians(0.3)
    assert out['on'] < 0.5 * out['off']


def test_no_input_energy_only_decays_with_the_preload():
    plant = Plant(M30.replace(**PRELOAD), scalar=False)
    X = _rest(plant, th=0.02, ph=0.01)
    g = (np.zeros(1),) * 4
    e = [float(plant.energy(X)[0])]
    for _ in range(1500):
        X = plant.step_array(X, 0.01, g, g, g, np.full(1, 0.25), 0.0, 0.0)
        e.append(float(plant.energy(X)[0]))
    assert np.all(np.diff(e) <= 1e-6 * abs(e[0]))
    assert e[-1] < e[0]


def test_undamped_energy_with_the_preload_is_conserved():
    m = M30.replace(wheel_damping=0.0, suspension_damping=0.0, suspension_friction=0.0,
                    wing_flex_damping_ratio=0.0, mr_model='linear', friction_model='tanh',
                    wing_flex_enabled=False, **PRELOAD)
    plant = Plant(m, scalar=False)
    plant.table_rate = lambda i: 0.0 * i  # no MR damping at all
    plant.rhs = plant._make_rhs()
    X = _rest(plant, th=0.02)
    g = (np.zeros(1),) * 4
    e0 = float(plant.energy(X)[0])
    work = e0 - float(Plant(m.replace(centering_preload=0.0), scalar=False).energy(X)[0])
    assert work > 0.5 * PRELOAD['centering_preload'] * 0.02  # the preload's own energy counts
    for _ in range(1000):
        X = plant.step_array(X, 0.005, g, g, g, np.zeros(1), 0.0, 0.0)
    assert abs(float(plant.energy(X)[0]) - e0) < 1e-5 * abs(e0)


def _wing_raise(m, dt):
    sim = Simulation(m, load_scenario('wing_raise', m), dt=dt, plant='numpy')
    r2, rel = [], []
    for k in range(1, 601):
        sim.advance(round(k * 0.01, 9), 0.0)
        tr = sim.truth()
        r2.append(float(tr.heights[..., -1]))
        rel.append(float(tr.boom_roll))
    return np.std(r2, ddof=1), np.std(rel, ddof=1)


def test_dt_halving_with_the_preload_changes_wing_raise_metrics_below_1_percent():
    m = M30.replace(**PRELOAD)
    a, b = _wing_raise(m, 0.01), _wing_raise(m, 0.005)
    for x, y in zip(a, b):
        assert abs(x - y) < 0.01 * abs(y)
