"""CommandScheduler: immediate forwarding, repeats at the rate, 0 A after the timeout."""
from __future__ import annotations

import numpy as np
import pytest

from boom_roll_bridge.command import CommandScheduler
from boom_roll_common.samples import DamperCommandSample, DamperMode


def cmd(a: float) -> DamperCommandSample:
    return DamperCommandSample(stamp=0.0, currents=np.full(4, a), damping_rate=0.0,
                               mode=DamperMode.TRIGGERED, trigger='wing')


def run(s: CommandScheduler, events, until: float):
    """events: {time: current}; ticks every tick period; returns [(t, current, timed_out)]."""
    out, t, k = [], 0.0, 0
    pending = sorted(events.items())
    while t <= until + 1e-12:
        while pending and pending[0][0] <= t + 1e-12:
            _, a = pending.pop(0)
            tx = s.on_command(cmd(a), t)
            out.append((round(t, 6), float(tx.command.currents[0]), tx.timed_out))
        tx = s.on_tick(t)
        if tx is not None:
            out.append((round(t, 6), float(tx.command.currents[0]), tx.timed_out))
        k += 1
        t = k * s.tick_period_s
    return out


def test_zero_amps_before_any_command():
    out = run(CommandScheduler(50.0, 0.2), {}, 0.1)
    assert [o[1:] for o in out] == [(0.0, True)] * len(out) and len(out) == 6


def test_commands_forwarded_then_repeated_then_timeout():
    s = CommandScheduler(50.0, 0.2)
    out = run(s, {0.0: 1.0, 0.02: 1.5}, 0.4)
    times = [t for t, _, _ in out]
    assert np.all(np.diff(times) <= 0.02 + 1e-9), 'a frame at least every period'
    assert (0.0, 1.0, False) in out and (0.02, 1.5, False) in out
    forwarded = [o for o in out if not o[2]]
    assert forwarded[-1][0] <= 0.22 and all(c == 1.5 for t, c, _ in forwarded if t > 0.02)
    assert all(c == 0.0 for t, c, to in out if t > 0.225) and s.timed_out and s.timeouts == 1


def test_no_double_frames_when_controller_runs_at_the_rate():
    s = CommandScheduler(50.0, 0.2)
    out = run(s, {k * 0.02: 1.0 for k in range(1, 10)}, 0.19)
    assert [t for t, _, _ in out if t >= 0.02] == pytest.approx([k * 0.02 for k in range(1, 10)])


@pytest.mark.parametrize('rate, timeout, match', [(0.0, 0.2, 'command rate must be > 0 Hz, got 0'),
                                                  (50.0, 0.0, 'command timeout must be > 0 s')])
def test_bad_arguments(rate, timeout, match):
    with pytest.raises(ValueError, match=match):
        CommandScheduler(rate, timeout)
