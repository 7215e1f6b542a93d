"""Plant physics and integration checks (no controller: constant current)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_sim.machine import load_machine
from boom_roll_sim.metrics import settling_time
from boom_roll_sim.model import Plant
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.simulation import Simulation

M30 = load_machine('30m')


def _run(machine, name, current, duration, dt=None, n=1):
    scen = load_scenario(name, machine)
    sim = Simulation(machine, scen, n_cases=n, dt=dt)
    rows = []
    step = sim.dt
    for k in range(1, round(duration / step) + 1):
        sim.advance(round(k * step, 9), current)
        tr = sim.truth()
        rows.append((tr.stamp, tr.chassis_roll, tr.boom_roll, tr.heights[..., -1], tr.roll_stop_torque))
    return sim, rows


# The previous round's linear suspension (what the closed-loop findings were made on); the
# default machine now carries the identified nonlinear terms (docs/model.md, issue 11).
PREVIOUS = dict(mr_model='linear', friction_model='tanh', suspension_friction=800.0,
                wing_flex_enabled=False, damper_lever_arm=0.8)


@pytest.mark.parametrize('variant', ['default', 'previous'])
def test_wing_raise_calibration_0A(variant):
    m = M30 if variant == 'default' else M30.replace(**PREVIOUS)
    _, rows = _run(m, 'wing_raise', 0.0, 12.0)
    t = np.array([r[0] for r in rows])
    rel = np.array([r[2] for r in rows])
    r2 = np.array([r[3] for r in rows])
    w = t <= 6.0
    assert 0.115 * 0.8 <= np.std(r2[w], ddof=1) <= 0.115 * 1.2
    # right wing rises first (negative roll), then dips
    assert rel[t <= 1.0].min() < -0.005 and rel[(t > 1.0) & (t < 4.0)].max() > 0.005
    settle = settling_time(t, rel, 1.0, 0.1)
    if variant == 'previous':
        assert 3.0 <= settle <= 5.0, settle
    else:
        # not met on the identified machine (model card row wing_settling_0A): the boom comes
        # to rest on the friction after its first swing back
        assert 1.0 <= settle < 3.0, settle


ALL_ON = dict(mr_model='bouc_wen', friction_model='lugre', wing_flex_enabled=True)


def _rest(plant, n=1, th=0.02, ph=0.0, i_mr=0.0):
    m = plant.m
    one = np.ones(n)
    X = np.array(plant.full_state(0.0 * one, 0.0 * one, ph * one, 0.0 * one, th * one, 0.0 * one,
                                  i_mr * one, m.cylinder_rest_extension * one, 0.0 * one,
                                  m.cylinder_rest_extension * one, 0.0 * one))
    return X


@pytest.mark.parametrize('variant', [{}, ALL_ON, dict(ALL_ON, mr_model='bingham')])
def test_no_input_energy_only_decays(variant):
    m = M30.replace(**variant)
    plant = Plant(m, scalar=False)
    X = _rest(plant, th=0.02, ph=0.01, i_mr=0.25)  # boom displaced, inside the stops
    g = (np.zeros(1),) * 4
    e = [float(plant.energy(X)[0])]
    for _ in range(1500):
        X = plant.step_array(X, 0.01, g, g, g, np.full(1, 0.25), 0.0, 0.0)
        e.append(float(plant.energy(X)[0]))
    de = np.diff(e)
    assert np.all(de <= 1e-6 * abs(e[0]))
    assert e[-1] < e[0]


@pytest.mark.parametrize('variant', [{}, dict(wing_flex_enabled=True)])
def test_undamped_energy_is_conserved(variant):
    m = M30.replace(wheel_damping=0.0, suspension_damping=0.0, suspension_friction=0.0,
                    wing_flex_damping_ratio=0.0, mr_model='linear', friction_model='tanh',
                    **variant)
    # no MR damping at all: the table rate replaced by zero (0 A is 5 kN*s/m)
    plant_free = Plant(m, scalar=False)
    plant_free.table_rate = lambda i: 0.0 * i
    plant_free.rhs = plant_free._make_rhs()
    X = _rest(plant_free, th=0.02)
    g = (np.zeros(1),) * 4
    e0 = float(plant_free.energy(X)[0])
    for _ in range(500):
        X = plant_free.step_array(X, 0.005, g, g, g, np.zeros(1), 0.0, 0.0)
    assert abs(float(plant_free.energy(X)[0]) - e0) < 1e-5 * abs(e0)


def test_isolation_above_boom_frequency():
    # chassis rolled at 1 s period (well above the 0.14 Hz boom mode), 0 A
    _, rows = _run(M30, 'sine_1deg_1s', 0.0, 20.0)
    t = np.array([r[0] for r in rows])
    ch = np.array([r[1] for r in rows])
    ground = ch + np.array([r[2] for r in rows])
    w = t > 10
    assert np.std(ground[w]) < 0.3 * np.std(ch[w])


@pytest.mark.parametrize('variant', ['default', 'previous'])
def test_steady_slope_boom_parallel(variant):
    # a held differential wheel step: the chassis rests at 5 deg; the boom follows it
    m = M30 if variant == 'default' else M30.replace(**PREVIOUS)
    _, rows = _run(m, 'step_5deg', 0.0, 25.0)
    ch, rel = rows[-1][1], rows[-1][2]
    assert math.degrees(ch) == pytest.approx(5.0, rel=0.1)
    if variant == 'previous':
        assert abs(rel) < 0.2 * abs(ch)
    else:
        # the identified sliding friction holds the boom inside its static dead band
        # Tc / (k_c + m_b g d) (2.25 deg): it comes to rest 62 % of the way to parallel
        band = m.suspension_friction / (m.centering_stiffness + m.boom_mass * 9.81 * 0.4)
        assert 0.2 * abs(ch) < abs(rel) <= band + 0.002
        assert abs(rel) < 0.5 * abs(ch)


@pytest.mark.parametrize('current', [0.0, 2.0])
def test_more_damping_boom_follows_and_chassis_rolls_more(current):
    _, rows0 = _run(M30, 'wing_raise', 0.0, 6.0)
    _, rows = _run(M30, 'wing_raise', current, 6.0)
    rel0 = np.std([r[2] for r in rows0])
    ch0 = np.std([r[1] for r in rows0])
    rel = np.std([r[2] for r in rows])
    ch = np.std([r[1] for r in rows])
    if current == 0.0:
        assert rel == pytest.approx(rel0) and ch == pytest.approx(ch0)
    else:
        assert rel < 0.6 * rel0  # the boom follows the chassis more
        assert ch > 1.1 * ch0    # and the chassis rolls more


def test_roll_stops_hold():
    _, rows = _run(M30, 'sine_3.5deg_4s', 0.0, 30.0)
    rel = np.array([r[2] for r in rows])
    torque = np.array([r[4] for r in rows])
    assert np.any(torque != 0.0)  # the stops are hit
    assert np.max(np.abs(rel)) < M30.roll_stop_angle + math.radians(0.3)


def test_dt_halving_changes_wing_raise_metrics_below_1_percent():
    out = []
    for dt in (0.01, 0.005):
        _, rows = _run(M30, 'wing_raise', 0.0, 6.0, dt=dt)
        step = round(0.01 / dt)
        rows = rows[step - 1::step]
        out.append((np.std([r[3] for r in rows], ddof=1), np.std([r[2] for r in rows], ddof=1)))
    for a, b in zip(*out):
        assert abs(a - b) < 0.01 * abs(b)


def test_batch_equals_single_and_seeded():
    scen = load_scenario('terrain_medium', M30)
    single = Simulation(M30, scen, seed=3)
    batch = Simulation(M30, [scen, scen], seed=[5, 3], n_cases=2)
    again = Simulation(M30, scen, seed=3)
    a = single.advance(2.0, 0.5)
    b = batch.advance(2.0, np.array([0.5, 0.5]))
    c = again.advance(2.0, 0.5)
    assert len(a) == len(b) == len(c)
    for x, y, z in zip(a, b, c):
        for name in ('roll',) if hasattr(x, 'roll') else ('heights',):
            vx, vy, vz = (np.asarray(getattr(s, name)) for s in (x, y, z))
            np.testing.assert_array_equal(vx, vz)
            np.testing.assert_allclose(vx, vy[1], rtol=1e-9, atol=1e-12)
    assert not np.allclose(np.asarray(b[-1].heights)[0], np.asarray(b[-1].heights)[1])


def test_samples_due_in_interval_and_rates():
    sim = Simulation(M30, load_scenario('wing_raise', M30))
    samples = sim.advance(1.0, 0.0)
    assert all(0.0 < s.stamp <= 1.0 for s in samples)
    assert [s.stamp for s in samples] == sorted(s.stamp for s in samples)
    kinds = {type(s).__name__: 0 for s in samples}
    for s in samples:
        kinds[type(s).__name__] += 1
    assert kinds == {'ChassisSample': 10, 'BoomSample': 100, 'HeightsSample': 20}
    gps = [s for s in samples if type(s).__name__ == 'ChassisSample']
    assert all(math.isnan(s.roll_rate) for s in gps)


@pytest.mark.parametrize('limits, code', [(dict(ultrasonic_max_range=1.05), math.inf),
                                          (dict(ultrasonic_min_range=0.95), -math.inf)],
                         ids=['beyond max: +inf', 'below min: -inf'])
def test_ultrasonic_out_of_range_is_rep117(limits, code):
    m = M30.replace(**limits)
    sim = Simulation(m, load_scenario('wing_raise', m))
    hs = [s for s in sim.advance(2.0, 0.0) if type(s).__name__ == 'HeightsSample']
    bad = [(h.heights, h.valid) for h in hs if not h.valid.all()]
    assert bad
    for heights, valid in bad:
        assert np.all(heights[~valid] == code) and np.all(np.isfinite(heights[valid]))


def test_advance_errors():
    from boom_roll_sim.errors import SimulationError
    sim = Simulation(M30, load_scenario('wing_raise', M30))
    sim.advance(0.1, 0.0)
    with pytest.raises(SimulationError, match='before the simulation time'):
        sim.advance(0.05, 0.0)
    with pytest.raises(SimulationError, match='not on the integration grid'):
        sim.advance(0.1234, 0.0)
    with pytest.raises(SimulationError, match='current has shape'):
        sim.advance(0.2, np.zeros(3))
