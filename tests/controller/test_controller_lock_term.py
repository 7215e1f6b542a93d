"""Style 'estimated': the lock term (estimated_lock_rate, _ratio, _window, _current): the
boom held to a chassis that stands still while the boom swings on it, not while the chassis
rolls (fast, or slowly with the boom isolated), the preset's ramp with it closer to constant
2 A than without it, and the range checks."""
from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from boom_roll_common.damper import current_to_rate
from boom_roll_common.samples import BoomSample, ChassisSample, ChassisSource
from boom_roll_controller.core import Controller
from boom_roll_controller.errors import ParameterError
from boom_roll_controller.params import ControllerParams
from boom_roll_sim.batch import Case
from boom_roll_sim.sweep import run_cases
from boom_roll_study.experiments.bracket import estimated_for, ramp_angle

# the mode term off: what is left is the lock term alone
BASE = ControllerParams(style='estimated', skyhook_gain=0.0, estimated_force_law=True,
                        estimated_mode_gain=0.0, estimator_boom_inertia=19007.25,
                        estimator_centering_stiffness=25000.0, estimator_gravity_stiffness=5150.25,
                        estimator_damper_lever_arm=1.488, estimated_reference_rate=0.05)
LOCK = dict(estimated_lock_rate=0.05, estimated_lock_ratio=1.0, estimated_lock_window=0.3,
            estimated_lock_current=2.0)


def _run(p: ControllerParams, chassis: Callable[[float], float], boom: Callable[[float], float],
         t_end: float = 20.0) -> np.ndarray:
    """Chassis roll chassis(t) (GPS 10 Hz), relative boom roll boom(t) (pot 100 Hz); the
    commanded current per 50 Hz tick."""
    ctl = Controller(p)
    out = []
    for k in range(1, round(t_end * 100) + 1):
        t = round(k * 0.01, 9)
        ctl.on_boom(BoomSample(stamp=t, roll=boom(t), roll_rate=math.nan,
                               left_cylinder_extension=0.2, right_cylinder_extension=0.2,
                               left_cylinder_rate=math.nan, right_cylinder_rate=math.nan,
                               roll_valid=True, cylinders_valid=True))
        if k % 10 == 0:
            ctl.on_chassis(ChassisSample(stamp=t, roll=chassis(t), roll_rate=math.nan, pitch=0.0,
                                         yaw_rate=0.0, speed=0.0, source=ChassisSource.GPS,
                                         valid=True))
        if k % 2 == 0:
            out.append(float(ctl.step(t).current[0]))
    return np.array(out)


def _sine(amp: float, hz: float) -> Callable[[float], float]:
    return lambda t: amp * math.sin(2 * math.pi * hz * t)


def test_a_boom_swinging_on_a_still_chassis_is_locked() -> None:
    still, swing = (lambda t: 0.0), _sine(0.02, 0.2)
    locked = _run(BASE.replace(**LOCK), still, swing)[100:]  # after 2 s: the powers settled
    assert np.all(locked == 2.0)
    assert np.all(_run(BASE, still, swing)[100:] == 0.0)
    half = _run(BASE.replace(**{**LOCK, 'estimated_lock_current': 1.0}), still, swing)[100:]
    assert np.all(half == 1.0)
    assert float(current_to_rate(2.0)) > float(current_to_rate(1.0))  # the table's order


def test_a_rolling_chassis_is_not_locked() -> None:
    # 2 deg at 1.7 Hz, the chassis' own roll mode: its rate is far above 0.05 rad/s
    fast = _run(BASE.replace(**LOCK), _sine(0.035, 1.7), _sine(0.02, 0.2))[100:]
    assert np.all(fast == 0.0)


def test_a_slow_sine_under_an_isolated_boom_is_not_locked() -> None:
    # 1 deg at 0.5 Hz (rate RMS 0.039 rad/s, below the rate test), the boom level to ground:
    # the ratio test keeps the lock off, the rate test alone would not
    roll = _sine(0.0175, 0.5)
    level = _run(BASE.replace(**LOCK), roll, lambda t: -roll(t))[100:]
    assert np.all(level == 0.0)
    rate_only = _run(BASE.replace(**{**LOCK, 'estimated_lock_ratio': 0.0}), roll, lambda t: -roll(t))
    assert rate_only[100:].max() == 2.0


def test_with_the_lock_the_presets_ramp_comes_close_to_constant_2a() -> None:
    p = estimated_for('30m')  # the shipped preset has it off: it costs the sines
    arms = [p.replace(**LOCK), p,
            ControllerParams(style='constant', default_current=2.0)]
    res = run_cases([Case(scenario='ramp', controller=c, seed=0, machine='30m') for c in arms],
                    workers=1, truth=True, series=True)
    with_lock, without, two_amps = (ramp_angle(r) for r in res)
    assert with_lock < 0.8 * without
    assert with_lock < 1.02 * two_amps


@pytest.mark.parametrize(('name', 'value'), [('estimated_lock_rate', -0.01),
                                             ('estimated_lock_rate', 0.6),
                                             ('estimated_lock_ratio', -1.0),
                                             ('estimated_lock_window', 0.0),
                                             ('estimated_lock_current', 2.5)])
def test_the_lock_parameters_are_range_checked(name: str, value: float) -> None:
    with pytest.raises(ParameterError, match=name):
        ControllerParams(style='estimated', **{name: value})
