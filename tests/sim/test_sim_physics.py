"""The nonlinear plant terms (docs/model.md): MR damper (Bingham / Bouc-Wen with the coil's
current lag), LuGre suspension friction that sticks, wing flex, the cab's own roll."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_common.damper import CURRENT_TABLE_A, RATE_TABLE_NS_M
from boom_roll_common.suspension import ARRAY
from boom_roll_sim.machine import load_machine
from boom_roll_sim.model import IIMR, IPHI, IPSI, IQL, IQR, ITH, IWMR, MRDamper, Plant
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.simulation import Simulation

M30 = load_machine('30m')
V_REF = 0.075  # m/s, docs/field_figures.md: the table's rates are equivalent linear rates at 0.075 m/s


def _steady_bouc_wen(d: MRDamper, v: float, i: float, t: float = 2.0, h: float = 1e-4) -> float:
    """Force after driving the damper at constant velocity v from w = 0 (integrates w)."""
    w = np.zeros(1)
    for _ in range(round(t / h)):
        w = w + h * ARRAY.bouc_wen_rate(np.full(1, v), w, 1.0 / d.delta, 1.0 / 150.0)
    return float(d.force(np.full(1, v), np.full(1, i), w)[0])


@pytest.mark.parametrize('kind', ['linear', 'bingham', 'bouc_wen'])
@pytest.mark.parametrize('f0,f2', [(0.0, 0.0), (0.5, 0.9), (0.95, 0.3), (1.0, 1.0)])
def test_mr_force_at_reference_velocity_is_the_table_rate(kind, f0, f2):
    m = M30.replace(mr_model=kind, mr_yield_fraction_0A=f0, mr_yield_fraction_2A=f2)
    d = MRDamper.of(m)
    for i, c in zip(CURRENT_TABLE_A, RATE_TABLE_NS_M):
        if kind == 'bouc_wen':
            f = _steady_bouc_wen(d, V_REF, i)  # the state integrated to steady sliding
        else:
            f = float(d.force(np.full(1, V_REF), np.full(1, i))[0])
        assert f / V_REF == pytest.approx(c, rel=1e-6), (kind, i)
        # and the same through the plant's own damper force
        if kind != 'bouc_wen':
            plant = Plant(m, scalar=False)
            X = np.array(plant.nominal_state())[:, None]
            X[IIMR] = i
            X[4 + 1] = V_REF / m.damper_lever_arm  # theta_dot, chassis at rest
            assert float(plant.damper_force(X)[0]) / V_REF == pytest.approx(c, rel=1e-6)


def test_mr_yield_force_acts_at_small_velocity():
    # most of the force at 1/100 of v_ref is the yield force: 'locks the boom like friction'
    m = M30.replace(mr_model='bouc_wen', mr_yield_fraction_0A=0.8, mr_yield_fraction_2A=0.8)
    d = MRDamper.of(m)
    for i, c in zip(CURRENT_TABLE_A, RATE_TABLE_NS_M):
        slow = _steady_bouc_wen(d, V_REF / 100, i, t=30.0, h=2e-3)
        assert slow == pytest.approx(0.8 * c * V_REF + 0.2 * c * V_REF / 100, rel=1e-4)
        lin = float(MRDamper.of(M30.replace(mr_model='linear')).force(
            np.full(1, V_REF / 100), np.full(1, i))[0])
        assert slow > 50 * lin


def test_mr_bouc_wen_is_hysteretic():
    # a displacement cycle of +-2 pre-yield strokes: the force-displacement loop has area
    m = M30.replace(mr_model='bouc_wen', mr_yield_fraction_0A=1.0)
    d = MRDamper.of(m)
    h, w, x = 1e-4, np.zeros(1), 0.0
    work = 0.0
    om = 2 * math.pi
    for k in range(round(1.0 / h)):
        v = 2 * d.delta * om * math.cos(om * k * h)
        f = float(d.force(np.full(1, v), np.zeros(1), w)[0])
        work += f * v * h
        w = w + h * ARRAY.bouc_wen_rate(np.full(1, v), w, 1.0 / d.delta, 1.0 / 150.0)
        x += v * h
    assert work > 0.5 * d.split(0.0)[0] * 2 * d.delta  # dissipated, not stored


def test_coil_current_first_order_lag():
    m = M30.replace(mr_model='bouc_wen')
    sim = Simulation(m, load_scenario('wing_raise', m))
    tau = m.mr_time_constant
    sim.advance(round(tau / sim.dt) * sim.dt, 2.0)
    i = float(sim.state()[IIMR, 0])
    assert i == pytest.approx(2.0 * (1 - math.exp(-1)), rel=0.02)
    tr = sim.truth()
    assert tr.damping_rate == pytest.approx(float(np.interp(i, CURRENT_TABLE_A, RATE_TABLE_NS_M)))


def test_lugre_sticks_below_breakaway_and_slides_above():
    """A body (the boom's inertia) on the LuGre element under a slowly rising torque: it
    creeps only by the presliding deflection below the breakaway torque Ts, slides past it,
    and keeps sliding at the lower Coulomb torque Tc."""
    Tc, Ts, vs, s0 = 800.0, 2000.0, 0.005, 1e6
    s1 = math.sqrt(s0 * 3e4)  # bristle damping: critical-ish for the presliding mode
    J, h = 3e4, 1e-3
    x, v, z = 0.0, 0.0, np.zeros(1)
    xs, ts, tf = [], [], []
    for k in range(round(40.0 / h)):
        t = k * h
        torque = 100.0 * t  # N*m, reaches Ts at 20 s
        T, dz = ARRAY.lugre(np.full(1, v), z, Tc, Ts - Tc, 1.0 / vs, s0, s1, 1.0 / 150.0)
        a = (torque - float(T[0])) / J
        v += a * h
        x += v * h
        z = z + h * dz
        xs.append(x)
        ts.append(t)
        tf.append(float(T[0]))
    xs, ts = np.array(xs), np.array(ts)
    # stuck: below Ts the body moves only along the presliding (Dahl) curve
    # x(F) = -(Ts / s0) ln(1 - F / Ts): at 0.5 Ts ln 2, at 0.9 Ts ln 10 presliding lengths
    for t, frac in ((10.0, 0.5), (18.0, 0.9)):
        x_pre = -(Ts / s0) * math.log(1 - frac)
        assert abs(xs[np.searchsorted(ts, t)]) == pytest.approx(x_pre, rel=0.25), t
    # past breakaway it slides: far more than presliding
    assert xs[-1] > 100 * Ts / s0
    # the friction peaks near Ts and then drops towards Tc while sliding fast
    assert 0.85 * Ts < max(tf) <= Ts * 1.001
    assert tf[-1] == pytest.approx(Tc, rel=0.05)


def _flex_plant_free_decay(m, locked=True):
    """Left modal mass released 5 cm from its static sag; boom and chassis locked by huge
    stop/friction-free stiffness (so the mode is the wing's own)."""
    if locked:
        m = m.replace(centering_stiffness=1e9, wheel_stiffness=1e8)
    plant = Plant(m, scalar=False)
    X = np.array(plant.full_state(*(np.zeros(1),) * 6, np.zeros(1),
                                  np.full(1, m.cylinder_rest_extension), np.zeros(1),
                                  np.full(1, m.cylinder_rest_extension), np.zeros(1)))
    q0 = float(X[IQL, 0])
    X[IQL] += 0.05
    g = (np.zeros(1),) * 4
    h = 0.002
    qs = []
    for _ in range(round(10.0 / h)):
        X = plant.step_array(X, h, g, g, g, np.zeros(1), 0.0, 0.0)
        qs.append(float(X[IQL, 0]) - q0)
    return np.array(qs), h, plant


def test_wing_flex_mode_frequency_and_damping():
    m = M30.replace(wing_flex_enabled=True, wing_flex_frequency=2.0, wing_flex_damping_ratio=0.03)
    q, h, plant = _flex_plant_free_decay(m)
    up = np.nonzero((q[:-1] < 0) & (q[1:] >= 0))[0]
    period = np.mean(np.diff(up)) * h
    assert 1.0 / period == pytest.approx(2.0, rel=0.05)
    peaks = [q[a:b].max() for a, b in zip(up[:-1], up[1:])]
    zeta = math.log(peaks[0] / peaks[4]) / (2 * math.pi * 4)
    assert zeta == pytest.approx(0.03, rel=0.25)
    # static sag of the modal mass: g / omega^2
    assert plant.q_ref == pytest.approx(-9.81 / (2 * math.pi * 2.0) ** 2, rel=1e-9)


def test_wing_flex_moves_the_outer_sensor_not_roll():
    m = M30.replace(wing_flex_enabled=True)
    plant = Plant(m, scalar=False)
    X = np.array(plant.nominal_state())[:, None]
    y = np.array(m.sensor_positions)
    _, z0 = plant.boom_points(X, y)
    X[IQR] += 0.1  # right tip 10 cm up
    _, z1 = plant.boom_points(X, y)
    dz = (z1 - z0)[0]
    assert dz[0] == 0.0 and dz[1] == 0.0  # left sensors unmoved
    assert 0.0 < dz[2] < dz[3] < 0.1  # R1 < R2 < tip, mode shape
    # level rest: sensors read the target height with the wings sagged statically
    sim = Simulation(m, load_scenario('wing_raise', m))
    np.testing.assert_allclose(sim.truth().heights, m.target_height, atol=1e-3)


def test_cab_roll_is_what_the_gps_reads_and_does_not_move_the_chassis():
    m = M30.replace(cab_enabled=True)
    base = M30.replace(cab_enabled=False)
    out = {}
    for name, mm in (('cab', m), ('no cab', base)):
        sim = Simulation(mm, load_scenario('sine_1deg_2s', mm))
        gps = [s for s in sim.advance(10.0, 0.0) if type(s).__name__ == 'ChassisSample']
        out[name] = (np.array([s.roll for s in gps]), sim.state())
    # one-way: the chassis and boom states are the same with and without the cab
    np.testing.assert_allclose(out['cab'][1][IPHI], out['no cab'][1][IPHI], atol=1e-12)
    np.testing.assert_allclose(out['cab'][1][ITH], out['no cab'][1][ITH], atol=1e-12)
    # the GPS (on the cab) reads more roll than the chassis below the cab's mode
    assert np.std(out['cab'][0][20:]) > 1.2 * np.std(out['no cab'][0][20:])
    assert np.any(out['cab'][1][IPSI] != 0.0)


def test_all_terms_batch_equals_single():
    m = M30.replace(mr_model='bouc_wen', friction_model='lugre', wing_flex_enabled=True,
                    cab_enabled=True)
    scen = load_scenario('wing_raise', m)
    single = Simulation(m, scen, seed=3)
    batch = Simulation(m, [scen, scen], seed=[5, 3], n_cases=2)
    a = single.advance(3.0, 0.5)
    b = batch.advance(3.0, np.array([0.5, 0.5]))
    assert len(a) == len(b)
    for x, y in zip(a, b):
        name = 'roll' if hasattr(x, 'roll') else 'heights'
        np.testing.assert_allclose(np.asarray(getattr(x, name)), np.asarray(getattr(y, name))[1],
                                   rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(single.state()[:, 0], batch.state()[:, 1], rtol=1e-9, atol=1e-12)
    assert float(single.state()[IWMR, 0]) != 0.0
