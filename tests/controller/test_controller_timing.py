"""Trigger timing: hold and ramp within one control period, re-trigger, dead band, wing + chassis."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_common.damper import current_to_rate
from boom_roll_common.samples import DamperMode
from boom_roll_controller.core import Controller
from boom_roll_controller.params import ControllerParams
from boom_roll_controller.state_machine import TriggerStateMachine
from support import synthetic as syn

FIRE = dict(cr=0.05, br=0.02)    # style 5 event: |0.07| > |0.05|
QUIET = dict(cr=0.05, br=-0.02)  # |0.03| < |0.05|
WING = dict(lrate=0.09)


def drive(ctl: Controller, plan: list[dict], t0: float = 0.0):
    """One tick per entry: samples of that entry's signals at the tick, then step."""
    outs = []
    for k, sig in enumerate(plan):
        t = t0 + k * ctl.control_period
        ctl.on_chassis(syn.chassis(t, roll=0.0, roll_rate=sig.get('cr', 0.0)))
        ctl.on_boom(syn.boom(t, roll=0.0, roll_rate=sig.get('br', 0.0),
                             left_rate=sig.get('lrate', 0.0), right_rate=0.0))
        outs.append(ctl.step(t))
    return outs


@pytest.mark.parametrize('hold, ramp, control_rate', [
    (0.5, 0.1, 50.0), (0.5, 0.5, 50.0), (0.0, 0.3, 50.0), (0.3, 0.0, 50.0), (1.0, 1.0, 20.0),
    (0.25, 0.37, 100.0),
])
def test_hold_then_linear_ramp_within_one_period(hold: float, ramp: float, control_rate: float) -> None:
    p = ControllerParams(style='5', hold_time=hold, ramp_time=ramp, control_rate=control_rate,
                         filter='lowlag', triggered_current=2.0, default_current=0.25)
    ctl = Controller(p)
    period = ctl.control_period
    n_fire = int(1.0 / period)
    outs = drive(ctl, [FIRE] * n_fire + [QUIET] * int((hold + ramp + 1.0) / period))
    t = np.array([o.stamp for o in outs])
    mode = np.array([o.mode[0] for o in outs])
    rate = np.array([o.damping_rate[0] for o in outs])
    t_off = t[np.argmax((mode != DamperMode.TRIGGERED) & (t > 0.5))]
    held = t[mode == DamperMode.HOLD]
    ramped = t[mode == DamperMode.RAMP]
    t_default = t[(mode == DamperMode.DEFAULT) & (t > t_off)][0]
    assert t_default - t_off == pytest.approx(hold + ramp, abs=period + 1e-9)
    if hold > 0:
        assert held[0] == pytest.approx(t_off)
        assert held[-1] + period - t_off == pytest.approx(hold, abs=period + 1e-9)
        assert np.all(rate[mode == DamperMode.HOLD] == pytest.approx(123e3))
    else:
        assert held.size == 0
    trig, default = 123e3, current_to_rate(0.25)
    if ramp > 0:
        assert ramped.size > 0
        expected = trig - (trig - default) * (ramped - t_off - hold) / ramp
        slope = (trig - default) / ramp
        np.testing.assert_allclose(rate[mode == DamperMode.RAMP], expected, atol=slope * period + 1e-6)
        assert np.all(np.diff(rate[mode == DamperMode.RAMP]) < 0)
    else:
        assert ramped.size == 0
    assert np.all(rate[t >= t_default] == pytest.approx(default))
    assert np.all(np.array([o.current[0] for o in outs])[t >= t_default] == pytest.approx(0.25))


@pytest.mark.parametrize('gap_ticks, phase', [(10, DamperMode.HOLD), (27, DamperMode.RAMP)])
def test_retrigger_during_hold_or_ramp_returns_to_triggered(gap_ticks: int, phase: DamperMode) -> None:
    ctl = Controller(ControllerParams(style='5', hold_time=0.5, ramp_time=0.5, filter='lowlag'))
    outs = drive(ctl, [FIRE] * 20 + [QUIET] * gap_ticks + [FIRE] * 10)
    modes = [int(o.mode[0]) for o in outs]
    assert phase in modes[20:20 + gap_ticks]
    assert modes[20 + gap_ticks - 1] == phase
    # The refire shows after the 3-tap filter turns (<= 2 ticks) and goes straight to triggered.
    refire = modes[20 + gap_ticks:].index(DamperMode.TRIGGERED)
    assert refire <= 2
    assert outs[20 + gap_ticks + refire].damping_rate[0] == pytest.approx(123e3)
    assert DamperMode.DEFAULT not in modes[20:]
    assert outs[-1].trigger_count[0] == 1  # not a new rising edge from default


def test_state_machine_directly() -> None:
    sm = TriggerStateMachine(np.array([5e3]), np.array([123e3]), np.array([0.1]), np.array([0.1]))
    seq = [True, True, False, False, False, False, False, False]
    st = sm.initial()
    got = []
    for k, e in enumerate(seq):
        rate, mode, st = sm.step(st, k * 0.05, np.array([e]))
        got.append((rate, mode))
    modes = [int(m[0]) for _, m in got]
    assert modes == ([DamperMode.TRIGGERED] * 2 + [DamperMode.HOLD] * 2 + [DamperMode.RAMP] * 2
                     + [DamperMode.DEFAULT] * 2)
    rates = [float(r[0]) for r, _ in got]
    assert rates[4] == pytest.approx(123e3) and rates[5] == pytest.approx(64e3)


FIELD_DB = math.radians(0.5)


@pytest.mark.parametrize('cr, fires', [
    (0.0087, False), (-0.0087, False), (0.0088, True), (-0.0088, True), (0.0, False),
])
def test_deadband_on_chassis_rate(cr: float, fires: bool) -> None:
    ctl = Controller(ControllerParams(style='5', chassis_rate_deadband=FIELD_DB, filter='lowlag'))
    # Boom rolls at twice the chassis rate to ground: style 5's event holds outside the band.
    outs = drive(ctl, [dict(cr=cr, br=cr)] * 10)
    assert (outs[-1].mode[0] == DamperMode.TRIGGERED) == fires


WING_CHASSIS = [
    # wing A, chassis A, plan, final mode, trigger, current
    (1.0, 2.0, [WING] * 10, DamperMode.TRIGGERED, 'wing', 1.0),
    (1.0, 2.0, [dict(FIRE, **WING)] * 10, DamperMode.TRIGGERED, 'style5', 2.0),
    (1.0, 2.0, [FIRE] * 10, DamperMode.TRIGGERED, 'style5', 2.0),
    (2.0, 1.0, [dict(FIRE, **WING)] * 10, DamperMode.TRIGGERED, 'wing', 2.0),
    # Chassis fired then quiet (hold 0.5 s at 2 A) while the wing moves at 1 A: chassis holds.
    (1.0, 2.0, [FIRE] * 10 + [dict(QUIET, **WING)] * 10, DamperMode.HOLD, 'style5', 2.0),
    # Chassis early in its ramp (hold 0.5 + ramp 0.5 s), still above the wing's 64 kN*s/m.
    (1.0, 2.0, [FIRE] * 10 + [QUIET] * 27 + [dict(QUIET, **WING)] * 4, DamperMode.RAMP, 'style5', None),
    # Late in the ramp, below the wing's rate: the wing wins.
    (1.0, 2.0, [FIRE] * 10 + [QUIET] * 45 + [dict(QUIET, **WING)] * 4, DamperMode.TRIGGERED, 'wing', 1.0),
]


@pytest.mark.parametrize('wing_a, chassis_a, plan, mode, trigger, current', WING_CHASSIS)
def test_wing_and_chassis_higher_rate_wins(wing_a, chassis_a, plan, mode, trigger, current) -> None:
    ctl = Controller(ControllerParams(style='5', wing_trigger=True, wing_triggered_current=wing_a,
                                      triggered_current=chassis_a, filter='lowlag',
                                      hold_time=0.5, ramp_time=0.5))
    out = drive(ctl, plan)[-1]
    assert (out.mode[0], out.trigger[0]) == (mode, trigger)
    if current is None:  # a chassis ramp above the wing's rate
        assert wing_a < out.current[0] < chassis_a
    else:
        assert out.current[0] == pytest.approx(current)


def test_constant_ignores_wing_trigger() -> None:
    ctl = Controller(ControllerParams(style='constant', wing_trigger=True))
    outs = drive(ctl, [dict(FIRE, **WING)] * 10)
    assert all(o.current[0] == 0.0 and o.mode[0] == DamperMode.DEFAULT for o in outs)


def test_duty_cycle_and_trigger_count() -> None:
    ctl = Controller(ControllerParams(style='5', hold_time=0.0, ramp_time=0.0, filter='lowlag'))
    outs = drive(ctl, ([FIRE] * 10 + [QUIET] * 10) * 3)
    raised = sum(o.mode[0] != DamperMode.DEFAULT for o in outs)
    assert outs[-1].duty_cycle[0] == pytest.approx(raised / len(outs))
    assert outs[-1].trigger_count[0] == 3


@pytest.mark.parametrize('lag_match, level_error_max', [(True, 0.1), (False, None)])
def test_lag_match_boom_level_to_ground(lag_match: bool, level_error_max) -> None:
    """A boom held level to ground (boom roll = -chassis roll exactly) under a 10 Hz GPS chassis
    and a 100 Hz pot: boom rate to ground is 0. With lag matching the estimate stays near 0;
    without, the 0.45 s vs 0.045 s lags leave most of the chassis rate in it."""
    ctl = Controller(ControllerParams(style='5', lag_match=lag_match))
    amp, w = math.radians(3.5), 2 * math.pi / 4.0
    peak = amp * w
    worst = 0.0
    for k in range(int(12.0 / 0.01)):
        t = k * 0.01
        if k % 10 == 0:
            ctl.on_chassis(syn.chassis(t, roll=amp * math.sin(w * t)))
        ctl.on_boom(syn.boom(t, roll=-amp * math.sin(w * t)))
        if k % 2 == 0:
            out = ctl.step(t)
            if t > 4.0:
                worst = max(worst, abs(out.boom_rate_to_ground_filtered[0]))
    if level_error_max is None:
        assert worst > 0.5 * peak
    else:
        assert worst < level_error_max * peak
