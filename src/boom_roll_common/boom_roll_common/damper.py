"""MR damper current <-> total boom roll damping rate (the study's measured table).

Measured at 0.075 m/s damper velocity on the four-damper set; between the points the rate is
interpolated linearly, which is the only information the study gives.
"""
from __future__ import annotations

from typing import overload

import numpy as np
import numpy.typing as npt

CURRENT_TABLE_A = (0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0)
RATE_TABLE_NS_M = (5e3, 13e3, 24e3, 39e3, 64e3, 93e3, 123e3)  # total boom roll damping, N*s/m

CURRENT_MIN_A = CURRENT_TABLE_A[0]
CURRENT_MAX_A = CURRENT_TABLE_A[-1]
RATE_MIN_NS_M = RATE_TABLE_NS_M[0]
RATE_MAX_NS_M = RATE_TABLE_NS_M[-1]

_CURRENTS = np.asarray(CURRENT_TABLE_A, dtype=np.float64)
_RATES = np.asarray(RATE_TABLE_NS_M, dtype=np.float64)

ArrayOrFloat = float | npt.NDArray[np.float64]


def _finite_or(x: npt.NDArray[np.float64], fallback: float) -> npt.NDArray[np.float64]:
    # NaN must never reach a damper: it maps to the passive end of the table.
    return np.where(np.isfinite(x) | np.isinf(x), x, fallback)


@overload
def current_to_rate(current_A: float) -> float: ...
@overload
def current_to_rate(current_A: npt.ArrayLike) -> ArrayOrFloat: ...
def current_to_rate(current_A: npt.ArrayLike) -> ArrayOrFloat:
    """Total damping rate (N*s/m) for a damper current (A); current clamped to [0, 2] A, NaN -> 0 A."""
    x = _finite_or(np.asarray(current_A, dtype=np.float64), CURRENT_MIN_A)
    out = np.interp(np.clip(x, CURRENT_MIN_A, CURRENT_MAX_A), _CURRENTS, _RATES)
    return float(out) if out.ndim == 0 else out


@overload
def rate_to_current(rate_Ns_m: float) -> float: ...
@overload
def rate_to_current(rate_Ns_m: npt.ArrayLike) -> ArrayOrFloat: ...
def rate_to_current(rate_Ns_m: npt.ArrayLike) -> ArrayOrFloat:
    """Damper current (A) for a total damping rate (N*s/m); rate clamped to [5, 123] kN*s/m, NaN -> 0 A."""
    x = _finite_or(np.asarray(rate_Ns_m, dtype=np.float64), RATE_MIN_NS_M)
    out = np.interp(np.clip(x, RATE_MIN_NS_M, RATE_MAX_NS_M), _RATES, _CURRENTS)
    return float(out) if out.ndim == 0 else out


def rate_to_current_one(rate_Ns_m: float) -> float:
    """rate_to_current of one float, in scalar arithmetic numba compiles as it is (the
    controller's compiled tick calls it): the same NaN rule, clamp and table, and the same bits
    (numba's scalar np.interp is numpy's)."""
    x = RATE_MIN_NS_M if rate_Ns_m != rate_Ns_m else rate_Ns_m
    x = x if x > RATE_MIN_NS_M else RATE_MIN_NS_M  # np.clip's max, then its min
    x = x if x < RATE_MAX_NS_M else RATE_MAX_NS_M
    return float(np.interp(x, _RATES, _CURRENTS))
