"""Fail-safe: stale or invalid inputs the active style needs -> default current from the next
tick, with a reason naming the input; recovery by itself; inputs a style does not need ignored."""
from __future__ import annotations

import math
import re
from collections.abc import Callable

import numpy as np
import pytest

from boom_roll_common.samples import DamperMode
from boom_roll_controller.core import Controller
from boom_roll_controller.params import ControllerParams
from support import synthetic as syn

NAN, INF = math.nan, math.inf
DT = 0.02


def healthy(ctl: Controller, t: float, fire: bool = True) -> None:
    ctl.on_chassis(syn.chassis(t, roll=0.0, roll_rate=0.05))
    ctl.on_boom(syn.boom(t, roll=0.0, roll_rate=0.02 if fire else -0.02, left_rate=0.1))
    ctl.on_heights(syn.heights(t, (0.8, 1, 1, 1.2)))


def warm(params: ControllerParams, ticks: int = 20,
         mode: DamperMode = DamperMode.TRIGGERED) -> tuple[Controller, float]:
    ctl = Controller(params)
    for k in range(ticks):
        healthy(ctl, k * DT)
        out = ctl.step(k * DT)
    assert not out.failsafe[0] and out.mode[0] == mode, out.failsafe_reason
    return ctl, (ticks - 1) * DT


Bad = Callable[[Controller, float], None]
BAD_INPUTS: list[tuple[str, Bad, str]] = [
    ('chassis valid false', lambda c, t: c.on_chassis(syn.chassis(t, 0.0, 0.05, valid=False)),
     r'chassis state \(/chassis/state\): invalid: the sensor flags its reading not valid'),
    ('chassis roll NaN', lambda c, t: c.on_chassis(syn.chassis(t, NAN, 0.05)),
     r'chassis state .*: invalid: NaN or infinite value'),
    ('chassis roll inf', lambda c, t: c.on_chassis(syn.chassis(t, INF, 0.05)), r'chassis state .*NaN or infinite'),
    ('chassis rate inf', lambda c, t: c.on_chassis(syn.chassis(t, 0.0, -INF)), r'chassis state .*NaN or infinite'),
    ('chassis roll huge', lambda c, t: c.on_chassis(syn.chassis(t, 1.0, 0.05)),
     r'chassis state .*: invalid: value out of physical range'),
    ('chassis rate huge', lambda c, t: c.on_chassis(syn.chassis(t, 0.0, 40.0)), r'chassis state .*out of physical range'),
    ('chassis stamp backwards', lambda c, t: c.on_chassis(syn.chassis(t - 1.0, 0.0, 0.05)),
     r'chassis state .*: invalid: stamp went backwards'),
    ('chassis stamp NaN', lambda c, t: c.on_chassis(syn.chassis(NAN, 0.0, 0.05)), r'chassis state .*NaN or infinite'),
    ('boom roll_valid false', lambda c, t: c.on_boom(syn.boom(t, 0.0, 0.02, roll_valid=False)),
     r'boom roll \(/boom/state\): invalid: the sensor flags'),
    ('boom roll NaN', lambda c, t: c.on_boom(syn.boom(t, NAN, 0.02)), r'boom roll .*NaN or infinite'),
    ('boom roll huge', lambda c, t: c.on_boom(syn.boom(t, 0.5, 0.02)), r'boom roll .*out of physical range'),
    ('boom stamp backwards', lambda c, t: c.on_boom(syn.boom(t - 0.5, 0.0, 0.02)), r'boom roll .*stamp went backwards'),
]


@pytest.mark.parametrize('what, bad, reason', BAD_INPUTS, ids=[b[0] for b in BAD_INPUTS])
def test_invalid_input_failsafe_next_tick_and_recovers(what: str, bad: Bad, reason: str) -> None:
    ctl, t = warm(ControllerParams(style='5', filter='lowlag'))
    t += DT
    bad(ctl, t)
    out = ctl.step(t)
    assert out.failsafe[0] and out.mode[0] == DamperMode.FAILSAFE
    assert out.current[0] == 0.0 and out.trigger[0] == ''
    assert re.search(reason, out.failsafe_reason[0]), out.failsafe_reason[0]
    assert out.failsafe_count[0] == 1 and out.messages_rejected[0] == 1
    # Good samples again: back to normal without outside help.
    for k in range(1, 10):
        healthy(ctl, t + k * DT)
        out = ctl.step(t + k * DT)
    assert not out.failsafe[0] and out.failsafe_reason[0] == ''
    assert out.mode[0] == DamperMode.TRIGGERED


@pytest.mark.parametrize('silent, reason', [
    ('chassis', r'chassis state \(/chassis/state\): stale: no valid sample within stale_timeout'),
    ('boom', r'boom roll \(/boom/state\): stale'),
])
def test_stale_input_failsafe_after_timeout(silent: str, reason: str) -> None:
    ctl, t0 = warm(ControllerParams(style='5', stale_timeout=0.3, filter='lowlag'))
    last_good = t0
    states = []
    for k in range(1, 30):
        t = t0 + k * DT
        if silent != 'chassis':
            ctl.on_chassis(syn.chassis(t, 0.0, 0.05))
        if silent != 'boom':
            ctl.on_boom(syn.boom(t, 0.0, 0.02))
        out = ctl.step(t)
        states.append((t - last_good, bool(out.failsafe[0]), out.failsafe_reason[0]))
    for age, fs, why in states:
        assert fs == (age > 0.3 + 1e-9), (age, fs)
        if fs:
            assert re.search(reason, why), why


def test_startup_without_samples_is_failsafe_then_recovers() -> None:
    ctl = Controller(ControllerParams(style='5'))
    out = ctl.step(0.0)
    assert out.failsafe[0] and 'no sample received yet' in out.failsafe_reason[0]
    assert 'chassis state' in out.failsafe_reason[0] and 'boom roll' in out.failsafe_reason[0]
    healthy(ctl, 0.01)
    assert not ctl.step(0.02).failsafe[0]


@pytest.mark.parametrize('style, bad, failsafe', [
    ('constant', lambda c, t: c.on_chassis(syn.chassis(t, NAN, NAN, valid=False)), False),
    ('2', lambda c, t: c.on_boom(syn.boom(t, NAN, NAN, roll_valid=False)), False),   # style 2: chassis only
    ('5', lambda c, t: c.on_boom(syn.boom(t, 0.0, 0.02, cylinders_valid=False)), False),  # no wing trigger
    ('5', lambda c, t: c.on_heights(syn.heights(t, (NAN, NAN, NAN, NAN))), False),
    ('wing', lambda c, t: c.on_chassis(syn.chassis(t, NAN, NAN, valid=False)), False),
    ('wing', lambda c, t: c.on_boom(syn.boom(t, NAN, 0.0, roll_valid=False)), False),
    ('wing', lambda c, t: c.on_boom(syn.boom(t, 0.0, 0.0, cylinders_valid=False)), True),
    ('wing', lambda c, t: c.on_boom(syn.boom(t, 0.0, 0.0, left_rate=INF)), True),
    ('6', lambda c, t: c.on_heights(syn.heights(t, (NAN, 1.0, 1.0, NAN))), False),  # out of range = missing
    ('6', lambda c, t: c.on_heights(syn.heights(t, (INF, 1.0, 1.0, -INF))), False),  # REP 117 codes = missing
    ('6', lambda c, t: c.on_heights(syn.heights(t, (INF, 1.0, 1.0, -INF), valid=[True] * 4)), False),
    ('6', lambda c, t: c.on_heights(syn.heights(t, (0.8, 1, 1, 1.2), target=NAN)), True),
    ('6', lambda c, t: c.on_heights(syn.heights(t, (0.8, 1, 1.2), names=('L2', 'L1', 'R1'), positions=(1, 2, 3))), True),
    ('6', lambda c, t: c.on_heights(syn.heights(t, (0.8, 1, 1, 1.2), valid=[True, True])), True),
])
def test_only_needed_inputs_count(style: str, bad: Bad, failsafe: bool) -> None:
    ctl = Controller(ControllerParams(style=style))
    for k in range(10):
        healthy(ctl, k * DT)
        ctl.step(k * DT)
    t = 10 * DT
    healthy(ctl, t)
    bad(ctl, t + 0.001)
    out = ctl.step(t + 0.001)
    assert bool(out.failsafe[0]) == failsafe, out.failsafe_reason
    assert np.isfinite(out.current[0])


def test_style6_heights_out_of_range_no_event_no_failsafe() -> None:
    ctl = Controller(ControllerParams(style='6', filter='lowlag'))
    for k in range(10):
        healthy(ctl, k * DT)
        out = ctl.step(k * DT)
    assert out.mode[0] == DamperMode.TRIGGERED
    ctl2 = Controller(ControllerParams(style='6', filter='lowlag', hold_time=0.0, ramp_time=0.0))
    for k in range(10):
        ctl2.on_chassis(syn.chassis(k * DT, 0.0, 0.05))
        ctl2.on_heights(syn.heights(k * DT, (0.8, 1, 1, NAN)))
        out = ctl2.step(k * DT)
        assert not out.failsafe[0] and out.mode[0] == DamperMode.DEFAULT


@pytest.mark.parametrize('code', [INF, -INF, NAN], ids=['no echo +inf', 'too close -inf', 'error NaN'])
@pytest.mark.parametrize('flagged', [False, True], ids=['valid false', 'valid true'])
def test_style6_rep117_heights_are_missing_not_huge(code: float, flagged: bool) -> None:
    """+inf / -inf / NaN (REP 117) are all missing data: no height error, no event, no fail-safe,
    even when the message (wrongly) flags the reading valid. A huge height would trigger."""
    ctl = Controller(ControllerParams(style='6', filter='lowlag', hold_time=0.0, ramp_time=0.0))
    for k in range(10):
        ctl.on_chassis(syn.chassis(k * DT, 0.0, 0.05))
        # rising chassis roll: a right error above the left one (R2 +inf, or L2 -inf) would fire
        values = (code, 1, 1, 1) if code < 0 else (1, 1, 1, code)
        ctl.on_heights(syn.heights(k * DT, values, valid=[True] * 4 if flagged else None))
        out = ctl.step(k * DT)
        assert not out.failsafe[0] and out.mode[0] == DamperMode.DEFAULT, out.failsafe_reason
        assert np.isfinite(out.current[0])


def test_style6_heights_stale_failsafe() -> None:
    ctl = Controller(ControllerParams(style='6', stale_timeout=0.1))
    for k in range(20):
        ctl.on_chassis(syn.chassis(k * DT, 0.0, 0.05))
        if k < 5:
            ctl.on_heights(syn.heights(k * DT, (0.8, 1, 1, 1.2)))
        out = ctl.step(k * DT)
    assert out.failsafe[0] and 'boom heights (/boom/heights): stale' in out.failsafe_reason[0]


def test_backwards_stamp_restart_then_newer_accepted() -> None:
    """Time going back (a replay loop) costs one rejected sample, not a permanent fail-safe."""
    ctl, t = warm(ControllerParams(style='2'), mode=DamperMode.DEFAULT)
    ctl.on_chassis(syn.chassis(0.05, 0.0, 0.05))
    assert ctl.step(0.05).failsafe[0]
    ctl.on_chassis(syn.chassis(0.06, 0.0, 0.05))
    assert not ctl.step(0.06).failsafe[0]


def test_repeated_stamp_is_not_an_error() -> None:
    ctl, t = warm(ControllerParams(style='5'))
    healthy(ctl, t)  # same stamp as the last one
    out = ctl.step(t)
    assert not out.failsafe[0] and out.messages_rejected[0] == 0


def test_failsafe_drops_pending_hold() -> None:
    """After a fail-safe the trigger restarts from default, not from an old hold."""
    ctl, t = warm(ControllerParams(style='5', hold_time=5.0, filter='lowlag'))
    for k in range(1, 6):  # chassis invalid while the boom's filtered rate settles to quiet
        ctl.on_chassis(syn.chassis(t + k * DT, NAN, NAN))
        ctl.on_boom(syn.boom(t + k * DT, 0.0, -0.02))
        assert ctl.step(t + k * DT).failsafe[0]
    t += 6 * DT
    healthy(ctl, t, fire=False)
    out = ctl.step(t)
    assert not out.failsafe[0]
    assert out.mode[0] == DamperMode.DEFAULT and out.current[0] == 0.0


def test_stamp_far_ahead_of_clock_invalid_until_replaced() -> None:
    ctl, t = warm(ControllerParams(style='2'), mode=DamperMode.DEFAULT)
    ctl.on_chassis(syn.chassis(t + 10.0, 0.0, 0.05))  # a clock 10 s fast
    out = ctl.step(t + DT)
    assert out.failsafe[0] and 'stamp ahead of the control clock' in out.failsafe_reason[0]
    # Catching up with the bad stamp does not clear it: only a new sample does.
    assert ctl.step(t + 10.0).failsafe[0]
    ctl.on_chassis(syn.chassis(t + 10.01, 0.0, 0.05))
    assert not ctl.step(t + 10.02).failsafe[0]


def test_clock_going_back_forgets_freshness() -> None:
    ctl, t = warm(ControllerParams(style='2'), mode=DamperMode.DEFAULT)
    out = ctl.step(0.0)  # e.g. the simulator restarted
    assert out.failsafe[0] and 'chassis state (/chassis/state): no sample received yet' in out.failsafe_reason[0]
    ctl.on_chassis(syn.chassis(0.01, 0.0, 0.05))
    assert not ctl.step(0.02).failsafe[0]
