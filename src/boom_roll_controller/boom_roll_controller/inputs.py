"""Input health: which inputs each style needs, validity codes (a sample's checks, for a batch
and for one case's plain floats), and the fail-safe reason text."""
from __future__ import annotations

import math
from enum import IntEnum

import numpy as np
import numpy.typing as npt


class Input(IntEnum):
    CHASSIS = 0
    BOOM_ROLL = 1
    CYLINDERS = 2
    HEIGHTS = 3


INPUT_NAMES = {
    Input.CHASSIS: 'chassis state (/chassis/state)',
    Input.BOOM_ROLL: 'boom roll (/boom/state)',
    Input.CYLINDERS: 'wing cylinders (/boom/state)',
    Input.HEIGHTS: 'boom heights (/boom/heights)',
}


class Health(IntEnum):
    """Why an input cannot be used; OK = usable."""

    OK = 0
    NO_SAMPLE = 1
    STALE = 2
    FLAGGED = 3
    NOT_FINITE = 4
    OUT_OF_RANGE = 5
    BACKWARDS = 6
    MISSING_SENSOR = 7
    BAD_SHAPE = 8
    AHEAD = 9


HEALTH_TEXT = {
    Health.NO_SAMPLE: 'no sample received yet',
    Health.STALE: 'stale: no valid sample within stale_timeout',
    Health.FLAGGED: 'invalid: the sensor flags its reading not valid',
    Health.NOT_FINITE: 'invalid: NaN or infinite value',
    Health.OUT_OF_RANGE: 'invalid: value out of physical range',
    Health.BACKWARDS: 'invalid: stamp went backwards',
    Health.MISSING_SENSOR: 'invalid: configured height sensor not in the message',
    Health.BAD_SHAPE: 'invalid: heights/valid/names lengths differ',
    Health.AHEAD: 'invalid: stamp ahead of the control clock by more than stale_timeout',
}

# Physical plausibility limits: a value beyond these is a sensor or decoding fault.
CHASSIS_ROLL_MAX = 0.6  # rad (34 deg: far past tipping)
CHASSIS_RATE_MAX = 3.0  # rad/s
BOOM_ROLL_MAX = 0.2  # rad relative (11 deg; roll stops are at 2.5-3 deg)
BOOM_RATE_MAX = 3.0  # rad/s relative
CYLINDER_EXTENSION_RANGE = (-1.0, 3.0)  # m
CYLINDER_RATE_MAX = 2.0  # m/s
HEIGHT_RANGE = (0.0, 20.0)  # m; outside, or not finite (REP 117: +inf no echo, -inf too close, NaN invalid): missing

_OK, _FLAGGED, _NOT_FINITE, _OUT_OF_RANGE = (int(Health.OK), int(Health.FLAGGED), int(Health.NOT_FINITE),
                                             int(Health.OUT_OF_RANGE))
F = npt.NDArray[np.float64]
B = npt.NDArray[np.bool_]
Ints = npt.NDArray[np.int64]


def first_failing(flag_ok: B, finite: B, in_range: B) -> Ints:
    """Per case the Health of a sample from its checks: the first that fails, else OK."""
    if (flag_ok & finite & in_range).all():
        out = np.empty(flag_ok.shape[0], dtype=np.int64)  # the usual case: 2 arrays, not 6
        out.fill(_OK)
        return out
    code: Ints = np.where(~flag_ok, _FLAGGED, np.where(~finite, _NOT_FINITE,
                                                        np.where(~in_range, _OUT_OF_RANGE, _OK)))
    return code


def chassis_codes(roll: F, rate: F, valid: B) -> Ints:
    """Health of chassis samples (roll rad, roll rate rad/s or NaN = not measured)."""
    with np.errstate(invalid='ignore'):
        finite = np.isfinite(roll) & ~np.isinf(rate)
        in_range = (np.abs(roll) <= CHASSIS_ROLL_MAX) & ~(np.abs(rate) > CHASSIS_RATE_MAX)
    return first_failing(valid, finite, in_range)


def boom_codes(roll: F, rate: F, cylinders: tuple[F, F, F, F], roll_valid: B,
               cylinders_valid: B) -> tuple[Ints, Ints]:
    """Health of boom samples: the relative roll (rad, rad/s or NaN) and the cylinders
    (left extension m, left rate m/s or NaN, right extension, right rate)."""
    lx, lv, rx, rv = cylinders
    lo, hi = CYLINDER_EXTENSION_RANGE
    with np.errstate(invalid='ignore'):
        roll_code = first_failing(roll_valid, np.isfinite(roll) & ~np.isinf(rate),
                                  (np.abs(roll) <= BOOM_ROLL_MAX) & ~(np.abs(rate) > BOOM_RATE_MAX))
        cyl_code = first_failing(
            cylinders_valid, np.isfinite(lx) & np.isfinite(rx) & ~np.isinf(lv) & ~np.isinf(rv),
            (lx >= lo) & (lx <= hi) & (rx >= lo) & (rx <= hi)
            & ~(np.abs(lv) > CYLINDER_RATE_MAX) & ~(np.abs(rv) > CYLINDER_RATE_MAX))
    return roll_code, cyl_code


# One case's plain floats: the same checks without a numpy call (the node and the offline
# replay run one case, where the arrays' per-call cost is most of a sample's).
def _first(flag_ok: bool, finite: bool, in_range: bool) -> int:
    if not flag_ok:
        return _FLAGGED
    if not finite:
        return _NOT_FINITE
    return _OK if in_range else _OUT_OF_RANGE


def chassis_code(roll: float, rate: float, valid: bool) -> int:
    """chassis_codes of one case."""
    return _first(valid, math.isfinite(roll) and not math.isinf(rate),
                  abs(roll) <= CHASSIS_ROLL_MAX and not abs(rate) > CHASSIS_RATE_MAX)


def boom_code(roll: float, rate: float, cylinders: tuple[float, ...], roll_valid: bool,
              cylinders_valid: bool) -> tuple[int, int]:
    """boom_codes of one case (cylinders: the four values, as there)."""
    lx, lv, rx, rv = cylinders
    lo, hi = CYLINDER_EXTENSION_RANGE
    finite = math.isfinite(lx) and math.isfinite(rx) and not math.isinf(lv) and not math.isinf(rv)
    in_range = (lo <= lx <= hi and lo <= rx <= hi and not abs(lv) > CYLINDER_RATE_MAX
                and not abs(rv) > CYLINDER_RATE_MAX)
    return (_first(roll_valid, math.isfinite(roll) and not math.isinf(rate),
                   abs(roll) <= BOOM_ROLL_MAX and not abs(rate) > BOOM_RATE_MAX),
            _first(cylinders_valid, finite, in_range))


_BASE = 16
_cache: dict[int, str] = {0: ''}


def reason_key(codes: npt.NDArray[np.int64], failing: npt.NDArray[np.bool_]) -> npt.NDArray[np.int64]:
    """codes, failing: (n_inputs, n) -> one integer per case encoding every failing input's code."""
    weights = _BASE ** np.arange(codes.shape[0], dtype=np.int64)
    key: npt.NDArray[np.int64] = (np.where(failing, codes, 0) * weights[:, None]).sum(axis=0)
    return key


def reason_text(key: int) -> str:
    """The fail-safe reason for one key: 'input: why; input: why'."""
    text = _cache.get(key)
    if text is None:
        parts = []
        k = key
        for inp in Input:
            code = k % _BASE
            k //= _BASE
            if code:
                parts.append(f'{INPUT_NAMES[inp]}: {HEALTH_TEXT[Health(code)]}')
        text = '; '.join(parts)
        _cache[key] = text
    return text


def reason_texts(keys: npt.NDArray[np.int64]) -> tuple[str, ...]:
    if keys.shape[0] == 1:
        return (reason_text(int(keys[0])),)
    uniq, inv = np.unique(keys, return_inverse=True)
    table = np.array([reason_text(int(k)) for k in uniq], dtype=object)
    return tuple(table[inv])
