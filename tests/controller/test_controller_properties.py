"""Property tests: arbitrary input sequences (NaN, inf, huge values, repeated and backwards
stamps) never give a non-finite or out-of-range current, and never leave fail-safe without a
plainly valid sample of every input that was failing."""
from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from boom_roll_controller.core import Controller
from boom_roll_controller.params import STYLES, ControllerParams
from support import synthetic as syn

SPECIAL = [math.nan, math.inf, -math.inf, 1e300, -1e300, 0.0, 0.05, -0.05, 0.01, 1e-300]
values = st.one_of(st.sampled_from(SPECIAL), st.floats(allow_nan=True, allow_infinity=True),
                   st.floats(-0.2, 0.2))
dts = st.sampled_from([-1.0, -0.01, 0.0, 0.0, 0.01, 0.02, 0.02, 0.1, 0.5, math.nan])
op = st.tuples(st.sampled_from(['chassis', 'boom', 'heights', 'step', 'step']), dts,
               values, values, values, st.booleans(), st.booleans())

INPUT_OF_REASON = {'chassis state': 'chassis', 'boom roll': 'boom_roll', 'wing cylinders': 'cylinders',
                   'boom heights': 'heights'}


def _apply(ctl: Controller, kind: str, t: float, a: float, b: float, c: float, f1: bool,
           f2: bool) -> dict[str, bool]:
    """Feed one message; returns, per input it carries, whether it is plainly valid (flags
    true, the values that must be numbers finite)."""
    if kind == 'chassis':
        ctl.on_chassis(syn.chassis(t, roll=a, roll_rate=b, valid=f1))
        return {'chassis': f1 and math.isfinite(a)}
    if kind == 'boom':
        ctl.on_boom(syn.boom(t, roll=a, roll_rate=b, left_rate=c, roll_valid=f1, cylinders_valid=f2))
        return {'boom_roll': f1 and math.isfinite(a), 'cylinders': f2 and not math.isinf(c)}
    ctl.on_heights(syn.heights(t, (a, 1.0, 1.0, b), target=c if f1 else 1.0))
    return {'heights': math.isfinite(c) or not f1}


@settings(max_examples=150, deadline=None, database=None)
@given(style=st.sampled_from(STYLES), filt=st.sampled_from(['ma5', 'lowlag']),
       wing=st.booleans(), ops=st.lists(op, min_size=1, max_size=80))
def test_output_finite_in_range_and_failsafe_sticks(style: str, filt: str, wing: bool, ops: list) -> None:
    ctl = Controller(ControllerParams(style=style, filter=filt, wing_trigger=wing, hold_time=0.2,
                                      ramp_time=0.2, default_current=0.1))
    t = 0.0
    prev_failing: set[str] | None = None
    got_valid: dict[str, bool] = {}
    for kind, dt, a, b, c, f1, f2 in ops:
        t = t + dt if math.isfinite(dt) else math.nan
        if kind != 'step':
            for inp, ok in _apply(ctl, kind, t, a, b, c, f1, f2).items():
                got_valid[inp] = got_valid.get(inp, False) or ok
            if not math.isfinite(t):
                t = 0.0
            continue
        now = t if math.isfinite(t) else 0.0
        out = ctl.step(now)
        cur = out.current[0]
        assert np.isfinite(cur) and 0.0 <= cur <= 2.0
        assert np.isfinite(out.damping_rate[0]) and 5e3 - 1e-6 <= out.damping_rate[0] <= 123e3 + 1e-6
        if style == 'constant':
            assert not out.failsafe[0] and cur == 0.1
        if out.failsafe[0]:
            assert cur == 0.1 and out.failsafe_reason[0]
            prev_failing = {v for k, v in INPUT_OF_REASON.items() if k in out.failsafe_reason[0]}
        else:
            assert out.failsafe_reason[0] == ''
            if prev_failing is not None:
                for inp in prev_failing:
                    assert got_valid.get(inp), f'left fail-safe without a valid {inp} sample'
            prev_failing = None
        got_valid = {}


@settings(max_examples=60, deadline=None, database=None)
@given(style=st.sampled_from([s for s in STYLES if s != 'constant']),
       ops=st.lists(st.tuples(st.sampled_from(['chassis', 'boom', 'heights']), values, values), max_size=60))
def test_only_invalid_samples_always_failsafe(style: str, ops: list) -> None:
    ctl = Controller(ControllerParams(style=style, wing_trigger=True))
    for k, (kind, a, b) in enumerate(ops):
        t = 0.02 * k
        if kind == 'chassis':
            ctl.on_chassis(syn.chassis(t, a, b, valid=False))
        elif kind == 'boom':
            ctl.on_boom(syn.boom(t, a, b, roll_valid=False, cylinders_valid=False))
        else:
            ctl.on_heights(syn.heights(t, (a, b, a, b), target=math.nan))
        out = ctl.step(t)
        assert out.failsafe[0] and out.current[0] == 0.0
