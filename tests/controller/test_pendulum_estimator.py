"""`estimator_model: pendulum` (docs/estimator_model.md): on a simulated pendulum boom with a late
GPS it beats the kinematic filter; restarts like it; batch == one-by-one; parameters
range-checked; the default stays the kinematic filter."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_common.damper import current_to_rate
from boom_roll_common.samples import BoomSample, ChassisSample, ChassisSource
from boom_roll_controller.core import Controller
from boom_roll_controller.errors import ParameterError
from boom_roll_controller.estimator import RollEstimator
from boom_roll_controller.filters import finite
from boom_roll_controller.laws.estimated import EstimatedLaw
from boom_roll_controller.params import ControllerParams
from boom_roll_controller.pendulum_estimator import PendulumEstimator, estimator_for

LAT = 0.1
# a linear boom for the reference: no friction, no yield, no flex, no pivot coupling
LINEAR = dict(estimator_model='pendulum', estimator_friction=0.0, estimator_friction_breakaway=0.0,
              estimator_yield_fraction_0A=0.0, estimator_yield_fraction_2A=0.0,
              estimator_flex_inertia=0.0, estimator_pivot_coupling=0.0)


def chassis(t: float) -> tuple[float, float]:
    """Chassis roll and rate: a slow roll plus the 1.7 Hz roll mode, rad, rad/s."""
    w1, w2 = 2 * math.pi * 0.3, 2 * math.pi * 1.7
    return (0.03 * math.sin(w1 * t) + 0.006 * math.sin(w2 * t + 0.4),
            0.03 * w1 * math.cos(w1 * t) + 0.006 * w2 * math.cos(w2 * t + 0.4))


def pendulum_truth(p: ControllerParams, t_end: float, current: float) -> tuple[np.ndarray, np.ndarray]:
    """theta, theta' of a linear pendulum boom on the chassis above (RK4 at 1 ms), sampled every
    10 ms: I theta'' = -k_c phi_b - (c_s + c(I) r_d^2) phi_b' - k_g theta."""
    c = p.estimator_suspension_damping + float(current_to_rate(current)) * p.estimator_damper_lever_arm ** 2

    def f(t: float, x: np.ndarray) -> np.ndarray:
        ph, phd = chassis(t)
        acc = (-p.estimator_centering_stiffness * (x[0] - ph) - c * (x[1] - phd)
               - p.estimator_gravity_stiffness * x[0]) / p.estimator_boom_inertia
        return np.array([x[1], acc])

    x, h = np.zeros(2), 0.001
    out = []
    for k in range(round(t_end / h)):
        t = k * h
        if k % 10 == 0:
            out.append(x.copy())
        k1 = f(t, x)
        k2 = f(t + h / 2, x + h / 2 * k1)
        k3 = f(t + h / 2, x + h / 2 * k2)
        k4 = f(t + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    a = np.array(out)
    return a[:, 0], a[:, 1]


def run(p: ControllerParams, t_end: float = 20.0, current: float = 0.5,
        noise: float = 3e-4) -> dict[str, float]:
    """Both models on the same samples: pot 100 Hz, GPS 10 Hz measured LAT before its stamp,
    ticks 50 Hz; RMS error of (boom rate to ground, chassis rate, boom angle) after 5 s."""
    th, thd = pendulum_truth(p, t_end + 0.02, current)
    rng = np.random.default_rng(1)
    ctl = Controller([p.replace(estimator_model='kinematic'), p])
    err: dict[str, list[np.ndarray]] = {'rate': [], 'chassis_rate': [], 'angle': []}
    for k in range(1, round(t_end * 100) + 1):
        t = round(k * 0.01, 9)
        ph, phd = chassis(t)
        ctl.on_boom(BoomSample(stamp=t, roll=th[k] - ph + 1e-4 * rng.standard_normal(), roll_rate=math.nan,
                               left_cylinder_extension=0.2, right_cylinder_extension=0.2,
                               left_cylinder_rate=math.nan, right_cylinder_rate=math.nan,
                               roll_valid=True, cylinders_valid=True))
        if k % 10 == 0:
            ctl.on_chassis(ChassisSample(stamp=t, roll=chassis(t - LAT)[0] + noise * rng.standard_normal(),
                                         roll_rate=math.nan, pitch=0.0, yaw_rate=0.0, speed=0.0,
                                         source=ChassisSource.GPS, valid=True))
        if k % 2 == 0:
            out = ctl.step(t)
            if t > 5.0:
                err['rate'].append(out.est_boom_rate_to_ground - thd[k])
                err['chassis_rate'].append(out.est_chassis_rate - phd)
                err['angle'].append(out.est_boom_angle_to_ground - th[k])
    return {f'{k} {m}': float(np.sqrt(np.mean(np.array(v)[:, i] ** 2)))
            for k, v in err.items() for i, m in enumerate(('kinematic', 'pendulum'))}


def test_pendulum_beats_the_kinematic_filter_on_a_pendulum_with_a_late_gps() -> None:
    # every rate of the style is 0.5 A's: the damper command the model is told is the plant's
    p = ControllerParams(style='estimated', default_current=0.5, triggered_current=0.5, **LINEAR)
    r = run(p, current=0.5)
    print(r)
    assert r['rate pendulum'] < 0.35 * r['rate kinematic'], r
    assert r['chassis_rate pendulum'] < 0.6 * r['chassis_rate kinematic'], r
    assert r['angle pendulum'] < 0.6 * r['angle kinematic'], r
    assert r['rate pendulum'] < 0.008, r


def test_restarts_on_a_gap_a_stamp_that_does_not_increase_and_ignores_invalid_samples() -> None:
    p = ControllerParams(style='estimated', estimator_model='pendulum')
    est = estimator_for(None, True, [p], (np.array([LAT]), np.array([2.0]), np.array([5e-4]),
                                          np.array([60.0]), np.array([True])))
    assert isinstance(est, PendulumEstimator)
    stale, ok, bad = np.array([0.3]), np.array([True]), np.array([False])
    one = np.ones(1)
    for k in range(1, 101):
        t = k * 0.01
        est.on_pot(t, 0.01 * one * math.sin(t), np.full(1, math.nan), ok, stale)
        if k % 10 == 0:
            est.on_gps(t, 0.02 * one * t, ok, stale)
    assert est.xm[0, 1] != 0.0 and np.isfinite(est.estimate(1.0)[3][0])
    before = est.xm.copy()
    est.on_gps(1.1, np.full(1, 5.0), bad, stale)  # invalid: nothing moves
    np.testing.assert_array_equal(est.xm, before)
    est.on_gps(1.0, np.full(1, 0.5), ok, stale)  # the same stamp again: restart from its value
    z = 0.5 + est.pot_at(np.array([1.0 - LAT]))[0]
    assert est.xm[0, 0] == pytest.approx(z) and est.xm[0, 1] == 0.0 and est.xm[0, 4] == 0.0
    for k in range(101, 201):  # pot goes on, the GPS is silent for 1 s
        est.on_pot(k * 0.01, 0.01 * one, np.full(1, math.nan), ok, stale)
    est.on_gps(2.0, np.full(1, 0.1), ok, stale)  # after a gap: restart
    assert est.xm[0, 1] == 0.0 and est.tm[0] == pytest.approx(2.0 - LAT)


def test_batch_equals_one_by_one() -> None:
    ps = [ControllerParams(style='estimated', estimator_model='pendulum'),
          ControllerParams(style='estimated', estimator_model='pendulum', estimator_flex_frequency=1.3,
                           estimator_friction=600.0, estimator_latency=0.08),
          ControllerParams(style='estimated')]

    def feed(ctl: Controller) -> list[np.ndarray]:
        outs = []
        for k in range(1, 801):
            t = round(k * 0.01, 9)
            ph = chassis(t)[0]
            ctl.on_boom(BoomSample(stamp=t, roll=0.02 * math.sin(0.9 * t) - ph, roll_rate=math.nan,
                                   left_cylinder_extension=0.2, right_cylinder_extension=0.2,
                                   left_cylinder_rate=math.nan, right_cylinder_rate=math.nan,
                                   roll_valid=True, cylinders_valid=True))
            if k % 10 == 0 and not 300 <= k < 350:  # a GPS outage: fail-safe, then restart
                ctl.on_chassis(ChassisSample(stamp=t, roll=chassis(t - 0.1)[0], roll_rate=math.nan,
                                             pitch=0.0, yaw_rate=0.0, speed=0.0,
                                             source=ChassisSource.GPS, valid=True))
            if k % 2 == 0:
                o = ctl.step(t)
                outs.append(np.stack([o.current, o.est_boom_rate_to_ground, o.est_chassis_rate]))
        return outs

    batch = np.array(feed(Controller(ps)))
    for i, p in enumerate(ps):
        single = np.array(feed(Controller(p)))
        np.testing.assert_allclose(batch[:, :, i], single[:, :, 0], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize('name,value', [('estimator_model', 'kalman'), ('estimator_boom_inertia', 0.0),
                                        ('estimator_flex_frequency', 50.0), ('estimator_model_noise', -1.0),
                                        ('estimator_yield_fraction_2A', 1.5), ('estimator_stop_angle', 0.0),
                                        ('estimator_pot_bandwidth_model', 0.0)])
def test_model_parameters_are_range_checked(name: str, value: object) -> None:
    with pytest.raises(ParameterError, match=name):
        ControllerParams(style='estimated', **{name: value})


def test_default_is_the_kinematic_filter_and_switching_restarts_with_the_model() -> None:
    p = ControllerParams(style='estimated')
    assert p.estimator_model == 'kinematic'
    ctl = Controller(p)
    assert type(_estimator(ctl)) is RollEstimator
    ctl.set_params(p.replace(estimator_model='pendulum'))
    est = _estimator(ctl)
    assert isinstance(est, PendulumEstimator) and est.pendulum.all()
    ctl.set_params(p)  # back: the model object stays, its cases take the kinematic output
    est = _estimator(ctl)
    assert isinstance(est, PendulumEstimator) and not est.pendulum.any()
    assert Controller(ControllerParams(style='constant', estimator_model='pendulum')).law('estimated') is None


def _estimator(ctl: Controller) -> RollEstimator:
    law = ctl.law('estimated')
    assert isinstance(law, EstimatedLaw)
    return law.estimator


def test_finite_is_nan_to_num_in_a_new_array() -> None:
    for x in (np.array([1.0, -2.5]), np.array([np.nan, np.inf, -np.inf, 3.0])):
        got = finite(x)
        assert got is not x and np.array_equal(got, np.nan_to_num(x))
