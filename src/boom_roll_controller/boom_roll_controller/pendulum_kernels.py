"""The pendulum estimator's per-pot-sample path compiled by numba (compiled.py chooses the path):
both alpha-beta trackers, the suspension torque, the pot history's three signals and the state
"now", one loop over the cases in one call; for a GPS sample, the runs' steps through the
history (their lengths and interpolated inputs; estimator_kernels propagates) and the posterior's
update; the estimates at a tick. The numpy path (PendulumEstimator) is the reference; this does its float operations in
its order.

The suspension physics is boom_roll_common.suspension's own SCALAR definition, compiled here
(its source hash is part of the kernel's cache key); the MR table is looked up the way
np.interp computes it. Exactness: every operation but a transcendental gives numpy's bits. The
trackers' and the coil's exponentials depend on the step only and come in computed by numpy
(`ex`), so the trackers stay numpy's to the bit; the hysteretic states' exponentials (Bouc-Wen,
LuGre) depend on the state and are libm's here, which differs from numpy's SIMD exp by an ulp
in a few per cent of values: the torque, and what it drives, agree to ~1e-15 relative, not to
the bit (tests/controller/test_compiled_estimator.py holds them to a bound).
"""
from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from boom_roll_common import suspension
from boom_roll_common.damper import CURRENT_TABLE_A, RATE_TABLE_NS_M

from . import estimator_kernels
from .compiled import Kernel, source_stamp
from .estimator_kernels import step_row

F = npt.NDArray[np.float64]
B = npt.NDArray[np.bool_]

V_REF = 0.075  # m/s, the damper velocity at which the study's current/rate table holds
EPS_T = 1e-7  # s, instants closer than this are one (PendulumEstimator's)
_MAX = float(np.finfo(np.float64).max)
_TI = np.asarray(CURRENT_TABLE_A, dtype=np.float64)
_TC = np.asarray(RATE_TABLE_NS_M, dtype=np.float64)

# the columns of the per-case constants (PendulumEstimator.set_plant builds them)
PARAMS = ('pot_bandwidth', 'coil_time_constant', 'damper_lever_arm', 'preyield_displacement',
          'yield_fraction_0A', 'yield_slope', 'friction', 'friction_excess', 'inv_stribeck_velocity',
          'bristle_stiffness', 'bristle_damping', 'stop_angle', 'centering_stiffness',
          'suspension_damping', 'stop_stiffness', 'stop_damping')

_S = suspension.SCALAR
coil_step, bouc_wen_step, yield_split, mr_force = _S.coil_step, _S.bouc_wen_step, _S.yield_split, _S.mr_force
lugre_g, lugre_step, friction_torque = _S.lugre_g, _S.lugre_step, _S.friction_torque
stop_penetration, suspension_torque = _S.stop_penetration, _S.suspension_torque


def finite(x: float) -> float:
    """np.nan_to_num of one float: NaN 0, +-inf the largest finite floats."""
    if x != x:
        return 0.0
    if x > _MAX:
        return _MAX
    if x < -_MAX:
        return -_MAX
    return x


def table_rate(i: float) -> float:
    """N*s/m, the MR table rate at coil current i (A): np.interp's arithmetic on the table."""
    last = _TI.shape[0] - 1
    if i != i:
        return i
    if i < _TI[0]:
        return float(_TC[0])
    if i > _TI[last]:
        return float(_TC[last])
    j = 0
    while j < last and _TI[j + 1] <= i:
        j += 1
    if j == last or _TI[j] == i:
        return float(_TC[j])
    slope = (_TC[j + 1] - _TC[j]) / (_TI[j + 1] - _TI[j])
    return float(slope * (i - _TI[j]) + _TC[j])


def tracker(angle: float, rate: float, dt: float, roll: float, meas: float, good: bool,
            stale: float, z: float) -> tuple[float, float, bool]:
    """estimator.alpha_beta of one case, z = exp(-w dt) given: (angle, rate, restarted)."""
    restart = good and (not math.isfinite(angle) or dt <= 0.0 or dt > stale)
    measured = math.isfinite(meas)
    if restart:
        return roll, (meas if measured else 0.0), True
    if not good:
        return angle, rate, False
    alpha = 1.0 - z * z
    d = 1.0 - z
    beta = d * d / dt
    pred = angle + rate * dt
    res = roll - pred
    return pred + alpha * res, (meas if measured else rate + beta * res), False


def torque(a: int, st: tuple[F, F, F], i_cmd: float, h: float, decay: float, dphi: float,
           restart: bool, phi: float, v: float, c: F) -> float:
    """PendulumEstimator._torque of case a: row a of st = (i_mr, w_mr, z_f) advanced over the step h
    (s, coil decay exp(-h / tau) given) and the relative roll increment dphi; returns the
    suspension torque (N*m) at relative roll phi, rate v; c: the case's constants (PARAMS)."""
    rd = c[2]
    if restart:
        i_mr, w_mr = i_cmd, 0.0
    else:
        i_mr = coil_step(st[0][a], i_cmd, decay)
        w_mr = bouc_wen_step(st[1][a], rd * dphi, c[3])
    f_y, c0 = yield_split(table_rate(i_mr), min(max(i_mr, 0.0), 2.0), c[4], c[5], V_REF)
    f_mr = mr_force(f_y, w_mr, c0, rd * v)
    tc, s0 = c[6], c[9]
    g = max(lugre_g(v, tc, c[7], c[8]), 1e-9)
    z_old = st[2][a]
    z_f = 0.0 if restart else lugre_step(z_old, dphi, g, s0)
    dz = (z_f - z_old) / h if h > 0.0 else 0.0
    t_f = friction_torque(z_f, dz, s0, c[10])
    pen = stop_penetration(phi, c[11])
    st[0][a], st[1][a], st[2][a] = i_mr, w_mr, z_f
    return float(suspension_torque(phi, v, f_mr, t_f, pen, c[12], c[13], rd, c[14], c[15]))


def held(hv: F, s: int, a: int, col: int, prev: int, value: float, good: bool, default: float) -> None:
    """History.set_held of one case: signal s at column col is value where good, else the
    column prev's (default when prev < 0)."""
    if good:
        hv[s, a, col] = value
    else:
        hv[s, a, col] = hv[s, a, prev] if prev >= 0 else default


def _lookup(ts: F, tq: float) -> tuple[int, int, float]:
    """History.at_signals' lookup of one time tq in the kept stamps ts (oldest first): the
    indices into ts of the samples below and above, and the weight of the one above."""
    count = ts.shape[0]
    k, top = 0, count  # np.searchsorted(ts, tq, side='right'), NaN past the end
    while k < top:
        mid = (k + top) // 2
        if ts[mid] <= tq or tq != tq:
            k = mid + 1
        else:
            top = mid
    lo, hi = min(max(k - 1, 0), count - 1), min(max(k, 0), count - 1)
    w = (tq - ts[lo]) / (ts[hi] - ts[lo]) if hi > lo else 0.0
    return lo, hi, min(max(finite(w), 0.0), 1.0)


def _run_inputs(t: F, pos: int, count: int, hv: F, t0: F, t1: F,
                mask: B) -> tuple[F, F, F, B]:
    """PendulumEstimator._run's steps from t0 to t1 (n,) through the history (stamps t, ring
    position pos, count kept; signals hv (3, n, size)): (their rounded lengths, torques held,
    rate jumps, which rows step), each (n, J)."""
    size, n = t.shape[0], t0.shape[0]
    order = np.empty(count, dtype=np.int64)
    ts = np.empty(count)
    for i in range(count):
        order[i] = (pos - count + i) % size
        ts[i] = t[order[i]]
    lo, hi = math.inf, -math.inf
    for a in range(n):
        if mask[a]:
            lo, hi = min(lo, t0[a]), max(hi, t1[a])
    inner = [s for s in ts if s > lo + EPS_T and s < hi - EPS_T]
    steps = len(inner) + 1
    keys, tau_bar, dw = np.zeros((n, steps)), np.empty((n, steps)), np.empty((n, steps))
    M = np.zeros((n, steps), dtype=np.bool_)
    for a in range(n):
        p0, u0, w0 = t0[a], 0.0, 0.0
        for j in range(steps + 1):
            p = t0[a] if j == 0 else max(min(inner[j - 1], t1[a]) if j < steps else t1[a], t0[a])
            i_lo, i_hi, wq = _lookup(ts, p)
            u = hv[1, a, order[i_lo]] * (1.0 - wq) + hv[1, a, order[i_hi]] * wq
            w = hv[2, a, order[i_lo]] * (1.0 - wq) + hv[2, a, order[i_hi]] * wq
            if j > 0:
                h = p - p0
                tau_bar[a, j - 1], dw[a, j - 1] = 0.5 * (u0 + u), w - w0
                M[a, j - 1] = mask[a] and h > EPS_T
                if M[a, j - 1]:
                    keys[a, j - 1] = np.rint(h * 1e7) / 1e7
            p0, u0, w0 = p, u, w
    return keys, tau_bar, dw, M


run_inputs = Kernel(_run_inputs, uses=(_lookup, finite), error_model='numpy')


def _gps_update(x: F, P: F, z: F, r: F, restart: B, upd: B, xm: F, Pm: F, p0: F) -> tuple[F, F]:
    """The posterior after a GPS value z (n,) of variance r: where `upd`, estimator's
    kalman_update of the propagated (x (n, 5), P (n, 5, 5)); where `restart`, z with the
    diagonal covariance (r, p0[1:]); elsewhere (xm, Pm) as they were. New arrays."""
    xo, Po = xm.copy(), Pm.copy()
    k = np.empty(5)
    for a in range(x.shape[0]):
        if restart[a]:
            xo[a, :] = 0.0
            xo[a, 0] = z[a]
            Po[a, :, :] = 0.0
            Po[a, 0, 0] = r[a]
            for i in range(1, 5):
                Po[a, i, i] = p0[i]
        elif upd[a]:
            s = P[a, 0, 0] + r[a]
            res = z[a] - x[a, 0]
            for i in range(5):
                k[i] = P[a, i, 0] / s
                xo[a, i] = x[a, i] + k[i] * res
            for i in range(5):
                for j in range(5):
                    Po[a, i, j] = 0.5 * ((P[a, i, j] - k[i] * P[a, 0, j]) + (P[a, j, i] - k[j] * P[a, 0, i]))
    return xo, Po


gps_update = Kernel(_gps_update, error_model='numpy')


def _max0(v: float) -> float:
    """np.maximum(v, 0.0) (NaN and -0.0 kept)."""
    return v if v >= 0.0 or v != v else 0.0


def _lead(x: F, a: int, tau: float, acc: float) -> tuple[float, float]:
    """(angle, rate) of row a of x (angle, rate first) extrapolated over tau at acceleration acc."""
    return x[a, 0] + x[a, 1] * tau + 0.5 * acc * tau * tau, x[a, 1] + acc * tau


def _estimate(now: float, xk: F, t_meas: F, b_angle: F, b_rate: F, b_stamp: F, track_boom: B,
              pendulum: B, xn: F, tn: F, a1: F, tau_last: F, inv_ie: F, f_angle: F,
              f_rate: F) -> tuple[F, F, F, F]:
    """PendulumEstimator.estimate at now: (chassis roll, chassis rate, boom angle to ground,
    boom rate to ground), the model's where `pendulum`, the kinematic filter's (state xk
    (n, 3) at t_meas, RollEstimator.estimate) elsewhere; a1 (n, 5): theta'' per state."""
    n = xn.shape[0]
    out = np.empty((4, n))
    for a in range(n):
        if pendulum[a]:
            tau = _max0(now - tn[a]) if math.isfinite(tn[a]) else math.nan
            acc = ((a1[a, 0] * xn[a, 0] + a1[a, 2] * xn[a, 2]) + a1[a, 4] * xn[a, 4]) \
                + (a1[a, 1] * xn[a, 1] + a1[a, 3] * xn[a, 3])  # einsum's order
            ang, w = _lead(xn, a, tau, acc + finite(tau_last[a]) * inv_ie[a])
            pa, pr, boom = f_angle[a], f_rate[a], True
        else:
            tk = now - t_meas[a]
            tau = _max0(tk) if math.isfinite(tk) else math.nan
            ang, w = _lead(xk, a, tau, xk[a, 2])
            pa, pr, boom = b_angle[a], b_rate[a], track_boom[a]
        tb = _max0(now - b_stamp[a])
        pb = pa + pr * (tb if math.isfinite(tb) else 0.0)
        if boom:
            out[0, a], out[1, a], out[2, a], out[3, a] = ang - pb, w - pr, ang, w
        else:
            out[0, a], out[1, a], out[2, a], out[3, a] = ang, w, ang + pb, w + pr
    return out[0], out[1], out[2], out[3]


estimate = Kernel(_estimate, uses=(_max0, _lead, finite), error_model='numpy')


def _make(stamp: str):  # type: ignore[no-untyped-def]
    # `stamp` (the physics sources' hash) is the kernel's one closure cell: numba's cache key
    # hashes the cells, so a change in suspension.py compiles anew
    def on_pot(t: float, roll: F, rate: F, good: B, stale: F, dt: F, ex: F, b_angle: F, b_rate: F,
               b_stamp: F, f_angle: F, f_rate: F, i_cmd: F, i_mr: F, w_mr: F, z_f: F, tau_last: F,
               c: F, hv: F, col: int, prev: int, xn: F, tn: F, ks: F, phi: F, gam: F, kappa: F,
               need: F, carry: F) -> int:
        """One pot sample at t of every case: both trackers' (angle, rate), b_stamp, the
        suspension states (i_mr, w_mr, z_f), tau_last, the history's newest column and the
        state now xn, tn advanced in place (n,); ex (3, n): exp(-w dt) of both trackers and
        exp(-dt / tau) of the coil. The step of xn takes the discretisation of ks[q] (phi
        (K, n, 5, 5), gam (K, n, 5)) equal to its rounded length; a row whose length is not in
        ks is left to the caller: need[a] its key (else -1), carry[a] its (torque, rate jump).
        Returns how many rows were left."""
        if len(stamp) == 0:
            raise ValueError('no source stamp')
        y = np.empty(5)
        st = (i_mr, w_mr, z_f)
        left = 0
        for a in range(roll.shape[0]):
            g, d, r, m = good[a], dt[a], roll[a], rate[a]
            b_angle[a], b_rate[a], _ = tracker(b_angle[a], b_rate[a], d, r, m, g, stale[a], ex[0, a])
            if g:
                b_stamp[a] = t
            held(hv, 0, a, col, prev, r, g, math.nan)
            phi_prev, w_prev = f_angle[a], f_rate[a]
            fa, fr, restart = tracker(phi_prev, w_prev, d, r, m, g, stale[a], ex[1, a])
            f_angle[a], f_rate[a] = fa, fr
            upd = g and not restart
            d_t = d if g else 0.0
            h = 0.0 if restart or not math.isfinite(d_t) else max(d_t, 0.0)
            decay = (1.0 if h == 0.0 else ex[2, a]) if c[a, 1] > 0.0 else 0.0
            dphi = 0.0 if restart else finite(fa - phi_prev)
            tau = torque(a, st, i_cmd[a], h, decay, dphi, restart, finite(fa), finite(fr), c[a])
            tau_prev = tau_last[a]
            if g:
                tau_last[a] = tau
            tau_now, w_now = finite(tau_last[a]), finite(fr)
            held(hv, 1, a, col, prev, tau_now, g, tau_now)
            held(hv, 2, a, col, prev, w_now, g, w_now)
            need[a] = -1.0
            if not (upd and math.isfinite(xn[a, 0]) and t > tn[a]):
                continue
            hn = t - tn[a]
            tn[a] = t
            if hn <= EPS_T:
                continue
            key = np.rint(hn * 1e7) / 1e7
            tau_bar, dw = 0.5 * (tau_prev + tau), finite(fr - w_prev)
            q = 0
            while q < ks.shape[0] and ks[q] != key:
                q += 1
            if q < ks.shape[0]:
                step_row(xn, a, phi[q, a], gam[q, a], tau_bar, kappa[a] * dw, y)
            else:
                need[a], carry[a, 0], carry[a, 1] = key, tau_bar, dw
                left += 1
        return left
    return on_pot


on_pot = Kernel(_make(source_stamp([suspension, estimator_kernels])),
                uses=(finite, table_rate, tracker, torque, held, step_row, *_S), error_model='numpy')
