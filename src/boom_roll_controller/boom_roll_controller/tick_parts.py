"""Two parts of the control tick that every law shares, each as the numpy reference and as a
numba kernel doing the same float operations in the same order (compiled.py chooses; the
core calls `health` and `finish`):

- `health`: every input's health at the tick (fresh, stale, never received, ahead of the
  clock), which inputs fail a case's needs, the fail-safe, and the filtered rates the laws
  may use (NaN where their input is not usable);
- `finish`: the command from the rate and mode the laws gave: the default rate where no law
  raised it or the fail-safe holds, the damper current (finite, 0-2 A; the compiled path takes
  it from boom_roll_common.damper's scalar form), the trigger code, the counters and the duty
  cycle.

On one case the numpy path's cost is its calls, not its arithmetic: ~40 ufunc calls per tick
here, one call each compiled. tests/controller/test_tick_parts.py holds the two paths equal to
the last bit.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from boom_roll_common.damper import (
    CURRENT_MAX_A,
    CURRENT_MIN_A,
    current_to_rate,
    rate_to_current,
    rate_to_current_one,
)
from boom_roll_common.samples import DamperMode

from .compiled import Kernel
from .inputs import Health, Input

F = npt.NDArray[np.float64]
B = npt.NDArray[np.bool_]
Ints = npt.NDArray[np.int64]

_OK, _STALE, _NO_SAMPLE, _AHEAD = int(Health.OK), int(Health.STALE), int(Health.NO_SAMPLE), int(Health.AHEAD)
_CH, _BR = int(Input.CHASSIS), int(Input.BOOM_ROLL)
_M_DEFAULT, _M_TRIGGERED, _M_FAILSAFE = (int(DamperMode.DEFAULT), int(DamperMode.TRIGGERED),
                                        int(DamperMode.FAILSAFE))


class TickHealth(NamedTuple):
    """The inputs at a tick (arrays (n_inputs, n) or (n,))."""

    health: Ints  # Health of every input
    ahead_code: Ints | None  # the arrival codes with AHEAD marked, if a sample is ahead
    usable: B
    failing: B  # the inputs failing a case's needs
    failsafe: B  # (n,)
    chassis_rate: F  # (n,) filtered, NaN where the chassis input is not usable
    boom_rate: F  # (n,) filtered boom rate, NaN where the boom roll is not usable
    rate_to_ground: F  # (n,) chassis_rate + boom_rate
    chassis_rate_ok: B  # (n,) chassis_rate finite


class Finished(NamedTuple):
    """The tick's command and counters (arrays (n,))."""

    rate: F  # N*s/m
    mode: Ints  # DamperMode
    current: F  # A
    code: Ints  # the trigger name's code, 0 where not raised
    raised_ticks: Ints
    trigger_count: Ints
    failsafe_count: Ints
    duty_cycle: F


def _health_numpy(now: float, lg: F, codes: Ints, stale_timeout: F, need: B, chassis_rate: F,
                  boom_rate: F) -> TickHealth:
    age = now - lg
    ok = codes == _OK
    # A stamp far ahead of the clock would look fresh until the clock caught up, hiding a
    # dead sensor: invalid, and it stays so until a new sample replaces it.
    ahead = ok & (-age > stale_timeout)
    ahead_code = None
    if ahead.any():
        codes = ahead_code = np.where(ahead, _AHEAD, codes)
        ok = ok & ~ahead
    stale = ok & (age > stale_timeout)  # also true while never received (-inf)
    health = codes
    if stale.any():
        health = np.where(stale, np.where(np.isneginf(lg), _NO_SAMPLE, _STALE), codes)
    usable = health == _OK
    failing = need & ~usable
    cr = np.where(usable[_CH], chassis_rate, np.nan)
    br = np.where(usable[_BR], boom_rate, np.nan)
    return TickHealth(health, ahead_code, usable, failing, failing.any(axis=0), cr, br, cr + br,
                      np.isfinite(cr))


def _health_kernel(now: float, last_good: F, code: Ints, stale_timeout: F, need: B, chassis_rate: F,
                   boom_rate: F) -> tuple[Ints, Ints, bool, B, B, B, F, F, F, B]:
    m, n = last_good.shape
    health, marked = np.empty((m, n), np.int64), np.empty((m, n), np.int64)
    usable, failing = np.empty((m, n), np.bool_), np.empty((m, n), np.bool_)
    failsafe = np.zeros(n, np.bool_)
    any_ahead = False
    for k in range(m):
        lg, cd = last_good[k], code[k]
        for i in range(n):
            age = now - lg[i]
            c = cd[i]
            ok = c == _OK
            if ok and -age > stale_timeout[i]:
                c, ok, any_ahead = _AHEAD, False, True
            marked[k, i] = c
            if ok and age > stale_timeout[i]:
                c = _NO_SAMPLE if lg[i] == -np.inf else _STALE
            health[k, i] = c
            usable[k, i] = c == _OK
            failing[k, i] = need[k, i] and c != _OK
            failsafe[i] = failsafe[i] or failing[k, i]
    cr, br, crb, cr_ok = np.empty(n), np.empty(n), np.empty(n), np.empty(n, np.bool_)
    for i in range(n):
        cr[i] = chassis_rate[i] if usable[_CH, i] else np.nan
        br[i] = boom_rate[i] if usable[_BR, i] else np.nan
        crb[i] = cr[i] + br[i]
        cr_ok[i] = np.isfinite(cr[i])
    return health, marked, any_ahead, usable, failing, failsafe, cr, br, crb, cr_ok


_health_compiled = Kernel(_health_kernel)


def health(backend: str, now: float, last_good: tuple[F, ...], code: tuple[Ints, ...],
           stale_timeout: F, need: B, chassis_rate: F, boom_rate: F) -> TickHealth:
    """The inputs at tick `now` from their arrival (last good stamp and latest sample's code
    per input, arrays (n,)), each case's stale_timeout and needs (n_inputs, n), and the
    filtered chassis and (lag-aligned) boom rates."""
    # (np.array: a copy like np.stack, a fifth of its cost on small arrays; and one array
    # type for the kernel, whichever inputs' codes are shared read-only ones)
    lg, codes = np.array(last_good), np.array(code)
    if backend != 'compiled':
        return _health_numpy(now, lg, codes, stale_timeout, need, chassis_rate, boom_rate)
    h, marked, any_ahead, *rest = _health_compiled(now, lg, codes, stale_timeout, need,
                                                   chassis_rate, boom_rate)
    return TickHealth(h, marked if any_ahead else None, *rest)


def _finish_numpy(rate: F, mode: Ints, failsafe: B, default_rate: F, default_current: F, code: Ints,
                  prev_mode: Ints, prev_failsafe: B, raised_ticks: Ints, trigger_count: Ints,
                  failsafe_count: Ints, ticks: int) -> Finished:
    raised = (mode != _M_DEFAULT) & ~failsafe
    rate = np.where(raised, rate, default_rate)
    mode = np.where(failsafe, _M_FAILSAFE, mode).astype(np.int64)
    current = np.where(raised, rate_to_current(rate), default_current)
    # Belt and braces: whatever happened above, a damper only ever sees a finite 0-2 A.
    if not np.all(np.isfinite(current)):
        current = np.nan_to_num(current, nan=CURRENT_MIN_A)
        rate = np.asarray(current_to_rate(current), dtype=np.float64)
    current = np.clip(current, CURRENT_MIN_A, CURRENT_MAX_A)
    rising = ((prev_mode == _M_DEFAULT) | (prev_mode == _M_FAILSAFE)) & (mode == _M_TRIGGERED)
    raised_ticks = raised_ticks + raised
    return Finished(rate, mode, current, np.where(raised, code, 0), raised_ticks,
                    trigger_count + rising, failsafe_count + (failsafe & ~prev_failsafe),
                    raised_ticks / ticks)


def _finish_kernel(rate: F, mode: Ints, failsafe: B, default_rate: F, default_current: F, code: Ints,
                   prev_mode: Ints, prev_failsafe: B, raised_ticks: Ints, trigger_count: Ints,
                   failsafe_count: Ints, ticks: int) -> tuple[bool, F, Ints, F, Ints, Ints, Ints, Ints, F]:
    """_finish_numpy, the damper's own rate_to_current_one for the current; first the check
    that every current is finite (False: nothing else computed)."""
    n = rate.shape[0]
    out_rate, out_mode, current, out_code = np.empty(n), np.empty(n, np.int64), np.empty(n), np.empty(n, np.int64)
    rt, tc, fc, duty = (np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64),
                        np.empty(n))
    for i in range(n):
        raised = mode[i] != _M_DEFAULT and not failsafe[i]
        c = rate_to_current_one(rate[i]) if raised else default_current[i]
        if not np.isfinite(c):
            return False, out_rate, out_mode, current, out_code, rt, tc, fc, duty
        c = c if c > CURRENT_MIN_A else CURRENT_MIN_A  # np.clip's max, then min
        current[i] = c if c < CURRENT_MAX_A else CURRENT_MAX_A
        out_rate[i] = rate[i] if raised else default_rate[i]
        m = _M_FAILSAFE if failsafe[i] else mode[i]
        out_mode[i] = m
        out_code[i] = code[i] if raised else 0
        p = prev_mode[i]
        tc[i] = trigger_count[i] + ((p == _M_DEFAULT or p == _M_FAILSAFE) and m == _M_TRIGGERED)
        fc[i] = failsafe_count[i] + (failsafe[i] and not prev_failsafe[i])
        rt[i] = raised_ticks[i] + raised
        duty[i] = rt[i] / ticks
    return True, out_rate, out_mode, current, out_code, rt, tc, fc, duty


_finish_compiled = Kernel(_finish_kernel, uses=(rate_to_current_one,))


def finish(backend: str, rate: F, mode: Ints, failsafe: B, default_rate: F, default_current: F,
           code: Ints, prev_mode: Ints, prev_failsafe: B, raised_ticks: Ints, trigger_count: Ints,
           failsafe_count: Ints, ticks: int) -> Finished:
    """The tick's command (`ticks` counts this one) from the laws' `rate` and `mode` and each
    case's trigger `code`, the fail-safe, the defaults, the last tick's mode and fail-safe and
    the counters so far."""
    args = (rate, mode, failsafe, default_rate, default_current, code, prev_mode, prev_failsafe,
            raised_ticks, trigger_count, failsafe_count, ticks)
    if backend == 'compiled':
        finite, *out = _finish_compiled(*args)
        if finite:
            return Finished(*out)
    # the numpy path, and the compiled one's rare non-finite current (nan_to_num's repair)
    return _finish_numpy(*args)
