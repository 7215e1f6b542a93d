"""peek: computes what step would give from the current tick state and changes nothing, so a
node that peeks after every sample (the live-time path of ControllerNode._on_msg) ticks
exactly like one that does not (a batch run)."""
from __future__ import annotations

import copy
import math
import random
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from boom_roll_common.samples import DamperMode
from boom_roll_controller.core import Controller, ControlOutput
from boom_roll_controller.params import STYLES, ControllerParams
from support import synthetic as syn

OUTPUT_ARRAYS = ('current', 'damping_rate', 'mode', 'failsafe', 'terrain_severity', 'gate_open',
                 'chassis_rate_filtered', 'boom_rate_to_ground_filtered', 'duty_cycle',
                 'trigger_count', 'failsafe_count', 'messages_received', 'messages_rejected')


def leaves(x: Any) -> list[Any]:
    """The arrays and scalars of a (nested) state value, in order."""
    if isinstance(x, tuple):
        return [leaf for item in x for leaf in leaves(item)]
    if isinstance(x, dict):  # the laws' states, by key
        return [leaf for key in sorted(x) for leaf in [key, *leaves(x[key])]]
    return [x]


def assert_same_state(a: Any, b: Any) -> None:
    la, lb = leaves(a), leaves(b)
    assert len(la) == len(lb)
    for i, (x, y) in enumerate(zip(la, lb, strict=True)):
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=True), i
        else:
            assert x == y or (x != x and y != y), (i, x, y)


def assert_same_output(a: ControlOutput, b: ControlOutput) -> None:
    assert a.stamp == b.stamp and a.trigger == b.trigger and a.failsafe_reason == b.failsafe_reason
    for name in OUTPUT_ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        assert np.array_equal(x, y, equal_nan=True), (name, x, y)


def live_drive(seed: int) -> list[tuple[float, str, Any]]:
    """(wall-clock time s, kind, sample) in delivery order: sensors stamped on their own clock
    and delivered 1-15 ms later, 50 Hz ticks with +-3 ms timer jitter, so peeks fall between
    ticks at arbitrary instants. The signals trigger the chassis style (and again during its
    hold: straight back to triggered), let it hold and ramp, fire the wing trigger, invalidate
    the boom roll and cylinders (fail-safe), drop the chassis for 0.5 s (stale: fail-safe), and send one
    chassis sample stamped 1 s ahead of the clock, then none for 0.4 s (AHEAD, which a tick
    commits). Each topic arrives in order, as over one DDS connection."""
    rng = random.Random(seed)
    events: list[tuple[float, str, Any]] = []
    arrived: dict[str, float] = {}

    def deliver(stamp: float, kind: str, sample: Any) -> None:
        at = max(stamp + rng.uniform(0.001, 0.015), arrived.get(kind, -math.inf))
        arrived[kind] = at
        events.append((at, kind, sample))

    for k in range(600):  # chassis 100 Hz (IMU rate), 6 s
        t = 0.01 * k
        if 4.0 <= t < 4.5 or 520 < k < 560:
            continue  # outages: stale after stale_timeout; after the sample ahead
        # style 5 fires while |chassis + boom rate| > |chassis rate| (boom rate below)
        cr = 0.05 if (0.5 <= t < 1.0 or 1.6 <= t < 1.7) else 0.0
        ahead = 1.0 if k == 520 else 0.0
        deliver(t, 'chassis', syn.chassis(t + ahead, roll=0.0, roll_rate=cr))
    for k in range(600):  # boom 100 Hz: roll rate, wing cylinders
        t = 0.01 * k
        br = 0.02 if (0.5 <= t < 1.0 or 1.6 <= t < 1.7) else 0.0
        wing = 0.09 if 2.5 <= t < 2.7 else 0.0
        valid = not 3.2 <= t < 3.5  # the sensor flags roll and cylinders invalid
        deliver(t, 'boom', syn.boom(t, roll=0.0, roll_rate=br, left_rate=wing, roll_valid=valid,
                                    cylinders_valid=valid))
    for k in range(120):  # heights 20 Hz
        t = 0.05 * k
        left = 1.0 + 0.2 * math.sin(3.0 * t)
        deliver(t, 'heights', syn.heights(t, (left, 1.0, 1.0, 2.0 - left)))
    for k in range(1, 300):
        events.append((0.02 * k + rng.uniform(-0.003, 0.003), 'tick', None))
    events.sort(key=lambda e: e[0])
    return events


def feed(ctl: Controller, kind: str, sample: Any) -> None:
    {'chassis': ctl.on_chassis, 'boom': ctl.on_boom, 'heights': ctl.on_heights}[kind](sample)


@pytest.mark.parametrize('style', ['2', '5', '6', 'skyhook'])
@pytest.mark.parametrize('seed', [0, 1])
def test_peek_then_step_equals_step_on_live_time(style: str, seed: int) -> None:
    params = ControllerParams(style=style, wing_trigger=True, hold_time=0.3, ramp_time=0.3,
                              wing_hold_time=0.2, wing_ramp_time=0.2, filter='lowlag',
                              stale_timeout=0.3)
    peeking, plain = Controller(params), Controller(params)
    steps: list[ControlOutput] = []
    peeked_modes = set()
    for wall, kind, sample in live_drive(seed):
        if kind == 'tick':
            out = peeking.step(wall)
            assert_same_output(out, plain.step(wall))
            assert_same_state(peeking.state, plain.state)
            steps.append(out)
            continue
        feed(peeking, kind, sample)
        feed(plain, kind, sample)
        before = copy.deepcopy(peeking.state)
        peeked_modes.add(int(peeking.peek(wall).mode[0]))  # as ControllerNode._on_msg does
        assert_same_state(peeking.state, before)
    modes = {int(o.mode[0]) for o in steps}
    if style == '5':  # the drive goes through every phase of the trigger machine
        assert {DamperMode.DEFAULT, DamperMode.TRIGGERED, DamperMode.HOLD, DamperMode.RAMP,
                DamperMode.FAILSAFE} <= modes
        assert {'style5', 'wing'} <= {o.trigger[0] for o in steps}
    assert DamperMode.FAILSAFE in modes and DamperMode.TRIGGERED in modes
    reasons = ' '.join(o.failsafe_reason[0] for o in steps)
    for why in ('stale: no valid sample', 'ahead of the control clock', 'flags its reading not valid'):
        assert why in reasons
    assert DamperMode.FAILSAFE in peeked_modes


# Arbitrary sequences: samples with odd values and stamps, ticks, and peeks at any time
# (before the last tick, which takes the clock-went-back path, and far ahead of the samples).
values = st.one_of(st.sampled_from([math.nan, math.inf, 0.0, 0.05, -0.05, 0.3]), st.floats(-0.1, 0.1))
ops = st.lists(st.tuples(st.sampled_from(['chassis', 'boom', 'heights', 'step', 'peek', 'peek']),
                         st.sampled_from([0.0, 0.01, 0.02, 0.1, 0.5, -0.05, -1.0]), values, values,
                         st.booleans()), min_size=1, max_size=120)


def sample(kind: str, t: float, a: float, b: float, flag: bool) -> Any:
    if kind == 'chassis':
        return syn.chassis(t, roll=a, roll_rate=b, valid=flag)
    if kind == 'boom':
        return syn.boom(t, roll=a, roll_rate=b, left_rate=b, roll_valid=flag)
    return syn.heights(t, (1.0 + a, 1.0, 1.0, 1.0 - a), target=1.0 if flag else b)


@settings(max_examples=120, deadline=None, database=None)
@given(style=st.sampled_from(STYLES), wing=st.booleans(), lag_match=st.booleans(),
       n=st.sampled_from([1, 3]), ops=ops)
def test_peek_never_changes_state(style: str, wing: bool, lag_match: bool, n: int, ops: list) -> None:
    params = [ControllerParams(style=style if i == 0 else STYLES[(STYLES.index(style) + i) % len(STYLES)],
                               wing_trigger=wing, lag_match=lag_match, hold_time=0.05, ramp_time=0.05,
                               severity_window=0.5, severity_gate=0.01 if i else 0.0)
              for i in range(n)]
    peeking, plain = Controller(params), Controller(params)
    t = 0.0
    for kind, dt, a, b, flag in ops:
        t += dt
        if kind == 'peek':
            before = copy.deepcopy(peeking.state)
            state_object = peeking.state
            got = peeking.peek(t + a if math.isfinite(a) else t)
            assert peeking.state is state_object
            assert_same_state(peeking.state, before)
            assert np.all((got.current >= 0.0) & (got.current <= 2.0))
        elif kind == 'step':
            assert_same_output(peeking.step(t), plain.step(t))
        else:
            s = sample(kind, t, a, b, flag)
            feed(peeking, kind, s)
            feed(plain, kind, s)
        assert_same_state(peeking.state, plain.state)


def test_peek_is_the_next_step() -> None:
    ctl = Controller(ControllerParams(style='5', filter='lowlag'))
    for k in range(30):
        t = 0.02 * k
        ctl.on_chassis(syn.chassis(t, roll_rate=0.05 if k > 10 else 0.0))
        ctl.on_boom(syn.boom(t, roll_rate=0.02))
        peeked = ctl.peek(t)
        assert_same_output(peeked, ctl.step(t))
