"""Style 'estimated', the mode term's band-pass and terrain gate (docs/controller2.md):
the resonator's gain and phase, the gate telling a forced chassis roll from terrain, restart on a
fault, batch == one-by-one, range checks, and closed loop on the simulator."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from boom_roll_common.samples import BoomSample, ChassisSample, ChassisSource, DamperMode
from boom_roll_controller.core import Controller
from boom_roll_controller.errors import ParameterError
from boom_roll_controller.laws.estimated import resonator
from boom_roll_controller.params import ControllerParams, load_params_file

REPO = Path(__file__).resolve().parents[2]
DT = 0.02  # s, the 50 Hz tick
MODE = dict(style='estimated', skyhook_gain=0.0, estimated_mode_gain=90e3,
            estimated_mode_max_current=1.0, estimated_force_law=True)


def _response(step, f_hz: float, t_end: float = 200.0) -> complex:
    """Complex gain of a per-tick filter `step(x) -> y` on a unit sine, after the transient."""
    t = np.arange(round(t_end / DT)) * DT
    y = np.array([step(math.sin(2 * math.pi * f_hz * x)) for x in t])
    w = t > t_end / 2
    z = np.exp(-2j * np.pi * f_hz * t[w])
    return complex((y[w] @ z) / (np.sin(2 * np.pi * f_hz * t[w]) @ z))


def _bandpass(f0: float, q: float):
    st = [np.zeros((2, 1))]

    def step(x: float) -> float:
        st[0], y = resonator(st[0], np.array([x]), np.array([f0 * DT]), np.array([1.0 / q]))
        return float(y[0])
    return step


def _lowpass2(fc: float):
    """The preset's filter: two first-order stages at fc, as the core updates them."""
    k = 1.0 - math.exp(-2 * math.pi * fc * DT)
    s = [0.0, 0.0]

    def step(x: float) -> float:
        s[0] += (x - s[0]) * k
        s[1] += (s[0] - s[1]) * k
        return s[1]
    return step


def test_bandpass_has_zero_phase_at_the_mode_and_attenuates_the_forced_band() -> None:
    h0 = _response(_bandpass(0.14, 1.0), 0.14)
    assert abs(h0) == pytest.approx(1.0, abs=0.01)
    assert abs(math.degrees(math.atan2(h0.imag, h0.real))) < 1.0
    # the analogue resonator's gain 1 / sqrt(1 + Q^2 (f/f0 - f0/f)^2), whatever the tick
    for f in (0.05, 0.25, 0.5):
        want = 1.0 / math.sqrt(1.0 + (f / 0.14 - 0.14 / f) ** 2)
        assert abs(_response(_bandpass(0.14, 1.0), f)) == pytest.approx(want, rel=0.03), f
    assert abs(_response(_bandpass(0.14, 1.0), 0.5)) < 0.3
    # the preset's low-pass passes the small, fast sines' band (0.5 Hz) and lags the mode
    lp_mode, lp_fast = _response(_lowpass2(0.6), 0.14), _response(_lowpass2(0.6), 0.5)
    assert abs(lp_fast) > 0.5
    assert math.degrees(math.atan2(lp_mode.imag, lp_mode.real)) < -20.0


def _boom_sample(stamp: float, roll: float, valid: bool = True) -> BoomSample:
    return BoomSample(stamp=stamp, roll=roll, roll_rate=math.nan, left_cylinder_extension=0.2,
                      right_cylinder_extension=0.2, left_cylinder_rate=math.nan,
                      right_cylinder_rate=math.nan, roll_valid=valid, cylinders_valid=True)


def _chassis_sample(stamp: float, roll: float, valid: bool = True) -> ChassisSample:
    return ChassisSample(stamp=stamp, roll=roll, roll_rate=math.nan, pitch=0.0, yaw_rate=0.0,
                         speed=0.0, source=ChassisSource.GPS, valid=valid)


def _scripted(ctl: Controller, t_end: float, jiggle: float, chassis_amp: float = 0.02,
              boom: tuple[float, float] = (0.03, 0.14), gps_until: float = math.inf,
              ) -> list[tuple[float, object]]:
    """The chassis rolling `chassis_amp` rad at 0.5 Hz (a scripted sine) plus `jiggle` rad at
    its 1.7 Hz roll mode (what natural ground adds); the boom's angle to ground `boom` = (rad,
    Hz); GPS 10 Hz 0.1 s late, pot 100 Hz, ticks 50 Hz. Returns (t, output) per tick."""
    def chassis(t: float) -> float:
        return chassis_amp * math.sin(math.pi * t) + jiggle * math.sin(2 * math.pi * 1.7 * t)

    outs = []
    for k in range(1, round(t_end * 100) + 1):
        t = round(k * 0.01, 9)
        ctl.on_boom(_boom_sample(t, boom[0] * math.sin(2 * math.pi * boom[1] * t) - chassis(t)))
        if k % 10 == 0 and t <= gps_until:
            ctl.on_chassis(_chassis_sample(t, chassis(t - 0.1)))
        if k % 2 == 0:
            outs.append((t, ctl.step(t)))
    return outs


GATED = ControllerParams(**MODE, estimated_mode_filter='bandpass', estimated_terrain_ratio=0.3)


def _duty(outs: list[tuple[float, object]], after: float = 20.0) -> float:
    return float(np.mean([o.current[0] > 0.0 for t, o in outs if t > after]))


def test_gate_keeps_an_isolated_boom_under_a_forced_roll_passive() -> None:
    # 1 deg at 0.5 Hz, the boom isolated (angle to ground a quarter of the chassis roll)
    forced = dict(jiggle=0.0, chassis_amp=0.017, boom=(0.004, 0.5))
    gated = _scripted(Controller(GATED), 40.0, **forced)
    assert _duty(gated) < 0.02
    # /controller/status says why: the gate held the term, not the damper's motion
    assert not any(bool(o.est_mode_gate_open[0]) for t, o in gated if t > 20.0)
    # ungated, the same term acts on the forced motion (what drags the boom along)
    assert _duty(_scripted(Controller(GATED.replace(estimated_terrain_ratio=0.0)), 40.0,
                           **forced)) > 0.1


@pytest.mark.parametrize('case', ['terrain', 'swing'])
def test_gate_lets_the_term_damp_the_mode(case: str) -> None:
    if case == 'terrain':  # the chassis' own roll mode, the boom at its pendulum mode
        outs = _scripted(Controller(GATED), 40.0, jiggle=0.01, chassis_amp=0.02, boom=(0.01, 0.14))
    else:  # the chassis still, the boom swinging on its own (after a bump)
        outs = _scripted(Controller(GATED), 40.0, jiggle=0.0, chassis_amp=0.0, boom=(0.02, 0.14))
    assert _duty(outs) > 0.3
    assert np.mean([bool(o.est_mode_gate_open[0]) for t, o in outs if t > 20.0]) > 0.9
    # and not through the second path where it is off
    if case == 'swing':
        off = GATED.replace(estimated_free_ratio=0.0)
        assert _duty(_scripted(Controller(off), 40.0, jiggle=0.0, chassis_amp=0.0,
                               boom=(0.02, 0.14))) < 0.5 * _duty(outs)


def test_bandpass_and_gate_restart_on_a_fault() -> None:
    ctl = Controller(GATED)
    outs = _scripted(ctl, 30.0, 0.01, gps_until=20.0)
    assert any(o.current[0] > 0.0 for t, o in outs if t < 20.0)
    late = [o for t, o in outs if t > 20.5]
    assert all(o.mode[0] == int(DamperMode.FAILSAFE) and o.current[0] == 0.0 for o in late)
    st = ctl.state
    assert st.laws['estimated'].lf is not None and not st.laws['estimated'].lf.any()
    assert st.laws['estimated'].gate is not None and not st.laws['estimated'].gate.any()


def test_batch_equals_one_by_one_with_mixed_filters() -> None:
    ps = [ControllerParams(**MODE), GATED, GATED.replace(estimated_terrain_ratio=0.0),
          GATED.replace(estimated_mode_q=3.0, estimated_mode_frequency=0.2,
                        estimated_terrain_window=2.0),
          load_params_file(REPO / 'config' / 'controller_estimated.yaml'),
          ControllerParams(style='5')]
    batch = Controller(ps)
    singles = [Controller(p) for p in ps]
    ob = _scripted(batch, 30.0, 0.01)
    for i, ctl in enumerate(singles):
        os_ = _scripted(ctl, 30.0, 0.01)
        assert [o.current[0] for _, o in os_] == pytest.approx(
            [o.current[i] for _, o in ob], abs=1e-12)
    # the filters differ (the gate is open here: the chassis has its 1.7 Hz roll)
    assert len({round(float(np.mean([o.current[i] for _, o in ob])), 6) for i in (0, 1, 3)}) == 3


@pytest.mark.parametrize(('name', 'value'), [
    ('estimated_mode_filter', 'notch'), ('estimated_mode_frequency', 0.01),
    ('estimated_mode_frequency', 2.5), ('estimated_mode_q', 0.2), ('estimated_mode_q', 11.0),
    ('estimated_terrain_ratio', -0.1), ('estimated_terrain_ratio', 11.0),
    ('estimated_free_ratio', -1.0), ('estimated_free_ratio', 10.5),
    ('estimated_terrain_window', 0.1), ('estimated_terrain_window', 61.0)])
def test_mode_filter_parameters_are_range_checked(name: str, value: object) -> None:
    with pytest.raises(ParameterError, match=name):
        ControllerParams(style='estimated', **{name: value})


def test_a_change_of_filter_restarts_the_mode_term() -> None:
    ctl = Controller(GATED)
    _scripted(ctl, 10.0, 0.01)
    assert ctl.state.laws['estimated'].lf is not None and ctl.state.laws['estimated'].lf.any()
    ctl.set_params(GATED.replace(estimated_mode_q=2.0))  # same filter: kept
    assert ctl.state.laws['estimated'].lf is not None and ctl.state.laws['estimated'].lf.any()
    ctl.set_params(GATED.replace(estimated_mode_filter='lowpass'))
    assert ctl.state.laws['estimated'].lf is None
