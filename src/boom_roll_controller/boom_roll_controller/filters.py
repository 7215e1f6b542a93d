"""Causal angle/rate filters at the sensor rate, vectorised over cases.

'ma5' is the study's chain made causal: angle -> 5-sample moving average; rate = difference of
consecutive filtered angles / dt; rate -> 5-sample moving average. A causal N-sample moving
average delays a slowly varying signal by (N-1)/2 samples, the difference by 1/2 sample:

| filter | angle lag | rate lag (differentiated) | rate lag (measured rate) |
| ma5    | 2 samples | 4.5 samples (0.45 s at 10 Hz, 45 ms at 100 Hz) | 2 samples |
| lowlag | 1 sample  | 2.5 samples (25 ms at 100 Hz) | 1 sample |

When a sample carries a measured rate (an IMU), the rate buffer takes it instead of the
difference, so only the rate average's lag remains.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from . import compiled, filter_kernels

F = npt.NDArray[np.float64]
B = npt.NDArray[np.bool_]


def finite(x: F) -> F:
    """np.nan_to_num(x) (NaN 0, +-inf the largest finite floats), a new array; the all-finite
    usual case without nan_to_num's own cost (~20 us a call, ~20 calls a tick)."""
    if np.isfinite(x).all():
        return x.copy()
    out: F = np.nan_to_num(x)
    return out


@dataclass(frozen=True)
class FilterSpec:
    name: str
    angle_taps: int
    rate_taps: int

    def angle_lag_samples(self) -> float:
        return (self.angle_taps - 1) / 2.0

    def rate_lag_samples(self, measured: bool) -> float:
        base = (self.rate_taps - 1) / 2.0
        return base if measured else base + self.angle_lag_samples() + 0.5


FILTER_SPECS = {'ma5': FilterSpec('ma5', 5, 5), 'lowlag': FilterSpec('lowlag', 3, 3)}


class AngleRateFilter:
    """Filtered angle and rate of one signal for n cases; cases may use different filters.

    `update` takes only the cases in `mask` (valid samples); the others keep their state.
    A case whose gap since its last accepted sample exceeds `reset_gap` restarts, so a rate is
    never differentiated across an outage.
    """

    def __init__(self, taps_angle: npt.ArrayLike, taps_rate: npt.ArrayLike,
                 backend: str | None = None) -> None:
        # 'compiled' or 'numpy' (compiled.py): the same floats either way
        self.backend = compiled.resolve_backend(backend)
        self.na = np.asarray(taps_angle, dtype=np.int64)
        self.nr = np.asarray(taps_rate, dtype=np.int64)
        n = self.na.shape[0]
        self.n = n
        self._wa = self._weights(self.na)
        self._wr = self._weights(self.nr)
        self.angle_buf = np.zeros((n, int(self.na.max())))
        self.rate_buf = np.zeros((n, int(self.nr.max())))
        self._spare = (np.zeros_like(self.angle_buf), np.zeros_like(self.rate_buf))
        self.angle = np.full(n, np.nan)  # filtered angle, NaN until the first sample
        self.rate = np.full(n, np.nan)  # filtered rate
        self.last_stamp = np.full(n, -np.inf)
        self.started = np.zeros(n, dtype=bool)

    @staticmethod
    def _weights(taps: npt.NDArray[np.int64]) -> F:
        # Newest sample in column 0; a case with fewer taps than the buffer width weighs only
        # its newest `taps` columns, so one buffer serves cases with different filters.
        width = int(taps.max())
        w = (np.arange(width)[None, :] < taps[:, None]).astype(np.float64)
        return w / taps[:, None]

    def update(self, stamp: float, angle: F, rate_measured: F, mask: B, reset_gap: F) -> None:
        """Push one sample (arrays (n,)) for the cases in `mask`; a stamp not after the case's
        last one (a clock reset) restarts the case like a gap does."""
        if self.backend == 'compiled':  # (no mask.any() first: the kernel's loop skips the cases)
            self.angle, self.rate, self.last_stamp = filter_kernels.update(
                stamp, angle, rate_measured, mask, reset_gap, self.started, self.last_stamp,
                self.angle_buf, self.rate_buf, self._wa, self._wr, self.angle, self.rate)
            return
        if not mask.any():
            return
        dt = stamp - self.last_stamp
        cont = mask & self.started & (dt > 0.0) & (dt <= reset_gap)
        has_rate = np.isfinite(rate_measured)
        if cont.all():
            # The usual case: every case takes the sample; shift into the spare buffers (no
            # temporaries), then swap.
            ab, rb = self._spare
            ab[:, 1:] = self.angle_buf[:, :-1]
            ab[:, 0] = angle
            new_angle = np.einsum('ij,ij->i', ab, self._wa)
            r = np.where(has_rate, rate_measured, (new_angle - self.angle) / dt)
            rb[:, 1:] = self.rate_buf[:, :-1]
            rb[:, 0] = r
            self._spare = (self.angle_buf, self.rate_buf)
            self.angle_buf, self.rate_buf = ab, rb
            self.angle = new_angle
            self.rate = np.einsum('ij,ij->i', rb, self._wr)
            self.last_stamp.fill(stamp)  # its own array (np.where below makes a new one)
            return
        restart = mask & ~cont
        if restart.any():
            r0 = np.where(has_rate, rate_measured, 0.0)
            self.angle_buf[restart] = angle[restart, None]
            self.rate_buf[restart] = r0[restart, None]
            self.angle[restart] = angle[restart]
            self.rate[restart] = r0[restart]
            self.started |= restart
        if cont.any():
            ab = self.angle_buf
            shifted = np.empty_like(ab)
            shifted[:, 0] = angle
            shifted[:, 1:] = ab[:, :-1]
            ab = np.where(cont[:, None], shifted, ab)
            new_angle = np.einsum('ij,ij->i', ab, self._wa)
            dt = np.where(cont, stamp - self.last_stamp, 1.0)
            diff = (new_angle - self.angle) / dt
            r = np.where(has_rate, rate_measured, diff)
            rb = self.rate_buf
            shifted_r = np.empty_like(rb)
            shifted_r[:, 0] = r
            shifted_r[:, 1:] = rb[:, :-1]
            rb = np.where(cont[:, None], shifted_r, rb)
            self.angle_buf = ab
            self.rate_buf = rb
            self.angle = np.where(cont, new_angle, self.angle)
            self.rate = np.where(cont, np.einsum('ij,ij->i', rb, self._wr), self.rate)
        self.last_stamp = np.where(mask, stamp, self.last_stamp)

    def reset(self, mask: B) -> None:
        """Forget the cases in `mask` (next sample restarts them)."""
        self.started &= ~mask
        self.last_stamp = np.where(mask, -np.inf, self.last_stamp)


class WindowState(NamedTuple):
    """The state of a RollingStd after a tick. The sums are per case (n,); `buf`/`ok` are the
    ring of per-tick values (n, width), storage shared by successive states: `advance` only
    reads it, `RollingStd.store` writes the newest column (`col`, `col_ok`) at column pos - 1."""

    buf: F
    ok: B
    pos: int  # the column the next tick goes to
    s1: F
    s2: F
    cnt: F
    col: F
    col_ok: B


class RollingStd:
    """Rolling sample StDev (N-1) over the last `window` ticks, per case, of a per-tick value.

    Ticks where the value is invalid are left out of the statistics. Running sums keep a tick
    O(n); they are recomputed from the buffer once per wrap to stop round-off drift. The
    state is a `WindowState` value: `advance` computes the next one without writing anything,
    `store` commits it (writes its column), so a tick can be evaluated and dropped.
    """

    def __init__(self, window_ticks: npt.ArrayLike, backend: str | None = None) -> None:
        # 'compiled' or 'numpy' (compiled.py): the same floats either way
        self.backend = compiled.resolve_backend(backend)
        self.L = np.maximum(np.asarray(window_ticks, dtype=np.int64), 2)
        self.n = self.L.shape[0]
        self.width = int(self.L.max())
        self._rows = np.arange(self.n)
        self._in_win = np.arange(self.width)[None, :] < self.L[:, None]

    def initial(self) -> WindowState:
        """An empty window."""
        z = np.zeros(self.n)
        return WindowState(np.zeros((self.n, self.width)), np.zeros((self.n, self.width), dtype=bool),
                           0, z, z, z, z, np.zeros(self.n, dtype=bool))

    def advance(self, st: WindowState, value: F, ok: B) -> tuple[F, WindowState]:
        """Add one tick to a stored state `st`; returns (StDev (rad/s), 0 until two valid
        ticks are in the window; the state after the tick, not yet stored)."""
        pos = st.pos
        nxt = (pos + 1) % self.width
        if self.backend == 'compiled' and nxt != 0:
            sd, s1, s2, cnt, v = filter_kernels.window_advance(pos, self.L, st.buf, st.ok, st.s1, st.s2,
                                                               st.cnt, value, ok)
            return sd, WindowState(st.buf, st.ok, nxt, s1, s2, cnt, v, ok)
        v = np.where(ok, value, 0.0)
        old_idx = (pos - self.L) % self.width
        # Column `pos - L` leaves the window of a case with window L (zeros before filled);
        # L >= 2, so it is never the column of `st` itself, which may not be stored yet.
        old_v = st.buf[self._rows, old_idx]
        old_ok = st.ok[self._rows, old_idx]
        # New arrays (the state's own are never changed), each built in its one temporary.
        s1 = v - np.where(old_ok, old_v, 0.0)
        s1 += st.s1
        s2 = v * v
        s2 -= np.where(old_ok, old_v * old_v, 0.0)
        s2 += st.s2
        cnt = ok.astype(np.float64)
        cnt -= old_ok
        cnt += st.cnt
        if nxt == 0:
            s1, s2, cnt = self._recompute(st, pos, v, ok)
        return self._value(s1, s2, cnt), WindowState(st.buf, st.ok, nxt, s1, s2, cnt, v, ok)

    @staticmethod
    def store(st: WindowState) -> None:
        """Commit `st`: write its tick's column into the ring."""
        col = (st.pos - 1) % st.buf.shape[1]
        st.buf[:, col] = st.col
        st.ok[:, col] = st.col_ok

    def _recompute(self, st: WindowState, pos: int, v: F, ok: B) -> tuple[F, F, F]:
        idx = (pos - np.arange(self.width)) % self.width  # newest (the new tick) first
        vals = st.buf[:, idx]
        oks = st.ok[:, idx]
        vals[:, 0] = v
        oks[:, 0] = ok
        oks = oks & self._in_win  # a new (C-order) array: the sums' rounding depends on the layout
        return (np.where(oks, vals, 0.0).sum(axis=1), np.where(oks, vals * vals, 0.0).sum(axis=1),
                oks.sum(axis=1).astype(np.float64))

    @staticmethod
    def _value(s1: F, s2: F, c: F) -> F:
        with np.errstate(invalid='ignore', divide='ignore'):
            var = (s2 - s1 * s1 / c) / (c - 1.0)
        return np.where(c >= 2, np.sqrt(np.maximum(var, 0.0)), 0.0)


class History:
    """The last `size` values of `signals` per-case signals with their (shared) stamps, and
    linear interpolation at per-case times (clamped to the oldest/newest kept). Samples arrive
    for all cases at once, so one stamp row serves every case; a stamp that does not increase
    empties it (time went back: the old values are not comparable any more)."""

    def __init__(self, n: int, size: int, signals: int = 2) -> None:
        self.size = size
        self.t = np.zeros(size)
        self.v = np.zeros((signals, n, size))
        self.pos = 0
        self.count = 0
        self._rows = np.arange(n)

    def push(self, stamp: float, *values: F) -> None:
        """A new newest sample: one (n,) array per signal, the first len(values) of them (the
        others: set_newest)."""
        if self.count and stamp <= self.t[(self.pos - 1) % self.size]:
            self.count = 0
        self.t[self.pos] = stamp
        for which, value in enumerate(values):
            self.v[which, :, self.pos] = value
        self.pos = (self.pos + 1) % self.size
        self.count = min(self.count + 1, self.size)

    def set_held(self, which: int, value: F, good: B, default: F | float) -> None:
        """Set signal `which` of the newest sample (after its push) to `value` (n,) where
        `good`, elsewhere to the sample before's (to `default` when there is none: the first
        sample, or the first after time went back)."""
        prev = self.newest(which, back=1) if self.count > 1 else default
        self.v[which, :, (self.pos - 1) % self.size] = np.where(good, value, prev)

    def newest(self, which: int, back: int = 0) -> F:
        """Signal `which` (n,) of the newest sample, or of the one `back` samples before it
        (at least back + 1 kept)."""
        out: F = self.v[which, :, (self.pos - 1 - back) % self.size]
        return out

    def stamps(self) -> F:
        """The kept stamps, oldest first."""
        out: F = self.t[self._order()]
        return out

    def _order(self) -> npt.NDArray[np.int64]:
        return (self.pos - self.count + np.arange(self.count)) % self.size

    def at(self, t: F, which: int) -> F:
        """Signal `which` at times t (n,) or (n, m), linear between the kept samples (at least
        one kept)."""
        return self.at_signals(t, (which,))[0]

    def at_signals(self, t: F, which: Sequence[int]) -> list[F]:
        """`at` of each signal in `which`, the times looked up once."""
        order = self._order()
        ts = self.t[order]
        k = np.searchsorted(ts, t, side='right')
        # np.minimum/np.maximum, not np.clip: the same values, without clip's own cost
        lo = np.minimum(np.maximum(k - 1, 0), self.count - 1)
        hi = np.minimum(np.maximum(k, 0), self.count - 1)
        t_lo, t_hi = ts[lo], ts[hi]
        with np.errstate(invalid='ignore', divide='ignore'):
            w = np.where(hi > lo, (t - t_lo) / (t_hi - t_lo), 0.0)
        w = np.minimum(np.maximum(finite(w), 0.0), 1.0)
        rows = self._rows if t.ndim == 1 else self._rows[:, None]
        i_lo, i_hi, w_lo = order[lo], order[hi], 1.0 - w
        return [self.v[s][rows, i_lo] * w_lo + self.v[s][rows, i_hi] * w for s in which]
