"""Model-based roll estimator (`estimator_model: pendulum`): a Kalman filter over a
roll-plane model of the boom, driven by the suspension torque that the 100 Hz pot (and the
damper command) make nearly known, corrected by the late 10 Hz GPS (docs/estimator_model.md).

Vectorised over cases (arrays (n,)), causal, no ROS. Model, small angles, wings level:

    I_e theta'' = tau_s(phi_b, w_b, I_cmd) - k_g theta + J_q (w_q^2 eta + 2 z_q w_q eta')
                  + M12 phi_b'' + I_e d
    eta''       = -w_q^2 eta - 2 z_q w_q eta' - theta''       (antisymmetric wing flex, rad)
    d'          = white noise (unmodelled angular acceleration, density q)

`I_e = I + M12` (the rigid boom about the pivot, plus the pivot's lateral acceleration coupling
M12 = m_b h_p z_G < 0 with phi'' = theta'' - phi_b''), `eta` the two wings' antisymmetric first
bending mode as an angle (modal inertia J_q = 2 m_q L_q^2 about the pivot), and the suspension
torque from the pot tracker's relative roll phi_b and rate w_b:

    tau_s = -k_c phi_b - c_s w_b - r_d F_MR - T_f - k_stop pen - c_stop w_b [pen != 0]
    F_MR  = F_y(i) w + c0(i) r_d w_b   (Bouc-Wen yield state w, coil current i lagging I_cmd)
    T_f   = sigma0 z + sigma1 z'        (LuGre bristle state z)

Every sample of the pot advances the hysteretic states (exactly, on the pot's increment),
stores the torque in a history beside the pot's, and advances the state "now".
A GPS value stamped s measures theta at s - L (GPS roll + pot at that instant); the filter's
posterior, kept at the last measurement instant, is propagated through the torque history to
s - L, updated, and the state "now" is re-run from there through the history: the delay is
handled exactly, nothing late is treated as fresh. The kinematic filter of the base class
keeps running beside it; cases with `estimator_model: kinematic` take its output.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from boom_roll_common.suspension import ARRAY as S
from boom_roll_common.suspension import table_rate_array

from . import compiled, estimator_kernels, pendulum_kernels
from .estimator import RollEstimator, alpha_beta, kalman_update
from .filters import finite

if TYPE_CHECKING:
    from .params import ControllerParams

F = npt.NDArray[np.float64]
B = npt.NDArray[np.bool_]

V_REF = 0.075  # m/s, the damper velocity at which the study's current/rate table holds
_NX = 5  # theta, theta', eta, eta', d
_EPS_T = 1e-7  # s, instants closer than this are one (float stamps minus float latencies)
_CACHE_MAX = 64
_H_TORQUE, _H_RATE = 1, 2  # signals of the pot history beside the relative roll
# a restarted posterior's variances of theta' (rad/s), eta (rad), eta' (rad/s), d (rad/s^2)
# (theta's is the GPS's own)
_P0 = np.array([0.0, 0.05 ** 2, 0.01 ** 2, 0.06 ** 2, 0.3 ** 2])
_POT_KEYS = 4  # step lengths whose discretisations the compiled on_pot gets at hand


# the ControllerParams fields of the model, in PlantModel order
PLANT_FIELDS = (
    'estimator_boom_inertia', 'estimator_pivot_coupling', 'estimator_gravity_stiffness',
    'estimator_flex_inertia', 'estimator_flex_frequency', 'estimator_flex_damping_ratio',
    'estimator_centering_stiffness', 'estimator_suspension_damping', 'estimator_friction',
    'estimator_friction_breakaway', 'estimator_bristle_stiffness', 'estimator_bristle_damping',
    'estimator_stribeck_velocity', 'estimator_damper_lever_arm', 'estimator_yield_fraction_0A',
    'estimator_yield_fraction_2A', 'estimator_preyield_displacement',
    'estimator_coil_time_constant', 'estimator_stop_angle', 'estimator_stop_stiffness',
    'estimator_stop_damping', 'estimator_model_noise', 'estimator_flex_noise', 'estimator_pot_bandwidth_model')


def plant_arrays(plist: Sequence[ControllerParams]) -> dict[str, F]:
    """The model constants of every case, (n,) arrays keyed by the parameter name without the
    `estimator_` prefix."""
    return {f[len('estimator_'):].removesuffix('_model'): np.array([getattr(p, f) for p in plist], dtype=np.float64)
            for f in PLANT_FIELDS}


def _keys(h: F, mask: B) -> F:
    """The steps h (s) where `mask`, else 0, rounded as the discretisations are cached."""
    out: F = np.asarray(np.round(np.where(mask, h, 0.0), 7), dtype=np.float64)
    return out


def _expm(A: F) -> F:
    """exp(A) of a stack of small matrices (n, k, k): scaling and squaring, Taylor order 10.
    The scaling is each matrix's own, so a case's result does not depend on its batch."""
    norm = np.abs(A).sum(axis=-1).max(axis=-1)
    with np.errstate(divide='ignore'):
        s = np.where(norm > 0.5, np.ceil(np.log2(np.maximum(norm, 1e-300) / 0.5)), 0.0).astype(np.int64)
    X = A / (2.0 ** s)[:, None, None]
    eye = np.broadcast_to(np.eye(A.shape[-1]), A.shape)
    term = eye.copy()
    out = eye.copy()
    for k in range(1, 11):
        term = term @ X / k
        out = out + term
    for j in range(int(s.max()) if s.size else 0):
        out = np.where((s > j)[:, None, None], out @ out, out)
    return out


class PendulumEstimator(RollEstimator):
    """See the module docstring. `pendulum` (n,) bools: the cases whose estimate is the model's
    (the others get the kinematic filter's)."""

    # the pot history also keeps the torque and the model's pot tracker rate at each sample
    HISTORY_SIGNALS = 3

    def __init__(self, n: int, latency: F, process_noise: F, meas_noise: F, pot_bandwidth: F,
                 track_boom: B, plant: dict[str, F], pendulum: B, backend: str | None = None) -> None:
        super().__init__(n, latency, process_noise, meas_noise, pot_bandwidth, track_boom)
        # 'compiled' or 'numpy' (compiled.py): the same floats but for the hysteretic states' exp
        # (libm's in the kernels, numpy's SIMD one here: an ulp apart; pendulum_kernels)
        self.backend = compiled.resolve_backend(backend)
        self.set_plant(plant, pendulum)
        # suspension model states: coil current, Bouc-Wen yield state, LuGre bristle state
        self.i_cmd = np.zeros(n)
        self.i_mr = np.zeros(n)
        self.w_mr = np.zeros(n)
        self.z_f = np.zeros(n)
        self._tau = np.full(n, np.nan)  # torque at the last pot sample
        # a faster pot tracker for the torque and the chassis rate (the lag matters, not noise)
        self.f_angle = np.full(n, np.nan)
        self.f_rate = np.full(n, np.nan)
        # filter posterior at the last measurement instant, and the state "now"
        self.xm = np.full((n, _NX), np.nan)
        self.Pm = np.zeros((n, _NX, _NX))
        self.tm = np.full(n, -np.inf)
        self.xn = np.full((n, _NX), np.nan)
        self.tn = np.full(n, -np.inf)

    def set_plant(self, plant: dict[str, F], pendulum: B) -> None:
        self.pendulum = np.asarray(pendulum, dtype=bool)
        self.c = {k: np.asarray(v, dtype=np.float64) for k, v in plant.items()}
        c = self.c
        n = self.n
        ie = c['boom_inertia'] + c['pivot_coupling']
        wq = 2.0 * math.pi * c['flex_frequency']
        wq2, cq = wq * wq, 2.0 * c['flex_damping_ratio'] * wq
        jq = c['flex_inertia'] / ie
        kg = c['gravity_stiffness'] / ie
        # continuous model x' = A x + G tau / I_e (+ the phi_b'' impulse, see _advance)
        A = np.zeros((n, _NX, _NX))
        A[:, 0, 1] = 1.0
        A[:, 1, 0] = -kg
        A[:, 1, 2] = jq * wq2
        A[:, 1, 3] = jq * cq
        A[:, 1, 4] = 1.0
        A[:, 2, 3] = 1.0
        A[:, 3, :] = -A[:, 1, :]  # eta'' = -w_q^2 eta - c eta' - theta''
        A[:, 3, 2] -= wq2
        A[:, 3, 3] -= cq
        self._A = A
        self._a1 = np.ascontiguousarray(A[:, 1, :])
        self._inv_ie = 1.0 / ie
        self._kappa = c['pivot_coupling'] / ie  # theta' jump per unit jump of w_b
        # the discretisations depend on the plant only (A, I_e, the noises): set_plant clears them
        self._cache: dict[float, tuple[F, F, F]] = {}
        self._stacks: dict[tuple[float, ...], tuple[F, F]] = {}
        self._kernel_constants()

    def set_params(self, latency: F, process_noise: F, meas_noise: F, pot_bandwidth: F,
                   track_boom: B) -> None:
        super().set_params(latency, process_noise, meas_noise, pot_bandwidth, track_boom)
        if hasattr(self, 'c'):  # (the base class's __init__ sets them before the plant)
            self._kernel_constants()

    def _kernel_constants(self) -> None:
        """The compiled on_pot's inputs that depend on the parameters only: the constants of
        every case (pendulum_kernels.PARAMS, computed as _torque computes them), the
        exponents' factors of the trackers and the coil, the discretisations of its steps."""
        c = self.c
        derived = {'yield_slope': (c['yield_fraction_2A'] - c['yield_fraction_0A']) * 0.5,
                   'friction_excess': c['friction_breakaway'] - c['friction'],
                   'inv_stribeck_velocity': 1.0 / c['stribeck_velocity']}
        self._kc = np.ascontiguousarray(np.stack([derived[k] if k in derived else c[k]
                                                  for k in pendulum_kernels.PARAMS], axis=1))
        tmr = c['coil_time_constant']
        self._neg_w = -np.stack([self.pot_bw, c['pot_bandwidth']])
        self._neg_tmr = -np.where(tmr > 0.0, tmr, 1.0)
        self._ex = np.empty((3, self.n))
        self._need, self._carry = np.empty(self.n), np.empty((self.n, 2))
        self._pot_keys: tuple[float, ...] = ()
        self._pot_stack = (np.empty(0), *self._stack(()))

    # ------------------------------------------------------------------ discretisation
    def _disc(self, h: float) -> tuple[F, F, F]:
        """(Phi (n,5,5), Gamma (n,5) per unit torque, Qd (n,5,5)) over a step h (s), cached."""
        key = round(h, 7)
        got = self._cache.get(key)
        if got is not None:
            return got
        n = self.n
        # Gamma: exp of the augmented [[A, g], [0, 0]]; Qd: Van Loan on the noise of d
        M = np.zeros((n, _NX + 1, _NX + 1))
        M[:, :_NX, :_NX] = self._A * key
        M[:, 1, _NX] = self._inv_ie * key
        M[:, 3, _NX] = -self._inv_ie * key
        E = _expm(M)
        # contiguous, as a row selection of them is: the einsums take the same loops either way
        Phi, Gam = np.ascontiguousarray(E[:, :_NX, :_NX]), np.ascontiguousarray(E[:, :_NX, _NX])
        W = np.zeros((n, 2 * _NX, 2 * _NX))
        W[:, :_NX, :_NX] = -self._A * key
        W[:, 4, _NX + 4] = self.c['model_noise'] * key
        W[:, 3, _NX + 3] = self.c['flex_noise'] * key
        W[:, _NX:, _NX:] = np.transpose(self._A, (0, 2, 1)) * key
        V = _expm(W)
        Qd = np.einsum('nji,njk->nik', V[:, _NX:, _NX:], V[:, :_NX, _NX:])
        Qd = 0.5 * (Qd + np.transpose(Qd, (0, 2, 1)))
        if len(self._cache) >= _CACHE_MAX:
            self._cache.clear()
        self._cache[key] = (Phi, Gam, Qd)
        return Phi, Gam, Qd

    def _advance(self, x: F, P: F | None, h: F, tau_bar: F, dw: F, mask: B) -> tuple[F, F | None]:
        """Propagate the rows in `mask` over their own steps h (n,), torque tau_bar held, the
        pot rate jumping by dw at the end (the pivot coupling's impulse)."""
        mask = mask & (h > _EPS_T)
        if not mask.any():
            return x.copy(), None if P is None else P.copy()
        keys = _keys(h, mask)
        return self._apply(x, P, keys, mask, bool(mask.all() and (keys == keys[0]).all()), tau_bar, dw)

    def _apply(self, x: F, P: F | None, keys: F, mask: B, uniform: bool, tau_bar: F,
               dw: F) -> tuple[F, F | None]:
        """_advance's step on its rounded steps `keys` (n,), the rows in `mask` (at least one);
        `uniform`: every row steps, all by the same key."""
        if uniform:
            # every row one step (one case, or a batch in step): no row selection
            Phi, Gam, Qd = self._disc(float(keys[0]))
            xr = np.einsum('nij,nj->ni', Phi, x) + Gam * tau_bar[:, None]
            k = self._kappa * dw
            xr[:, 1] += k
            xr[:, 3] -= k
            if P is not None:
                P = np.einsum('nij,njk,nlk->nil', Phi, P, Phi) + Qd
            return xr, P
        x = x.copy()
        P = None if P is None else P.copy()
        km = keys[mask]
        for key in (km[:1] if (km == km[0]).all() else np.unique(km)):
            rows = mask & (keys == key)
            Phi, Gam, Qd = self._disc(float(key))
            xr = np.einsum('nij,nj->ni', Phi[rows], x[rows]) + Gam[rows] * tau_bar[rows, None]
            k = self._kappa[rows] * dw[rows]
            xr[:, 1] += k
            xr[:, 3] -= k
            x[rows] = xr
            if P is not None:
                P[rows] = np.einsum('nij,njk,nlk->nil', Phi[rows], P[rows], Phi[rows]) + Qd[rows]
        return x, P

    def _steps(self, x: F, keys: F, M: B, tau_bar: F, dw: F) -> F:
        """x (n, 5) propagated through the steps j of (n, J) arrays: the rows in M[:, j] over
        their rounded steps keys[:, j] (s), torque tau_bar[:, j], rate jump dw[:, j] (see
        _advance); compiled or on numpy, the same floats."""
        if self.backend == 'compiled':
            km = keys[M]
            if (km == km[0]).all():  # one step length (a pot sample's step)
                ks, kidx = [float(km[0])], np.where(M, 0, -1)
            else:
                found = np.unique(keys[M])
                ks, kidx = found.tolist(), np.where(M, np.searchsorted(found, keys), -1)
            phi, gam = self._stack(tuple(ks))
            out: F = estimator_kernels.propagate(x, phi, gam, kidx, tau_bar, dw, self._kappa)
            return out
        uniform = M.all(axis=0) & (keys == keys[:1]).all(axis=0)
        for j in np.flatnonzero(M.any(axis=0)).tolist():
            x, _ = self._apply(x, None, keys[:, j], M[:, j], bool(uniform[j]), tau_bar[:, j], dw[:, j])
        return x

    def _stack(self, ks: tuple[float, ...]) -> tuple[F, F]:
        """(Phi (K, n, 5, 5), Gamma (K, n, 5)) of the steps ks, cached."""
        got = self._stacks.get(ks)
        if got is None:
            discs = [self._disc(k) for k in ks]
            got = (np.stack([d[0] for d in discs]) if ks else np.empty((0, self.n, _NX, _NX)),
                   np.stack([d[1] for d in discs]) if ks else np.empty((0, self.n, _NX)))
            if len(self._stacks) >= _CACHE_MAX:
                self._stacks.clear()
            self._stacks[ks] = got
        return got

    # ------------------------------------------------------------------ suspension torque
    def on_command(self, current: F) -> None:
        """The damper current commanded at a tick (A per damper): in force until the next."""
        self.i_cmd = finite(np.asarray(current, dtype=np.float64))

    def _torque(self, dt: F, dphi: F, restart: B) -> F:
        """Advance the coil current over dt and the damper's and the friction's hysteretic
        states over the relative roll's increment dphi, and return the suspension torque on the
        boom (N*m) at the new pot sample, with the plant's suspension physics
        (boom_roll_common.suspension). Both hysteretic laws are Dahl-type, rate-independent
        but for the Stribeck curve: driven by the displacement, they need no differentiated
        pot (whose lag and noise the rate has), only its increments, each step exact for a
        monotone increment."""
        c = self.c
        v = finite(self.f_rate)
        phi = finite(self.f_angle)
        h = np.where(restart | ~np.isfinite(dt), 0.0, np.maximum(dt, 0.0))
        dphi = np.where(restart, 0.0, finite(dphi))
        tmr = c['coil_time_constant']
        with np.errstate(divide='ignore', invalid='ignore'):
            a = np.where(tmr > 0.0, np.exp(-h / np.where(tmr > 0.0, tmr, 1.0)), 0.0)
        self.i_mr = np.where(restart, self.i_cmd, S.coil_step(self.i_mr, self.i_cmd, a))
        rd = c['damper_lever_arm']
        self.w_mr = np.where(restart, 0.0, S.bouc_wen_step(self.w_mr, rd * dphi, c['preyield_displacement']))
        f0 = c['yield_fraction_0A']
        f_y, c0 = S.yield_split(table_rate_array(self.i_mr), np.clip(self.i_mr, 0.0, 2.0), f0,
                                (c['yield_fraction_2A'] - f0) * 0.5, V_REF)
        f_mr = S.mr_force(f_y, self.w_mr, c0, rd * v)
        tc, s0 = c['friction'], c['bristle_stiffness']
        g = np.maximum(S.lugre_g(v, tc, c['friction_breakaway'] - tc, 1.0 / c['stribeck_velocity']), 1e-9)
        z_old = self.z_f
        self.z_f = np.where(restart, 0.0, S.lugre_step(z_old, dphi, g, s0))
        with np.errstate(divide='ignore', invalid='ignore'):
            dz = np.where(h > 0.0, (self.z_f - z_old) / np.where(h > 0.0, h, 1.0), 0.0)
        t_f = S.friction_torque(self.z_f, dz, s0, c['bristle_damping'])
        pen = S.stop_penetration(phi, c['stop_angle'])
        tau: F = S.suspension_torque(phi, v, f_mr, t_f, pen, c['centering_stiffness'], c['suspension_damping'],
                                     rd, c['stop_stiffness'], c['stop_damping'])
        return tau

    def on_pot(self, stamp: float, roll: F, rate: F, good: B, stale: F) -> None:
        if self.backend == 'compiled':
            self._on_pot_compiled(stamp, roll, rate, good, stale)
            return
        dt = stamp - self.b_stamp
        w_prev, tau_prev, phi_prev = self.f_rate, self._tau, self.f_angle
        super().on_pot(stamp, roll, rate, good, stale)
        # it restarts where the kinematic tracker does: both start unset and see the same samples
        self.f_angle, self.f_rate, restart = alpha_beta(self.f_angle, self.f_rate, dt, roll, rate,
                                                        good, stale, self.c['pot_bandwidth'])
        upd = good & ~restart
        tau = self._torque(np.where(good, dt, 0.0), self.f_angle - phi_prev, restart)
        self._tau = np.where(good, tau, self._tau)
        tau_now, w_now = finite(self._tau), finite(self.f_rate)
        self.hist.set_held(_H_TORQUE, tau_now, good, tau_now)
        self.hist.set_held(_H_RATE, w_now, good, w_now)
        # the state "now" follows the pot (a restarted pot leaves the boom where it was)
        live = upd & np.isfinite(self.xn[:, 0]) & (stamp > self.tn)
        h = np.where(live, stamp - self.tn, 0.0)
        steps = live & (h > _EPS_T)
        if steps.any():
            self.xn = self._steps(self.xn, _keys(h, steps)[:, None], steps[:, None],
                                  (0.5 * (tau_prev + tau))[:, None], finite(self.f_rate - w_prev)[:, None])
        self.tn = np.where(live, stamp, self.tn)

    def _on_pot_compiled(self, stamp: float, roll: F, rate: F, good: B, stale: F) -> None:
        """on_pot in one kernel call (pendulum_kernels.on_pot); the exponentials of the
        trackers' and the coil's step on numpy, as the numpy path computes them (the values
        the kernel uses are those of its updating cases, whose step is in (0, stale])."""
        dt = stamp - self.b_stamp
        dtc = np.minimum(np.maximum(dt, 0.0), stale)
        ex = self._ex
        np.multiply(self._neg_w, dtc, out=ex[:2])
        np.divide(dtc, self._neg_tmr, out=ex[2])
        np.exp(ex, out=ex)
        hist = self.hist
        hist.push(stamp)
        prev = (hist.pos - 2) % hist.size if hist.count > 1 else -1
        keys, phi, gam = self._pot_stack
        left = pendulum_kernels.on_pot(
            stamp, roll, rate, good, stale, dt, ex, self.b_angle, self.b_rate, self.b_stamp,
            self.f_angle, self.f_rate, self.i_cmd, self.i_mr, self.w_mr, self.z_f, self._tau,
            self._kc, hist.v, (hist.pos - 1) % hist.size, prev, self.xn, self.tn, keys, phi, gam,
            self._kappa, self._need, self._carry)
        if left:
            self._pot_steps()

    def _pot_steps(self) -> None:
        """The state now's steps the kernel left (their length not among the pot stack's):
        taken here, and their lengths added to the stack (the newest few kept)."""
        need = self._need
        rows = need > 0.0
        found = np.unique(need[rows])
        phi, gam = self._stack(tuple(found.tolist()))
        kidx = np.where(rows, np.searchsorted(found, need), -1)[:, None]
        self.xn = estimator_kernels.propagate(self.xn, phi, gam, kidx, self._carry[:, :1],
                                              self._carry[:, 1:], self._kappa)
        ks = tuple(dict.fromkeys(found.tolist() + list(self._pot_keys)))[:_POT_KEYS]
        self._pot_keys = ks
        self._pot_stack = (np.array(ks), *self._stack(ks))

    def _run(self, x: F, P: F | None, t0: F, t1: F, mask: B) -> tuple[F, F | None]:
        """Propagate the rows in `mask` from t0 to t1 (n,) through the torque history (its
        samples as steps; beyond the newest sample the last torque is held). The covariance
        does not depend on the input: one step over the whole interval gives it exactly."""
        if not self.hist.count or not mask.any():
            return x, P
        h = self.hist
        if self.backend == 'compiled':
            keys, tau_bar, dw, M = pendulum_kernels.run_inputs(h.t, h.pos, h.count, h.v, t0, t1, mask)
        else:
            keys, tau_bar, dw, M = self._run_inputs(t0, t1, mask)
        if M.any():
            x = self._steps(x, keys, M, tau_bar, dw)
        if P is not None:
            _, P = self._advance(x, P, np.where(mask, t1 - t0, 0.0), np.zeros(self.n), np.zeros(self.n), mask)
        return x, P

    def _run_inputs(self, t0: F, t1: F, mask: B) -> tuple[F, F, F, B]:
        """_run's steps, each (n, J): their rounded lengths, torques held, rate jumps, and
        which rows step."""
        ts = self.hist.stamps()
        lo, hi = float(np.min(t0[mask])), float(np.max(t1[mask]))
        inner = ts[(ts > lo + _EPS_T) & (ts < hi - _EPS_T)]
        # every step's end for every case, and the history there, in one interpolation
        ends = np.concatenate([np.minimum(inner[None, :], t1[:, None]), t1[:, None]], axis=1)
        ends = np.maximum(ends, t0[:, None])
        pts = np.concatenate([t0[:, None], ends], axis=1)
        u, w = self.hist.at_signals(pts, (_H_TORQUE, _H_RATE))
        H = pts[:, 1:] - pts[:, :-1]
        M = mask[:, None] & (H > _EPS_T)
        return _keys(H, M), 0.5 * (u[:, :-1] + u[:, 1:]), w[:, 1:] - w[:, :-1], M

    # ------------------------------------------------------------------ GPS
    def on_gps(self, stamp: float, roll: F, good: B, stale: F) -> None:
        g_prev = self.g_stamp.copy()
        tm = stamp - self.latency
        phi_b = self.pot_at(tm)
        self._track_gps(stamp, tm, roll, phi_b, good, stale)  # the kinematic filter runs beside
        if not self.pendulum.any():
            return
        z = roll + phi_b
        good = good & np.isfinite(z) & self.pendulum
        oldest = self.hist.stamps()[0] if self.hist.count else np.inf
        # (a previous instant older than the kept torque history cannot be run forward)
        restart = good & (~np.isfinite(self.xm[:, 0]) | (tm - self.tm <= 0.0)
                          | (stamp - g_prev > stale) | (self.tm < oldest))
        upd = good & ~restart
        x, P_ = self._run(finite(self.xm), self.Pm, self.tm, tm, upd)
        assert P_ is not None
        if self.backend == 'compiled':
            self.xm, self.Pm = pendulum_kernels.gps_update(x, P_, z, self.r, restart, upd, self.xm, self.Pm, _P0)
        else:
            xu, Pu = kalman_update(x, P_, z, self.r)
            x0 = np.zeros((self.n, _NX))
            x0[:, 0] = z
            P0 = np.zeros((self.n, _NX, _NX))
            P0[:, 0, 0] = self.r
            P0[:, np.arange(1, _NX), np.arange(1, _NX)] = _P0[1:]
            self.xm = np.where(restart[:, None], x0, np.where(upd[:, None], xu, self.xm))
            self.Pm = np.where(restart[:, None, None], P0, np.where(upd[:, None, None], Pu, self.Pm))
        self.tm = np.where(good, tm, self.tm)
        # the state "now": re-run from the measurement instant to the newest pot sample
        t_last = self.hist.stamps()[-1] if self.hist.count else -np.inf
        t1 = np.maximum(np.full(self.n, t_last), tm)
        xn, _ = self._run(finite(self.xm), None, tm, t1, good)
        self.xn = np.where(good[:, None], xn, self.xn)
        self.tn = np.where(good, t1, self.tn)

    # ------------------------------------------------------------------ estimates at a tick
    def estimate(self, now: float) -> tuple[F, F, F, F]:
        if self.backend == 'compiled':
            out: tuple[F, F, F, F] = pendulum_kernels.estimate(
                now, self.x, self.t_meas, self.b_angle, self.b_rate, self.b_stamp, self.track_boom,
                self.pendulum, self.xn, self.tn, self._a1, self._tau, self._inv_ie, self.f_angle, self.f_rate)
            return out
        kin = super().estimate(now)
        if not self.pendulum.any():
            return kin
        tau = np.where(np.isfinite(self.tn), np.maximum(now - self.tn, 0.0), np.nan)
        x = self.xn
        acc = np.einsum('nj,nj->n', self._A[:, 1, :], x) + finite(self._tau) * self._inv_ie
        a = x[:, 0] + x[:, 1] * tau + 0.5 * acc * tau * tau
        w = x[:, 1] + acc * tau
        tb = np.maximum(now - self.b_stamp, 0.0)
        pb = self.f_angle + self.f_rate * np.where(np.isfinite(tb), tb, 0.0)
        wb = self.f_rate
        pend = (a - pb, w - wb, a, w)
        m = self.pendulum
        return tuple(np.where(m, p, k) for p, k in zip(pend, kin))  # type: ignore[return-value]


def estimator_for(existing: RollEstimator | None, wanted: bool, plist: Sequence[ControllerParams],
                  est_args: tuple[F, F, F, F, B]) -> RollEstimator | None:
    """The estimator the core should run for these parameters: the existing one updated where
    its kind still fits, a new one otherwise (a case switched to the model restarts); None
    while no case runs style 'estimated' and none ran it before."""
    pend = np.array([p.estimator_model == 'pendulum' for p in plist])
    if isinstance(existing, PendulumEstimator):
        existing.set_params(*est_args)
        existing.set_plant(plant_arrays(plist), pend)
        return existing
    if pend.any() and (wanted or existing is not None):
        return PendulumEstimator(len(plist), *est_args, plant=plant_arrays(plist), pendulum=pend)
    if existing is not None:
        existing.set_params(*est_args)
        return existing
    return RollEstimator(len(plist), *est_args) if wanted else None
