"""AngleRateFilter.update compiled by numba (compiled.py chooses the path): one loop over the
cases instead of ~15 numpy calls on (n,) arrays per sample. It does the numpy path's float
operations in its order, the moving averages summed the way numpy's einsum sums a row of up
to 5 (two interleaved partial sums from 0), so the two agree to the last bit
(tests/controller/test_filter_kernels.py).
"""
from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from .compiled import Kernel

F = npt.NDArray[np.float64]
B = npt.NDArray[np.bool_]


def _update(stamp: float, angle: F, rate_measured: F, mask: B, reset_gap: F, started: B,
            last_stamp: F, angle_buf: F, rate_buf: F, wa: F, wr: F, f_angle: F,
            f_rate: F) -> tuple[F, F, F]:
    """One sample into the buffers (changed in place) and `started`; returns the new filtered
    angle, rate and last stamps (new arrays: the old ones stay as they were)."""
    n, wa_n = angle_buf.shape
    wr_n = rate_buf.shape[1]
    out_a, out_r, out_t = f_angle.copy(), f_rate.copy(), last_stamp.copy()
    for i in range(n):
        if not mask[i]:
            continue
        dt = stamp - last_stamp[i]
        measured = math.isfinite(rate_measured[i])
        if started[i] and dt > 0.0 and dt <= reset_gap[i]:
            for c in range(wa_n - 1, 0, -1):
                angle_buf[i, c] = angle_buf[i, c - 1]
            angle_buf[i, 0] = angle[i]
            even, odd = 0.0, 0.0
            for c in range(0, wa_n, 2):
                even += angle_buf[i, c] * wa[i, c]
            for c in range(1, wa_n, 2):
                odd += angle_buf[i, c] * wa[i, c]
            new_angle = even + odd
            r = rate_measured[i] if measured else (new_angle - f_angle[i]) / dt
            for c in range(wr_n - 1, 0, -1):
                rate_buf[i, c] = rate_buf[i, c - 1]
            rate_buf[i, 0] = r
            even, odd = 0.0, 0.0
            for c in range(0, wr_n, 2):
                even += rate_buf[i, c] * wr[i, c]
            for c in range(1, wr_n, 2):
                odd += rate_buf[i, c] * wr[i, c]
            out_a[i] = new_angle
            out_r[i] = even + odd
        else:
            r0 = rate_measured[i] if measured else 0.0
            angle_buf[i, :] = angle[i]
            rate_buf[i, :] = r0
            out_a[i] = angle[i]
            out_r[i] = r0
            started[i] = True
        out_t[i] = stamp
    return out_a, out_r, out_t


update = Kernel(_update)


def _window_advance(pos: int, window: npt.NDArray[np.int64], buf: F, ok_buf: B, s1: F, s2: F,
                    cnt: F, value: F, ok: B) -> tuple[F, F, F, F, F]:
    """RollingStd.advance's tick that does not wrap the ring: (StDev, s1, s2, count, the
    tick's stored value), new arrays, the numpy path's float operations in its order (numpy's
    maximum keeps a NaN and the first of two equal values)."""
    n, width = buf.shape
    out, n1, n2, nc, v = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        vi = value[i] if ok[i] else 0.0
        j = (pos - window[i]) % width
        old_ok = ok_buf[i, j]
        old_v = buf[i, j]
        a = (vi - (old_v if old_ok else 0.0)) + s1[i]
        b = (vi * vi - (old_v * old_v if old_ok else 0.0)) + s2[i]
        c = ((1.0 if ok[i] else 0.0) - (1.0 if old_ok else 0.0)) + cnt[i]
        sd = 0.0
        if c >= 2:
            var = (b - a * a / c) / (c - 1.0)
            sd = math.sqrt(var if (var >= 0.0 or var != var) else 0.0)
        out[i], n1[i], n2[i], nc[i], v[i] = sd, a, b, c, vi
    return out, n1, n2, nc, v


window_advance = Kernel(_window_advance)
