"""The control laws' per-tick work compiled by numba (compiled.py chooses the path): the
estimated law's tick (laws/estimated.py), one loop over the cases per part (end-stop term,
terrain gate, mode term, lock term with the smoothing and the outputs) instead of ~150 numpy
calls on (n,) arrays, and the trigger state machine's step (state_machine.py) instead of ~20.
Each does the numpy path's float operations in its order, so the two agree to the last bit
(tests/controller/test_compiled_law.py). The transcendentals (tan, exp) depend only on
parameters and the tick's dt: `coefficients` takes them from numpy (one call each, on the
numpy path's arguments), whose results do not depend on an array's length or a value's place
in it, and the law keeps them while dt repeats.

np.clip, np.maximum and np.nan_to_num are written out with numpy's NaN rules (a NaN operand
passes through clip and maximum). A division whose divisor may be 0 is guarded: numba would
raise where numpy gives inf or NaN, and the numpy path takes its non-finite branch there.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from .compiled import Kernel

F = npt.NDArray[np.float64]
B = npt.NDArray[np.bool_]
_BIG = 1.7976931348623157e308  # np.nan_to_num's stand-in for +inf


def _arguments(dt: float, f0: F, w: F, terrain_tau: F, lock_tau: F, smooth: F, gate_f: F,
               hi_f: float) -> tuple[F, F]:
    """The arguments of the tick's tan and exp, by the numpy path's expressions: tan of the
    resonators' pi * min(f0 dt, 0.45) (the mode term's (n,), the terrain gate's three first
    stages and its second), exp of the first-order stages' -w dt and -dt / tau (mode term,
    terrain powers, lock powers, smoothing: 0 where it is off; (4 n,))."""
    n = f0.shape[0]
    ta, ea = np.empty(n + 4), np.empty(4 * n)
    for i in range(n):
        a = f0[i] * dt
        ta[i] = math.pi * (a if a < 0.45 else 0.45)
        ea[i] = -w[i] * dt
        ea[n + i] = -dt / terrain_tau[i]
        ea[2 * n + i] = -dt / lock_tau[i]
        ea[3 * n + i] = -dt / smooth[i] if smooth[i] > 0.0 else 0.0
    for j in range(4):
        a = (gate_f[j] if j < 3 else hi_f) * dt
        ta[n + j] = math.pi * (a if a < 0.45 else 0.45)
    return ta, ea


arguments = Kernel(_arguments)


class Coefficients(NamedTuple):
    """What the tick's transcendentals give for one dt (the numpy path's tan and exp of
    `arguments`): rows of (n,) unless noted."""

    g_mode: F  # the mode term's resonator: tan
    g_gate: F  # (4,) the terrain gate's resonators: three first stages, its second stage
    e_mode: F  # exp, the mode term's low-pass stages
    e_terrain: F  # exp, the terrain gate's powers
    e_lock: F  # exp, the lock term's powers
    e_smooth: F  # exp, the smoothing (where it is on)


def coefficients(dt: float, f0: F, w: F, terrain_tau: F, lock_tau: F, smooth: F, gate_f: F,
                 hi_f: float) -> Coefficients:
    """The tick's tan and exp for `dt`: one numpy call each (numpy's own functions, so the
    numpy path's bits, whatever the array's length)."""
    ta, ea = arguments(dt, f0, w, terrain_tau, lock_tau, smooth, gate_f, hi_f)
    g, e = np.tan(ta), np.exp(ea)
    n = f0.shape[0]
    return Coefficients(g[:n], g[n:], e[:n], e[n:2 * n], e[2 * n:3 * n], e[3 * n:])


# ------------------------------------------------------------------ the end-stop term
def _endstop(e_rate: F, e_ang: F, wb: F, b_angle: F, u_chassis: B, u_boom: B, gate_open: B,
             failsafe: B, m: B, dflt: F, trig: F, par: F, onoff: B, force: B) -> tuple[F, B, B]:
    """The skyhook or force law on the estimates behind the end-stop gate. par rows: angle
    gain, skyhook gain, reference rate, min relative rate, gate angle, look-ahead. Returns
    (rate, the estimate usable, the rate raised)."""
    n = e_rate.shape[0]
    er, ok_e, on = np.empty(n), np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.bool_)
    for i in range(n):
        v = e_rate[i] + par[0, i] * e_ang[i]
        w, lo, hi = wb[i], dflt[i], trig[i]
        ok = u_chassis[i] & u_boom[i] & math.isfinite(v) & math.isfinite(w)
        vg = v if ok else math.nan
        # triggers.skyhook_rate(vg, w, lo, hi, gain, onoff)
        ratio = hi
        if w != 0.0:
            ratio = par[1, i] * vg / w
            if not math.isfinite(ratio):
                ratio = hi
        ratio = ratio if ratio > lo else lo
        ratio = ratio if ratio < hi else hi
        r = lo
        if vg * w > 0.0:
            r = hi if onoff[i] else ratio
        if force[i]:
            r = lo
            if v * w > 0.0:
                f = par[1, i] * abs(v) / par[2, i]
                f = f if (math.isnan(f) or f > lo) else lo
                f = f if (math.isnan(f) or f < hi) else hi
                r = 0.0 if math.isnan(f) else (_BIG if f == math.inf else f)
        if not abs(w) > par[3, i]:
            r = lo
        near = (par[4, i] <= 0.0) | (abs(b_angle[i] + w * par[5, i]) > par[4, i])
        e_on = m[i] & gate_open[i] & (not failsafe[i]) & ok & near & (r > lo)
        er[i], ok_e[i], on[i] = (r if e_on else lo), ok, e_on
    return er, ok_e, on


endstop = Kernel(_endstop)


# ------------------------------------------------------------------ the terrain gate
def _terrain(gate: F, ok_e: B, chassis: F, e_ang: F, g: F, gain: F, e_power: F, ratio: F,
             free: F) -> tuple[F, B]:
    """The terrain gate's filters and powers (11, n) after the tick, and where it is open.
    g (4,): the resonators' tan (three first stages, the second stage); gain (4,): their k;
    e_power (n,): the powers' exp."""
    n = ok_e.shape[0]
    new = np.zeros((11, n))
    open_ = np.empty(n, dtype=np.bool_)
    y = np.empty(3)
    # per resonator as laws.estimated.resonator: a1, a2, g a2
    res = np.empty((4, 4))
    for j in range(4):
        a1 = 1.0 / (1.0 + g[j] * (g[j] + gain[j]))
        res[1, j], res[2, j], res[3, j] = a1, g[j] * a1, g[j] * (g[j] * a1)
    kt = 1.0 - e_power
    for i in range(n):
        if ok_e[i]:
            for j in range(3):
                x = e_ang[i] if j == 2 else chassis[i]
                ic1, ic2 = gate[j, i], gate[3 + j, i]
                v3 = x - ic2
                v1 = res[1, j] * ic1 + res[2, j] * v3
                v2 = ic2 + res[2, j] * ic1 + res[3, j] * v3
                new[j, i], new[3 + j, i] = 2.0 * v1 - ic1, 2.0 * v2 - ic2
                y[j] = gain[j] * v1
            ic1, ic2 = gate[6, i], gate[7, i]
            v3 = y[0] - ic2
            v1 = res[1, 3] * ic1 + res[2, 3] * v3
            v2 = ic2 + res[2, 3] * ic1 + res[3, 3] * v3
            new[6, i], new[7, i] = 2.0 * v1 - ic1, 2.0 * v2 - ic2
            y[0] = gain[3] * v1
            for j in range(3):
                p = gate[8 + j, i]
                new[8 + j, i] = p + (y[j] * y[j] - p) * kt[i]
        p_hi, p_lo, p_bo = new[8, i], new[9, i], new[10, i]
        r, f = ratio[i], free[i]
        open_[i] = (r <= 0.0) | (p_hi > r * r * p_lo) | ((f > 0.0) & (p_bo > f * f * p_lo))
    return new, open_


terrain = Kernel(_terrain)


# ------------------------------------------------------------------ the mode term
def _mode(lf: F, ok_e: B, e_rate: F, wb: F, er: F, terrain_open: B, bp: B, g: F, kq: F,
          e_low: F, gain: F, ref: F, dflt: F, top: F, on: B, m: B, gate_open: B,
          failsafe: B) -> tuple[F, F, B]:
    """The mode term's filter (2, n) after the tick (band-pass where `bp`, else two low-pass
    stages), the larger of its rate and `er`, and where it is raised (`on`, changed in place).
    g, kq (n,): the resonator's tan and k; e_low (n,): the low-pass' exp."""
    n = ok_e.shape[0]
    new, out = np.zeros((2, n)), np.empty(n)
    for i in range(n):
        lo, r = dflt[i], er[i]
        v = 0.0
        if ok_e[i]:
            ic1, ic2 = lf[0, i], lf[1, i]
            if bp[i]:
                a1 = 1.0 / (1.0 + g[i] * (g[i] + kq[i]))
                a2 = g[i] * a1
                v3 = e_rate[i] - ic2
                v1 = a1 * ic1 + a2 * v3
                v2 = ic2 + a2 * ic1 + g[i] * a2 * v3
                new[0, i], new[1, i] = 2.0 * v1 - ic1, 2.0 * v2 - ic2
                v = kq[i] * v1
            else:
                kl = 1.0 - e_low[i]
                s1 = ic1 + (e_rate[i] - ic1) * kl
                v = ic2 + (s1 - ic2) * kl
                new[0, i], new[1, i] = s1, v
        c = lo
        if ok_e[i] & terrain_open[i] & (v * wb[i] > 0.0) & (gain[i] > 0.0):
            c = gain[i] * abs(v) / ref[i]
            c = c if (math.isnan(c) or c > lo) else lo
            c = c if (math.isnan(c) or c < top[i]) else top[i]
            c = 0.0 if math.isnan(c) else (_BIG if c == math.inf else c)
        r = r if (r >= c or math.isnan(r)) else c
        out[i] = r
        on[i] = m[i] & gate_open[i] & (not failsafe[i]) & (r > lo)
    return new, out, on


mode = Kernel(_mode)


# ------------------------------------------------------------------ lock term, smoothing, outputs
def _finish(er: F, on: B, ok_e: B, lock: F, have_lock: bool, run_lock: bool, rates: F,
            e_lock: F, lock_par: F, prev: F, smooth: bool, e_smooth: F, smooth_tau: F, m: B,
            gate_open: B, failsafe: B, dflt: F) -> tuple[F, B, F, F]:
    """The lock term (when `run_lock`: powers (2, n) after the tick, from `lock` or, without
    `have_lock`, a restart), the smoothing toward `prev` (when `smooth`); returns (rate, where
    it is raised, the state's rate, the lock powers). lock_par rows: lock rate, lock ratio,
    lock current's rate; rates (2, n): estimated chassis and boom rates to ground; e_lock,
    e_smooth (n,): the powers' and the smoothing's exp."""
    n = er.shape[0]
    rate, raised, state, new = np.empty(n), np.empty(n, dtype=np.bool_), np.empty(n), lock.copy()
    for i in range(n):
        r, e_on, lo = er[i], on[i], dflt[i]
        if run_lock:
            lr, lq = lock_par[0, i], lock_par[1, i]
            big0 = lr * lr * 4.0
            l0, l1 = (lock[0, i], lock[1, i]) if have_lock else (big0, 0.0)
            if ok_e[i]:
                x0, x1 = rates[0, i], rates[1, i]
                kk = 1.0 - e_lock[i]
                l0, l1 = l0 + (x0 * x0 - l0) * kk, l1 + (x1 * x1 - l1) * kk
            else:
                l0, l1 = big0, 0.0
            new[0, i], new[1, i] = l0, l1
            if ok_e[i] & (lr > 0.0) & (l0 < lr * lr) & (l1 >= lq * lq * l0):
                r = r if (r >= lock_par[2, i] or math.isnan(r)) else lock_par[2, i]
            e_on = m[i] & gate_open[i] & (not failsafe[i]) & (r > lo)
        if smooth:
            ks = 1.0 - e_smooth[i] if smooth_tau[i] > 0.0 else 1.0
            r = prev[i] + (r - prev[i]) * ks
            e_on = m[i] & (not failsafe[i]) & (r > lo * (1.0 + 1e-9))
        rate[i], raised[i] = (r if e_on else lo), e_on
        state[i] = lo if failsafe[i] else r
    return rate, raised, state, new


finish = Kernel(_finish)


# ------------------------------------------------------------------ the trigger state machine
def _machine(t_off: F, active: B, now: float, event: B, reset: B, has_reset: bool, hold: F, ramp: F,
             low: F, high: F, modes: npt.NDArray[np.int64]) -> tuple[F, npt.NDArray[np.int64], F, B]:
    """state_machine.TriggerStateMachine.step: (rate, mode, t_off, active) after the tick;
    modes = DamperMode's (triggered, hold, ramp, default)."""
    n = t_off.shape[0]
    rate, mode, t_new = np.empty(n), np.empty(n, dtype=np.int64), np.empty(n)
    for i in range(n):
        t, act, ev = t_off[i], active[i], event[i]
        if has_reset and reset[i]:
            t, act = math.nan, False
        if ev:
            t = math.nan
        elif act:
            t = now
        elapsed = now - t
        in_hold = elapsed < hold[i]
        left = hold[i] + ramp[i] - elapsed
        # with ramp 0 the ramp never runs (left > 0 is in_hold): no division by 0
        in_ramp = (not in_hold) & (left > 0.0) & (ramp[i] > 0.0)
        r, k = low[i], 3
        if ev or in_hold:
            r, k = high[i], 0 if ev else 1
        elif in_ramp:
            frac = left / ramp[i]
            frac = frac if frac < 1.0 else 1.0  # left > 0: the lower bound 0 never binds
            r, k = low[i] + (high[i] - low[i]) * frac, 2
        rate[i], mode[i] = r, modes[k]
        t_new[i] = math.nan if k == 3 else t
    return rate, mode, t_new, event.copy()


machine = Kernel(_machine)
