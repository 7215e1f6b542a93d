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
