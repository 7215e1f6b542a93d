"""Each style fires exactly when its event holds (table tests on steady synthetic signals).

Rates come as measured rates (IMU-like) and angles are constant, so after the filters fill the
filtered values equal the inputs and each row's event is known by hand.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_common.damper import rate_to_current
from boom_roll_common.samples import DamperMode
from boom_roll_controller.core import Controller, ControlOutput
from boom_roll_controller.params import ControllerParams
from support import synthetic as syn

NAN = math.nan
DB = 0.01  # rad/s dead band in these tables


def run_steady(params: ControllerParams, *, cr: float = 0.0, br: float = 0.0, ca: float = 0.0,
               ba: float = 0.0, left: float = 1.0, right: float = 1.0, lrate: float = 0.0,
               rrate: float = 0.0, ticks: int = 20) -> ControlOutput:
    ctl = Controller(params)
    period = ctl.control_period
    out = None
    for k in range(ticks):
        t = k * period
        ctl.on_chassis(syn.chassis(t, roll=ca, roll_rate=cr))
        ctl.on_boom(syn.boom(t, roll=ba, roll_rate=br, left_rate=lrate, right_rate=rrate))
        ctl.on_heights(syn.heights(t, (left, 1.0, 1.0, right), target=1.0))
        out = ctl.step(t)
    assert out is not None and not out.failsafe[0], out.failsafe_reason
    return out


STYLE_TABLE = [
    # style, signals, fires?   (cr chassis roll rate, br boom relative rate, ca/ba angles, rad)
    ('3', dict(cr=0.05, br=-0.02), True),     # opposite directions
    ('3', dict(cr=-0.05, br=0.02), True),
    ('3', dict(cr=0.05, br=0.02), False),     # same direction
    ('3', dict(cr=0.005, br=-0.02), False),   # chassis inside the dead band
    ('4', dict(cr=0.05, ca=0.03, ba=0.01), True),    # |0.04| > |0.03|
    ('4', dict(cr=0.05, ca=0.03, ba=-0.01), False),  # |0.02| < |0.03|
    ('4', dict(cr=0.05, ca=0.03, ba=-0.07), True),   # |-0.04| > |0.03|: tilted further the other way
    ('4', dict(cr=0.05, ca=-0.03, ba=-0.01), True),
    ('4', dict(cr=0.005, ca=0.03, ba=0.01), False),  # dead band
    ('5', dict(cr=0.05, br=0.01), True),      # boom to ground 0.06 > 0.05: overshoot
    ('5', dict(cr=0.05, br=-0.01), False),    # 0.04 < 0.05: boom lags the chassis
    ('5', dict(cr=0.05, br=-0.11), True),     # -0.06: rolling against the chassis, faster
    ('5', dict(cr=-0.05, br=-0.01), True),
    ('5', dict(cr=-0.05, br=0.05), False),    # boom level to ground
    ('5', dict(cr=0.005, br=0.05), False),    # dead band
    ('6', dict(cr=0.05, left=0.8, right=1.2), True),   # right too high, chassis lowers the right
    ('6', dict(cr=-0.05, left=0.8, right=1.2), False),
    ('6', dict(cr=-0.05, left=1.2, right=0.8), True),
    ('6', dict(cr=0.05, left=1.2, right=0.8), False),
    ('6', dict(cr=0.05, left=1.0, right=1.3), True),    # error on one side is enough
    ('6', dict(cr=0.05, left=0.8, right=NAN), False),   # out of range: missing, no event
    ('6', dict(cr=0.05, left=NAN, right=1.2), False),
    ('6', dict(cr=0.005, left=0.8, right=1.2), False),  # dead band
    ('constant', dict(cr=0.05, br=0.05, lrate=0.1), False),
    ('wing', dict(lrate=0.09), True),
    ('wing', dict(rrate=-0.09), True),         # lowering counts as moving
    ('wing', dict(lrate=0.01, rrate=-0.01), False),  # below the 0.02 m/s threshold
    ('wing', dict(cr=0.05, br=0.05), False),   # chassis events do not fire the wing style
]


@pytest.mark.parametrize('style, signals, fires', STYLE_TABLE)
def test_style_fires_exactly_on_its_event(style: str, signals: dict, fires: bool) -> None:
    out = run_steady(ControllerParams(style=style, chassis_rate_deadband=DB), **signals)
    expected_mode = DamperMode.TRIGGERED if fires else DamperMode.DEFAULT
    assert out.mode[0] == expected_mode
    if style == 'wing':
        assert out.current[0] == pytest.approx(1.0 if fires else 0.0)
    else:
        assert out.current[0] == pytest.approx(2.0 if fires else 0.0)
    expected_trigger = ('wing' if style == 'wing' else f'style{style}') if fires else ''
    assert out.trigger[0] == expected_trigger
    assert out.trigger_count[0] == (1 if fires else 0)


@pytest.mark.parametrize('style, signals', [(s, sig) for s, sig, fires in STYLE_TABLE if fires and s != 'wing'])
def test_chassis_styles_fire_with_their_event_and_stop_without(style: str, signals: dict) -> None:
    """Signals that fire a style held for 10 ticks, then all-zero: triggered, then hold."""
    p = ControllerParams(style=style, chassis_rate_deadband=DB, hold_time=0.5, ramp_time=0.1)
    ctl = Controller(p)
    modes = []
    for k in range(40):
        t = k * ctl.control_period
        sig = signals if k < 10 else {}
        ctl.on_chassis(syn.chassis(t, roll=sig.get('ca', 0.0), roll_rate=sig.get('cr', 0.0)))
        ctl.on_boom(syn.boom(t, roll=sig.get('ba', 0.0), roll_rate=sig.get('br', 0.0)))
        ctl.on_heights(syn.heights(t, (sig.get('left', 1.0), 1, 1, sig.get('right', 1.0))))
        modes.append(int(ctl.step(t).mode[0]))
    assert DamperMode.TRIGGERED in modes[:12]
    assert modes[15:25] == [DamperMode.HOLD] * 10


def _style2_run(rates: list[float], deadband: float = DB) -> list[int]:
    ctl = Controller(ControllerParams(style='2', chassis_rate_deadband=deadband, hold_time=0.0,
                                      ramp_time=0.0, filter='lowlag'))
    modes = []
    for k, r in enumerate(rates):
        t = k * ctl.control_period
        ctl.on_chassis(syn.chassis(t, roll=0.0, roll_rate=r))
        modes.append(int(ctl.step(t).mode[0]))
    return modes


def test_style2_fires_once_per_reversal() -> None:
    rates = [0.05] * 10 + [-0.05] * 10 + [0.05] * 10
    modes = _style2_run(rates)
    fired = [k for k, m in enumerate(modes) if m == DamperMode.TRIGGERED]
    # lowlag (3-tap) rate average: the sign flips at the 2nd sample after each reversal.
    assert fired == [11, 21]


@pytest.mark.parametrize('rates', [
    [0.05] * 30,                                  # no reversal
    [0.05] * 10 + [0.0] * 10 + [0.05] * 10,       # stops and goes on the same way
    [0.05] * 10 + [-0.005] * 10,                  # "reversal" inside the dead band
])
def test_style2_quiet_without_reversal(rates: list[float]) -> None:
    assert DamperMode.TRIGGERED not in _style2_run(rates)


def test_style2_reversal_through_a_pause_counts() -> None:
    # The last direction outside the dead band is remembered across a pause.
    modes = _style2_run([0.05] * 10 + [0.0] * 10 + [-0.05] * 10)
    assert modes.count(DamperMode.TRIGGERED) == 1


def test_style2_from_differentiated_roll() -> None:
    """GPS-like input (no rate): roll is differentiated; a sinusoid reverses twice a period."""
    ctl = Controller(ControllerParams(style='2', chassis_rate_deadband=0.0, hold_time=0.0, ramp_time=0.0))
    amp, period_s = math.radians(3.5), 4.0
    edges = []
    for k in range(int(8.0 / 0.02)):
        t = k * 0.02
        if k % 5 == 0:  # 10 Hz GPS
            ctl.on_chassis(syn.chassis(t, roll=amp * math.sin(2 * math.pi * t / period_s)))
        out = ctl.step(t)
        if out.mode[0] == DamperMode.TRIGGERED:
            edges.append(t)
    # Reversals at 1, 3, 5, 7 s; the ma5 chain delays the rate by 4.5 samples = 0.45 s, and
    # the sign change is seen at the next GPS sample after that.
    assert len(edges) == 4
    delay = np.array(edges) - np.array([1, 3, 5, 7])
    assert np.all((delay > 0.45) & (delay <= 0.55 + 1e-9)), delay


SKYHOOK_TABLE = [
    # mode, cr, br, expected rate N*s/m (gain 60 kN*s/m, limits 5..123 kN*s/m)
    ('onoff', 0.05, 0.02, 123e3),    # v_ground 0.07 and v_rel 0.02 agree
    ('onoff', 0.05, -0.02, 5e3),     # v_ground 0.03, v_rel -0.02 disagree
    ('onoff', -0.05, -0.02, 123e3),
    ('continuous', 0.05, 0.02, 123e3),   # 60e3 * 0.07 / 0.02 = 210e3, clipped
    ('continuous', 0.0, 0.02, 60e3),     # 60e3 * 0.02 / 0.02
    ('continuous', -0.01, 0.04, 45e3),   # 60e3 * 0.03 / 0.04
    ('continuous', 0.0399, -0.04, 5e3),  # v_ground -0.0001 agrees: 60e3*0.0001/0.04 = 150 -> clipped to 5e3
    ('continuous', 0.05, -0.02, 5e3),    # disagree
]


@pytest.mark.parametrize('mode, cr, br, rate', SKYHOOK_TABLE)
def test_skyhook_law(mode: str, cr: float, br: float, rate: float) -> None:
    out = run_steady(ControllerParams(style='skyhook', skyhook_mode=mode, skyhook_gain=60e3), cr=cr, br=br)
    assert out.damping_rate[0] == pytest.approx(rate, rel=1e-9)
    assert out.current[0] == pytest.approx(rate_to_current(rate), abs=1e-12)
    assert out.trigger[0] == ('skyhook' if rate > 5e3 else '')
