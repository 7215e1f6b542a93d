"""Lag-compensating roll estimator: the boom's angle and rate to ground, and the
chassis roll and rate, at the control tick, from the slow, late GPS and the fast boom pot.

Vectorised over cases (arrays (n,)), causal, no ROS. Idea (docs/controller2.md):

* The boom pot (100 Hz, no latency) gives the relative roll phi_b; an alpha-beta tracker
  (steady-state Kalman filter of a constant-velocity model) gives phi_b and its rate w_b with a
  lag of about one pot sample.
* The GPS value stamped s was measured at s - L (L = `estimator_latency`, the machine's
  `gps_latency`). With the pot history at that instant it measures a *tracked* angle at s - L:
  either the boom's angle to ground theta = phi_c + phi_b (`estimator_track: boom`, the
  default: the isolated boom moves slowly and smoothly) or the chassis roll itself
  (`estimator_track: chassis`).
* A Kalman filter of a constant-acceleration model (random jerk, spectral density q =
  `estimator_process_noise`, measurement noise r) runs on that angle at the measurement
  instants, so it never sees a late value as a fresh one. At a tick it is extrapolated over the
  age now - (s - L): the latency and the sample's age are compensated, not filtered.
* The untracked angle follows from the pot at the tick: phi_c = theta - phi_b,
  w_c = w_bg - w_b (or theta = phi_c + phi_b, w_bg = w_c + w_b).

A gap longer than stale_timeout, a stamp that does not increase, or an invalid sample
restarts the affected part (the tracker takes the next value, rates and acceleration 0).
"""
from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .filters import History, finite

F = npt.NDArray[np.float64]
B = npt.NDArray[np.bool_]

TRACKS = ('boom', 'chassis')
_HIST = 64  # pot samples kept (0.64 s at 100 Hz: covers the GPS latency plus a period)


def alpha_beta(angle: F, rate: F, dt: F, roll: F, meas_rate: F, good: B, stale: F,
               w: F) -> tuple[F, F, B]:
    """One sample of the pot's alpha-beta tracker at bandwidth w (rad/s): the new (angle, rate)
    from the last ones dt ago, and where it restarted (the value taken, rate 0 or the measured
    one): on the first sample, a gap longer than `stale` or a stamp that does not increase."""
    restart = good & (~np.isfinite(angle) | (dt <= 0.0) | (dt > stale))
    upd = good & ~restart
    # alpha-beta gains of a critically damped second-order tracker at bandwidth w
    # (continuous poles at -w, discretised for this dt): a = 1 - e^{-2wdt}, b = ...
    dts = np.where(upd, dt, 0.01)
    z = np.exp(-w * dts)
    alpha = 1.0 - z * z
    beta = (1.0 - z) ** 2 / dts
    pred = angle + rate * dts
    res = roll - pred
    measured = np.isfinite(meas_rate)
    new_rate = np.where(measured, meas_rate, rate + beta * res)
    return (np.where(restart, roll, np.where(upd, pred + alpha * res, angle)),
            np.where(restart, np.where(measured, meas_rate, 0.0), np.where(upd, new_rate, rate)),
            restart)


def kalman_update(x: F, P: F, z: F, r: F) -> tuple[F, F]:
    """The measurement update of a Kalman filter that measures its first state, per case:
    state x (n, k), covariance P (n, k, k), measurement z (n,) of variance r (n,). Returns the
    updated (x, P), P symmetrised against round-off."""
    S = P[:, 0, 0] + r
    K = P[:, :, 0] / S[:, None]
    res = z - x[:, 0]
    x = x + K * res[:, None]
    P = P - K[:, :, None] * P[:, 0, None, :]
    return x, 0.5 * (P + P.transpose(0, 2, 1))


class RollEstimator:
    """See the module docstring. Parameters are (n,) arrays; `track_boom` (n,) bools."""

    # signals in the pot history: the relative roll (a subclass keeps more beside it)
    HISTORY_SIGNALS = 1

    def __init__(self, n: int, latency: F, process_noise: F, meas_noise: F, pot_bandwidth: F,
                 track_boom: B) -> None:
        self.n = n
        self._rows = np.arange(n)
        self.set_params(latency, process_noise, meas_noise, pot_bandwidth, track_boom)
        # pot tracker (relative roll): angle, rate, stamp of the last sample
        self.b_angle = np.full(n, np.nan)
        self.b_rate = np.full(n, np.nan)
        self.b_stamp = np.full(n, -np.inf)
        self._b_measured = np.zeros(n, dtype=bool)
        # pot history: signal 0 the relative roll (its last valid value where a case's
        # sample is not)
        self.hist = History(n, _HIST, self.HISTORY_SIGNALS)
        # tracked-angle Kalman filter at the measurement instants: state (n, 3), cov (n, 3, 3)
        self.x = np.full((n, 3), np.nan)
        self.P = np.zeros((n, 3, 3))
        self.t_meas = np.full(n, -np.inf)  # s, instant the state stands for
        self.g_stamp = np.full(n, -np.inf)  # s, stamp of the last GPS sample used

    def set_params(self, latency: F, process_noise: F, meas_noise: F, pot_bandwidth: F,
                   track_boom: B) -> None:
        self.latency = np.asarray(latency, dtype=np.float64)
        self.q = np.asarray(process_noise, dtype=np.float64)
        self.r = np.asarray(meas_noise, dtype=np.float64) ** 2
        self.pot_bw = np.asarray(pot_bandwidth, dtype=np.float64)
        self.track_boom = np.asarray(track_boom, dtype=bool)

    # ------------------------------------------------------------------ pot (relative roll)
    def on_pot(self, stamp: float, roll: F, rate: F, good: B, stale: F) -> None:
        """A boom pot sample (relative roll rad, its rate rad/s or NaN = not measured)."""
        self.b_angle, self.b_rate, _ = alpha_beta(self.b_angle, self.b_rate, stamp - self.b_stamp,
                                                  roll, rate, good, stale, self.pot_bw)
        self.b_stamp = np.where(good, stamp, self.b_stamp)
        self.hist.push(stamp)
        self.hist.set_held(0, roll, good, np.nan)

    def pot_at(self, t: F) -> F:
        """Relative roll at times t (n,) from the pot history, linear between samples (NaN when
        no sample is kept; clamped to the oldest/newest kept)."""
        if not self.hist.count:
            return np.full(self.n, np.nan)
        return self.hist.at(t, 0)

    def on_command(self, current: F) -> None:
        """The damper current of a tick (A): the kinematic model has no use for it."""

    # ------------------------------------------------------------------ GPS (chassis roll)
    def on_gps(self, stamp: float, roll: F, good: B, stale: F) -> None:
        """A chassis roll sample stamped `stamp`, measured at stamp - latency."""
        tm = stamp - self.latency
        self._track_gps(stamp, tm, roll, self.pot_at(tm), good, stale)

    def _track_gps(self, stamp: float, tm: F, roll: F, phi_b: F, good: B, stale: F) -> None:
        """on_gps's filter update, the pot's relative roll phi_b at the measurement instants tm
        given."""
        z = np.where(self.track_boom, roll + phi_b, roll)
        good = good & np.isfinite(z)
        dt = tm - self.t_meas
        restart = good & (~np.isfinite(self.x[:, 0]) | (dt <= 0.0) | (stamp - self.g_stamp > stale))
        upd = good & ~restart
        if upd.any():
            T = np.where(upd, dt, 0.1)
            # constant-acceleration model, white jerk of density q
            Phi = np.zeros((self.n, 3, 3))
            Phi[:, 0, 0] = Phi[:, 1, 1] = Phi[:, 2, 2] = 1.0
            Phi[:, 0, 1] = Phi[:, 1, 2] = T
            Phi[:, 0, 2] = T * T / 2.0
            q = self.q
            Q = np.empty((self.n, 3, 3))
            Q[:, 0, 0] = T ** 5 / 20.0
            Q[:, 0, 1] = Q[:, 1, 0] = T ** 4 / 8.0
            Q[:, 0, 2] = Q[:, 2, 0] = T ** 3 / 6.0
            Q[:, 1, 1] = T ** 3 / 3.0
            Q[:, 1, 2] = Q[:, 2, 1] = T ** 2 / 2.0
            Q[:, 2, 2] = T
            Q *= q[:, None, None]
            x = np.einsum('nij,nj->ni', Phi, finite(self.x))
            P = np.einsum('nij,njk,nlk->nil', Phi, self.P, Phi) + Q
            x, P = kalman_update(x, P, z, self.r)
            self.x = np.where(upd[:, None], x, self.x)
            self.P = np.where(upd[:, None, None], P, self.P)
        if restart.any():
            x0 = np.stack([z, np.zeros(self.n), np.zeros(self.n)], axis=1)
            # start uncertain in rate and acceleration so the first updates pull them in
            P0 = np.zeros((self.n, 3, 3))
            P0[:, 0, 0] = self.r
            P0[:, 1, 1] = 0.05 ** 2
            P0[:, 2, 2] = 0.2 ** 2
            self.x = np.where(restart[:, None], x0, self.x)
            self.P = np.where(restart[:, None, None], P0, self.P)
        self.t_meas = np.where(good, tm, self.t_meas)
        self.g_stamp = np.where(good, stamp, self.g_stamp)

    # ------------------------------------------------------------------ estimates at a tick
    def estimate(self, now: float) -> tuple[F, F, F, F]:
        """(chassis roll, chassis rate, boom angle to ground, boom rate to ground) at `now`,
        rad and rad/s; NaN where a part has no data yet."""
        tau = now - self.t_meas
        tau = np.where(np.isfinite(tau), np.maximum(tau, 0.0), np.nan)
        a = self.x[:, 0] + self.x[:, 1] * tau + 0.5 * self.x[:, 2] * tau * tau
        w = self.x[:, 1] + self.x[:, 2] * tau
        # pot extrapolated to now over its own age (a 10 ms sample at most, usually 0)
        tb = np.maximum(now - self.b_stamp, 0.0)
        pb = self.b_angle + self.b_rate * np.where(np.isfinite(tb), tb, 0.0)
        wb = self.b_rate
        tb_ = self.track_boom
        chassis = np.where(tb_, a - pb, a)
        chassis_rate = np.where(tb_, w - wb, w)
        ground = np.where(tb_, a, a + pb)
        ground_rate = np.where(tb_, w, w + wb)
        return chassis, chassis_rate, ground, ground_rate

