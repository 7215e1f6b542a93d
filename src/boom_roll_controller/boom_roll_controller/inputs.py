"""Input health: which inputs each style needs, validity codes, and the fail-safe reason text."""
from __future__ import annotations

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
