"""One boom heights sample into each case's health code and its wing height errors (height -
target at the case's left and right sensors), as the numpy reference and as a numba kernel
doing the same float operations (compiled.py chooses; tests/controller/test_tick_parts.py holds
the two equal to the last bit). A height out of range (no echo) is missing data, never a
height, and never fail-safe: that wing's error is NaN until a good one comes.
"""
from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .compiled import Kernel
from .inputs import HEIGHT_RANGE, Health, first_failing

F = npt.NDArray[np.float64]
B = npt.NDArray[np.bool_]
Ints = npt.NDArray[np.int64]

_OK, _NOT_FINITE, _OUT_OF_RANGE, _MISSING_SENSOR = (int(Health.OK), int(Health.NOT_FINITE),
                                                    int(Health.OUT_OF_RANGE), int(Health.MISSING_SENSOR))
_LO, _HI = HEIGHT_RANGE


def _numpy(h: F, v: B, target: F, li: Ints, ri: Ints, found: B, left_err: F,
           right_err: F) -> tuple[Ints, F, F]:
    n = target.shape[0]
    rows = np.arange(n)
    with np.errstate(invalid='ignore'):
        code = np.where(~found, _MISSING_SENSOR,
                        first_failing(np.ones(n, bool), np.isfinite(target),
                                      (target >= _LO) & (target <= _HI)))
    li0, ri0 = np.maximum(li, 0), np.maximum(ri, 0)
    hl, hr = h[rows, li0], h[rows, ri0]
    with np.errstate(invalid='ignore'):
        okl = found & v[rows, li0] & (hl >= _LO) & (hl <= _HI)
        okr = found & v[rows, ri0] & (hr >= _LO) & (hr <= _HI)
    good = code == _OK
    # (np.where evaluates both branches: inf - inf of a rejected sample is discarded.)
    with np.errstate(invalid='ignore'):
        left = np.where(good & okl, hl - target, np.where(good, np.nan, left_err))
        right = np.where(good & okr, hr - target, np.where(good, np.nan, right_err))
    return code, left, right


def _kernel(h: F, v: B, target: F, li: Ints, ri: Ints, found: B, left_err: F,
            right_err: F) -> tuple[Ints, F, F]:
    n = target.shape[0]
    code, left, right = np.empty(n, np.int64), np.empty(n), np.empty(n)
    for i in range(n):
        t = target[i]
        if not found[i]:
            c = _MISSING_SENSOR
        elif not np.isfinite(t):
            c = _NOT_FINITE
        elif not (t >= _LO and t <= _HI):
            c = _OUT_OF_RANGE
        else:
            c = _OK
        code[i] = c
        a, b = max(li[i], 0), max(ri[i], 0)
        hl, hr = h[i, a], h[i, b]
        if c != _OK:
            left[i], right[i] = left_err[i], right_err[i]
            continue
        okl = found[i] and v[i, a] and hl >= _LO and hl <= _HI
        okr = found[i] and v[i, b] and hr >= _LO and hr <= _HI
        left[i] = hl - t if okl else np.nan
        right[i] = hr - t if okr else np.nan
    return code, left, right


_compiled = Kernel(_kernel)


def sensor_errors(backend: str, h: F, v: B, target: F, li: Ints, ri: Ints, found: B, left_err: F,
                right_err: F) -> tuple[Ints, F, F]:
    """(Health code (n,), left error, right error (m, NaN = none)) of heights `h` and their valid
    flags `v` (n, k) against `target` (n,): the sensor columns `li`, `ri` (n,) of each case,
    `found` where both are in the message; a rejected sample keeps `left_err`/`right_err`."""
    if h.shape[1] == 0:  # no sensor at all: none of the configured ones is there
        return np.full(target.shape[0], _MISSING_SENSOR, dtype=np.int64), left_err, right_err
    fn = _compiled if backend == 'compiled' else _numpy
    return fn(h, v, target, li, ri, found, left_err, right_err)  # type: ignore[no-any-return]
