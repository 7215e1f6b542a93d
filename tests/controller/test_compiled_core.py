"""The controller core's compiled kernels against its numpy path, the reference: the same floats
to the last bit. The pendulum estimator's propagation (estimator_kernels) on a batch whose cases
step differently (their own GPS latencies, an outage, a restart; the numpy path's suspension
physics on libm's exp, as the compiled one is: test_compiled_estimator.py), the angle/rate filters
(filter_kernels) on mixed filters, gaps, a measured rate and a clock reset, the rolling StDev's tick
(filter_kernels.window_advance) over its ring's wraps; and how the path is chosen (compiled.py)."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from boom_roll_common import suspension
from boom_roll_controller import compiled, pendulum_estimator
from boom_roll_controller.errors import ParameterError
from boom_roll_controller.filters import AngleRateFilter, RollingStd
from boom_roll_controller.params import ControllerParams
from boom_roll_controller.pendulum_estimator import PendulumEstimator, plant_arrays

needs_numba = pytest.mark.skipif(not compiled.available(), reason='numba does not import here')

PARAMS = [ControllerParams(style='estimated', estimator_model='pendulum'),
          ControllerParams(style='estimated', estimator_model='pendulum', estimator_flex_frequency=1.3,
                           estimator_friction=600.0, estimator_latency=0.083),
          ControllerParams(style='estimated', estimator_model='pendulum', estimator_latency=0.1371,
                           estimator_pivot_coupling=-2500.0)]


def _estimator(backend: str) -> PendulumEstimator:
    n = len(PARAMS)
    args = (np.array([p.estimator_latency for p in PARAMS]), np.full(n, 2.0), np.full(n, 5e-4),
            np.full(n, 60.0), np.ones(n, dtype=bool))
    return PendulumEstimator(n, *args, plant=plant_arrays(PARAMS), pendulum=np.ones(n, dtype=bool),
                             backend=backend)


def _feed(est: PendulumEstimator) -> list[np.ndarray]:
    """10 s of pot (100 Hz, a jittered stamp, case 1 invalid for a while) and GPS (10 Hz, a 0.5 s
    outage); the state now, the posterior and the estimates after every GPS sample."""
    n = est.n
    stale, ok = np.full(n, 0.3), np.ones(n, dtype=bool)
    rng = np.random.default_rng(4)
    out = []
    for k in range(1, 1001):
        t = k * 0.01 + 1e-4 * rng.standard_normal()
        good = ok.copy()
        good[1] = not 420 <= k < 440
        est.on_command(np.full(n, 0.5 + 0.5 * math.sin(0.7 * t)))
        est.on_pot(t, 0.02 * np.sin(0.9 * t + np.arange(n)), np.full(n, math.nan), good, stale)
        if k % 10 == 0 and not 600 <= k < 650:
            est.on_gps(t, 0.03 * np.sin(0.3 * t + np.arange(n)) + 1e-4 * rng.standard_normal(n), ok, stale)
            out += [est.xn.copy(), est.xm.copy(), est.Pm.copy(), *est.estimate(t + 0.005)]
    return out


@needs_numba
def test_compiled_propagation_is_the_numpy_path_to_the_last_bit(monkeypatch: pytest.MonkeyPatch) -> None:
    libm = np.vectorize(math.exp, otypes=[float])
    monkeypatch.setattr(pendulum_estimator, 'S', suspension.physics(suspension.ARRAY_OPS._replace(exp=libm)))
    ref, got = _feed(_estimator('numpy')), _feed(_estimator('compiled'))
    assert len(ref) == len(got) > 300
    assert all(np.isfinite(a).all() for a in ref[-8:])
    for a, b in zip(ref, got, strict=True):
        np.testing.assert_array_equal(a, b)


def test_an_unknown_backend_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(compiled.ENV_VAR, 'fast')
    with pytest.raises(ParameterError, match=r"\$BOOM_ROLL_CONTROLLER_CORE = 'fast' must be one of numpy, compiled, auto"):
        compiled.resolve_backend()
    assert compiled.resolve_backend('NumPy') == 'numpy'


def test_without_numba_auto_runs_numpy_and_says_so_once(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(compiled, '_tried', True)
    monkeypatch.setattr(compiled, '_numba', None)
    monkeypatch.setattr(compiled, '_warned', False)
    monkeypatch.delenv(compiled.ENV_VAR, raising=False)
    with pytest.warns(RuntimeWarning, match="numba does not import: the controller core's kernels run on the numpy path"):
        assert compiled.resolve_backend() == 'numpy'
    with warnings.catch_warnings(record=True) as again:
        warnings.simplefilter('always')
        assert compiled.resolve_backend() == 'numpy'
    assert again == []
    with pytest.raises(ParameterError, match='controller core backend compiled needs numba'):
        compiled.resolve_backend('compiled')
    assert _estimator('auto').backend == 'numpy'
    assert AngleRateFilter([5], [5]).backend == 'numpy'


def _filter_run(backend: str) -> list[np.ndarray]:
    """4 cases (ma5, lowlag, ma5, lowlag), 600 samples: case 1 misses some (a gap past reset_gap),
    case 2 has a measured rate from sample 200 on, every case sees the clock go back once; the
    filtered angle and rate after every sample."""
    f = AngleRateFilter([5, 3, 5, 3], [5, 3, 5, 3], backend=backend)
    rng = np.random.default_rng(7)
    gap = np.full(4, 0.05)
    out = []
    for k in range(600):
        t = (k if k < 400 else k - 150) * 0.01 + 1e-5 * rng.standard_normal()
        mask = np.ones(4, dtype=bool)
        mask[1] = not 100 <= k < 110 and k % 7 != 3
        rate = np.full(4, math.nan)
        if k >= 200:
            rate[2] = 0.1 * math.cos(t)
        f.update(t, 0.05 * np.sin(t + np.arange(4)) * 10.0 ** rng.uniform(-3, 1, 4), rate, mask, gap)
        out += [f.angle.copy(), f.rate.copy(), f.last_stamp.copy()]
    return out


@needs_numba
def test_compiled_filters_are_the_numpy_path_to_the_last_bit() -> None:
    ref, got = _filter_run('numpy'), _filter_run('compiled')
    assert np.isfinite(ref[-2]).all() and np.ptp([r[1] for r in ref[::3]]) > 0.0
    for a, b in zip(ref, got, strict=True):
        np.testing.assert_array_equal(a, b)


def _window_run(backend: str) -> list[np.ndarray]:
    """200 ticks of a rolling StDev over windows 5, 8 (the ring's width: it wraps every 8 ticks,
    where the sums are recomputed on numpy) and 3, invalid ticks and a run of them among; each
    tick's StDev and sums, a tick peeked and dropped every 7th, as the core's peek does."""
    rs = RollingStd([5, 8, 3], backend=backend)
    st = rs.initial()
    rng = np.random.default_rng(9)
    out = []
    for k in range(200):
        value = 0.01 * rng.standard_normal(3) + 1e-3 * k
        ok = rng.random(3) > 0.2
        ok[1] &= not 40 <= k < 52
        if k % 7 == 0:
            rs.advance(st, value * 2.0, ok)  # a peek: computed, not stored
        sd, st = rs.advance(st, value, ok)
        RollingStd.store(st)
        out += [sd, st.s1.copy(), st.s2.copy(), st.cnt.copy()]
    return out


@needs_numba
def test_compiled_rolling_stdev_is_the_numpy_path_to_the_last_bit() -> None:
    ref, got = _window_run('numpy'), _window_run('compiled')
    assert (ref[-4] > 0.0).all() and (np.array(ref[0::4]) == 0.0).any()  # both branches of the StDev
    for a, b in zip(ref, got, strict=True):
        np.testing.assert_array_equal(a, b)
