"""The controller core's per-tick and per-heights-sample parts (tick_parts: the inputs' health,
the command's finishing; height_errors: a heights sample's codes and wing errors), compiled
against the numpy path, the reference: every output equal to the last bit, on random batches that
reach every branch (fresh, stale, never received, ahead of the clock; raised, default and
fail-safe; rising edges; NaN and out-of-table rates; heights out of range, no echo, a sensor not
in the message)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_common.samples import DamperMode
from boom_roll_controller import compiled, height_errors, tick_parts
from boom_roll_controller.inputs import Health

needs_numba = pytest.mark.skipif(not compiled.available(), reason='numba does not import here')

N, M = 40, 4  # cases, inputs


def _assert_same(a: tuple[object, ...], b: tuple[object, ...]) -> None:
    for name, x, y in zip(type(a)._fields, a, b, strict=True):
        if x is None or y is None:
            assert x is y, name
            continue
        x, y = np.asarray(x), np.asarray(y)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert x.tobytes() == y.tobytes(), name  # bits: NaN equal to NaN, -0.0 not 0.0


def _health_case(rng: np.random.Generator, ahead: bool) -> tuple[object, ...]:
    now = 100.0 + rng.random()
    stale = rng.uniform(0.05, 0.5, N)
    ages = rng.choice([0.01, 0.3, 0.8, math.inf, -0.02], size=(M, N))
    if ahead:
        ages[1, ::7] = -2.0  # far ahead of the clock
    last_good = tuple(now - ages)  # inf age: never received (-inf)
    codes = tuple(rng.choice([int(Health.OK)] * 4 + [int(Health.FLAGGED), int(Health.BACKWARDS)],
                             size=(M, N)).astype(np.int64))
    need = rng.random((M, N)) > 0.3
    rates = rng.normal(0.0, 0.05, (2, N))
    rates[0, ::5] = math.nan
    return now, last_good, codes, stale, need, rates[0], rates[1]


@needs_numba
@pytest.mark.parametrize('ahead', [False, True])
def test_the_compiled_health_is_the_numpy_path_to_the_last_bit(ahead: bool) -> None:
    rng = np.random.default_rng(3 + ahead)
    seen = set()
    for _ in range(30):
        args = _health_case(rng, ahead)
        ref = tick_parts.health('numpy', *args)
        got = tick_parts.health('compiled', *args)
        _assert_same(ref, got)
        seen |= set(np.unique(ref.health).tolist())
        assert (ref.ahead_code is not None) == ahead
    expected = {Health.OK, Health.STALE, Health.NO_SAMPLE, Health.FLAGGED, Health.BACKWARDS}
    assert seen >= {int(h) for h in expected | ({Health.AHEAD} if ahead else set())}


def _finish_case(rng: np.random.Generator) -> tuple[object, ...]:
    modes = [int(DamperMode.DEFAULT), int(DamperMode.TRIGGERED), int(DamperMode.FAILSAFE)]
    rate = rng.uniform(0.0, 140e3, N)  # beyond the table's 5-123 kN*s/m at both ends
    rate[::9] = math.nan
    rate[1::11] = 64e3  # a table point
    return (rate, rng.choice(modes[:2], N).astype(np.int64), rng.random(N) > 0.8,
            rng.uniform(5e3, 20e3, N), rng.uniform(0.0, 0.5, N), rng.integers(1, 4, N),
            rng.choice(modes, N).astype(np.int64), rng.random(N) > 0.7, rng.integers(0, 50, N),
            rng.integers(0, 9, N), rng.integers(0, 9, N), int(rng.integers(50, 60)))


@needs_numba
def test_the_compiled_finish_is_the_numpy_path_to_the_last_bit() -> None:
    rng = np.random.default_rng(8)
    rising = 0
    for _ in range(30):
        args = _finish_case(rng)
        ref = tick_parts.finish('numpy', *args)
        _assert_same(ref, tick_parts.finish('compiled', *args))
        rising += int((ref.trigger_count > args[9]).sum())
        assert np.all((ref.current >= 0.0) & (ref.current <= 2.0))
    assert rising > 0


@needs_numba
def test_a_non_finite_default_current_takes_the_numpy_repair_on_both_paths() -> None:
    args = list(_finish_case(np.random.default_rng(2)))
    args[1] = np.zeros(N, dtype=np.int64)  # nothing raised: every case on its default current
    args[4] = np.full(N, math.nan)
    ref = tick_parts.finish('numpy', *args)
    _assert_same(ref, tick_parts.finish('compiled', *args))
    assert np.all(ref.current == 0.0)


def _heights_case(rng: np.random.Generator) -> tuple[object, ...]:
    k = 5
    h = rng.uniform(-1.0, 22.0, (N, k))  # beyond the 0-20 m range at both ends
    h[::6, 2] = math.nan
    h[1::7, 0] = math.inf  # no echo
    target = rng.uniform(-0.5, 21.0, N)
    target[::8] = math.nan
    li = rng.integers(-1, k, N)  # -1: the case's sensor not in the message
    ri = rng.integers(0, k, N)
    return (h, rng.random((N, k)) > 0.2, target, li, ri, (li >= 0) & (ri >= 0),
            rng.normal(0.0, 0.1, N), rng.normal(0.0, 0.1, N))


@needs_numba
def test_the_compiled_height_errors_are_the_numpy_path_to_the_last_bit() -> None:
    rng = np.random.default_rng(5)
    codes: set[int] = set()
    for _ in range(30):
        args = _heights_case(rng)
        ref = height_errors.sensor_errors('numpy', *args)
        got = height_errors.sensor_errors('compiled', *args)
        for a, b in zip(ref, got, strict=True):
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
        codes |= set(ref[0].tolist())
    assert codes == {int(h) for h in (Health.OK, Health.NOT_FINITE, Health.OUT_OF_RANGE,
                                      Health.MISSING_SENSOR)}


@pytest.mark.parametrize('backend', ['numpy', pytest.param('compiled', marks=needs_numba)])
def test_a_heights_sample_without_sensors_is_rejected_as_missing_them(backend: str) -> None:
    left, right = np.array([0.1, 0.2]), np.array([0.3, 0.4])
    empty = np.zeros((2, 0))
    code, le, re = height_errors.sensor_errors(backend, empty, empty > 0, np.full(2, 0.5),
                                             np.full(2, -1), np.full(2, -1), np.zeros(2, bool),
                                             left, right)
    assert code.tolist() == [int(Health.MISSING_SENSOR)] * 2
    assert le.tolist() == [0.1, 0.2] and re.tolist() == [0.3, 0.4]
