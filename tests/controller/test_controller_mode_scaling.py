"""Style 'estimated': the mode term's gain and corner derived from the estimator model's
pendulum (estimated_mode_damping_ratio, estimated_mode_cutoff_ratio): the values, the law
running them as if given in N*s/m and Hz, a stiff boom's mode inside the scaled band, and the
range checks."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_common.samples import BoomSample, ChassisSample, ChassisSource
from boom_roll_controller.core import Controller
from boom_roll_controller.errors import ParameterError
from boom_roll_controller.laws.estimated import TABLE_VELOCITY, mode_terms, pendulum_frequency
from boom_roll_controller.params import ControllerParams

BASE = ControllerParams(style='estimated', skyhook_gain=0.0, estimated_force_law=True,
                        estimated_mode_gain=90e3, estimated_mode_cutoff=0.6,
                        estimated_mode_max_current=2.0, estimator_boom_inertia=19007.25,
                        estimator_centering_stiffness=25000.0, estimator_gravity_stiffness=5150.25,
                        estimator_damper_lever_arm=1.488, estimated_reference_rate=0.05)
RATIOS = dict(estimated_mode_damping_ratio=4.2, estimated_mode_cutoff_ratio=3.0)


def test_without_ratios_the_gain_and_corner_are_the_given_ones() -> None:
    assert mode_terms(BASE) == (90e3, 0.6)


def test_the_ratios_set_gain_and_corner_from_the_models_pendulum() -> None:
    f_p = math.sqrt((25000.0 + 5150.25) / 19007.25) / (2 * math.pi)
    assert pendulum_frequency(BASE) == pytest.approx(f_p, rel=1e-12)
    gain, cutoff = mode_terms(BASE.replace(**RATIOS))
    assert cutoff == pytest.approx(3.0 * f_p, rel=1e-12)  # 0.60 Hz on the 30 m machine
    # the torque asked for, 2 zeta J w_p |v|, from a yield force of rate * 0.075 m/s at the arm
    want = 2 * 4.2 * 19007.25 * 2 * math.pi * f_p * 0.05 / (TABLE_VELOCITY * 1.488)
    assert gain == pytest.approx(want, rel=1e-12)
    assert gain == pytest.approx(90e3, rel=0.01)
    # 40x the centring stiffness: the mode and the term move up by the square root
    stiff = BASE.replace(**RATIOS, estimator_centering_stiffness=1e6)
    up = math.sqrt((1e6 + 5150.25) / (25000.0 + 5150.25))
    g2, c2 = mode_terms(stiff)
    assert c2 / cutoff == pytest.approx(up, rel=1e-12) and g2 / gain == pytest.approx(up, rel=1e-12)
    # the reference rate cancels: the rate asked for at a given boom rate is the same
    half = BASE.replace(**RATIOS, estimated_reference_rate=0.025)
    assert mode_terms(half)[0] / 0.025 == pytest.approx(gain / 0.05, rel=1e-12)


def _run(p: ControllerParams, boom_hz: float, t_end: float = 20.0) -> np.ndarray:
    """Chassis still (GPS 10 Hz, 0.1 s late), the boom swinging 0.02 rad at `boom_hz` relative
    to it; the commanded current per 50 Hz tick."""
    ctl = Controller(p)
    out = []
    for k in range(1, round(t_end * 100) + 1):
        t = round(k * 0.01, 9)
        ctl.on_boom(BoomSample(stamp=t, roll=0.02 * math.sin(2 * math.pi * boom_hz * t),
                               roll_rate=math.nan, left_cylinder_extension=0.2,
                               right_cylinder_extension=0.2, left_cylinder_rate=math.nan,
                               right_cylinder_rate=math.nan, roll_valid=True, cylinders_valid=True))
        if k % 10 == 0:
            ctl.on_chassis(ChassisSample(stamp=t, roll=0.0, roll_rate=math.nan, pitch=0.0,
                                         yaw_rate=0.0, speed=0.0, source=ChassisSource.GPS,
                                         valid=True))
        if k % 2 == 0:
            out.append(float(ctl.step(t).current[0]))
    return np.array(out)


def test_the_law_runs_the_derived_values_as_if_they_were_given() -> None:
    derived = BASE.replace(**RATIOS, estimator_centering_stiffness=1e6)
    gain, cutoff = mode_terms(derived)
    given = derived.replace(estimated_mode_damping_ratio=0.0, estimated_mode_cutoff_ratio=0.0,
                            estimated_mode_gain=gain, estimated_mode_cutoff=cutoff)
    assert np.array_equal(_run(derived, 1.2), _run(given, 1.2))


def test_a_stiff_booms_mode_is_inside_the_scaled_band() -> None:
    # a boom that follows the chassis: its 1.2 Hz swing is past the fixed 0.6 Hz corner
    stiff = BASE.replace(estimator_centering_stiffness=1e6)
    fixed = _run(stiff, 1.2)[250:]
    scaled = _run(stiff.replace(**RATIOS), 1.2)[250:]
    assert scaled.mean() > 1.5 * fixed.mean()


@pytest.mark.parametrize(('name', 'value'), [('estimated_mode_damping_ratio', -0.1),
                                             ('estimated_mode_cutoff_ratio', 51.0)])
def test_the_ratios_are_range_checked(name: str, value: float) -> None:
    with pytest.raises(ParameterError, match=name):
        ControllerParams(style='estimated', **{name: value})
