"""The pendulum estimator's compiled per-pot-sample path (pendulum_kernels) against its numpy
path, the reference. With libm's exp on both sides (the numpy path's suspension physics patched
to it) they are the same floats to the last bit, from the stream of a batch and from random
suspension states (a torque that departs from the numpy path's, i.e. from
boom_roll_common.suspension's, fails here); with numpy's own SIMD exp the trackers stay bit
for bit and the rest agrees to 1e-12 of each quantity's magnitude over 100 s; the MR table is
np.interp's to the bit."""
from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest

from boom_roll_common import suspension
from boom_roll_controller import compiled, pendulum_estimator, pendulum_kernels
from boom_roll_controller.params import ControllerParams
from boom_roll_controller.pendulum_estimator import PendulumEstimator, plant_arrays

pytestmark = pytest.mark.skipif(not compiled.available(), reason='numba does not import here')

PARAMS = [ControllerParams(style='estimated', estimator_model='pendulum'),
          ControllerParams(style='estimated', estimator_model='pendulum', estimator_flex_frequency=1.3,
                           estimator_friction=600.0, estimator_latency=0.083),
          ControllerParams(style='estimated', estimator_model='pendulum', estimator_latency=0.1371,
                           estimator_coil_time_constant=0.0, estimator_stop_angle=0.01)]
TRACKERS = ('b_angle', 'b_rate', 'b_stamp', 'f_angle', 'f_rate')
STATES = ('i_mr', 'w_mr', 'z_f', '_tau', 'xn', 'tn', 'xm', 'Pm', 'tm')


@pytest.fixture
def libm_exp(monkeypatch: pytest.MonkeyPatch) -> None:
    """The numpy path's suspension physics on libm's exp (the compiled code's)."""
    libm = np.vectorize(math.exp, otypes=[float])
    monkeypatch.setattr(pendulum_estimator, 'S', suspension.physics(suspension.ARRAY_OPS._replace(exp=libm)))


def _pair() -> tuple[PendulumEstimator, PendulumEstimator]:
    """The numpy and the compiled estimator of PARAMS, the last case on the kinematic model
    tracking the chassis."""
    n = len(PARAMS)
    args = (np.array([p.estimator_latency for p in PARAMS]), np.full(n, 2.0), np.full(n, 5e-4),
            np.full(n, 60.0), np.array([True, True, False]))
    return tuple(PendulumEstimator(n, *args, plant=plant_arrays(PARAMS), pendulum=np.array([True, True, False]),
                                   backend=b) for b in ('numpy', 'compiled'))  # type: ignore[return-value]


def _stream(pair: tuple[PendulumEstimator, ...], seconds: float, jitter: float) -> Iterator[int]:
    """Pot at 100 Hz (stamps jittered by `jitter` s; case 1 invalid for 0.2 s, a measured rate
    for 1 s, the clock back once), a command over the MR range, GPS at 10 Hz (a 0.5 s outage),
    into both; yields after every sample."""
    n = pair[0].n
    stale, ok = np.full(n, 0.3), np.ones(n, dtype=bool)
    rng = np.random.default_rng(11)
    for k in range(1, int(seconds * 100) + 1):
        t = (k if k < 900 else k - 50) * 0.01 + jitter * rng.standard_normal()
        good = ok.copy()
        good[1] = not 420 <= k < 440
        rate = np.full(n, 0.05 if 300 <= k < 400 else math.nan)
        roll = 0.03 * np.sin(0.9 * t + np.arange(n)) + 1e-3 * rng.standard_normal(n)
        cmd = np.full(n, 1.0 + math.sin(0.7 * t))
        gps = 0.03 * np.sin(0.3 * t + np.arange(n)) + 1e-4 * rng.standard_normal(n)
        for est in pair:
            est.on_command(cmd)
            est.on_pot(t, roll, rate, good, stale)
            if k % 10 == 0 and not 600 <= k < 650:
                est.on_gps(t, gps, ok, stale)
        yield k


def _assert_same(ref: PendulumEstimator, got: PendulumEstimator, names: tuple[str, ...]) -> None:
    for name in names:
        np.testing.assert_array_equal(getattr(got, name), getattr(ref, name), err_msg=name)


@pytest.mark.parametrize('jitter', [0.0, 1e-4])
def test_with_libms_exp_the_kernel_is_the_numpy_path_to_the_last_bit(libm_exp: None, jitter: float) -> None:
    ref, got = _pair()
    for k in _stream((ref, got), 12.0, jitter):
        _assert_same(ref, got, TRACKERS + STATES)
        np.testing.assert_array_equal(got.hist.v, ref.hist.v)
        if k % 50 == 0:
            for a, b in zip(ref.estimate(k * 0.01), got.estimate(k * 0.01), strict=True):
                np.testing.assert_array_equal(b, a)
    assert np.isfinite(ref.xn[:2]).all() and np.isfinite(ref.x).all() and np.ptp(ref.w_mr) > 0.0
    # the jittered stamps' steps were taken outside the kernel too (their lengths new to it)
    assert len(got._pot_keys) == (4 if jitter else 2)


def test_random_suspension_states_give_the_numpy_paths_torque(libm_exp: None) -> None:
    """One pot sample from random suspension and tracker states (either side of the stops,
    yielded or not, every coil current and some outside the table), some cases restarting,
    some invalid, steps normal, longer than the stale time or not increasing."""
    rng = np.random.default_rng(5)
    for _ in range(40):
        ref, got = _pair()
        n = ref.n
        state = {'i_mr': rng.uniform(-0.2, 2.3, n), 'w_mr': rng.uniform(-1.0, 1.0, n),
                 'z_f': rng.uniform(-1e-3, 1e-3, n), 'i_cmd': rng.uniform(0.0, 2.0, n),
                 'f_angle': rng.uniform(-0.06, 0.06, n), 'f_rate': rng.uniform(-0.3, 0.3, n),
                 'b_angle': rng.uniform(-0.06, 0.06, n), 'b_rate': rng.uniform(-0.3, 0.3, n),
                 'b_stamp': np.full(n, 1.0), '_tau': rng.uniform(-5e3, 5e3, n)}
        state['f_angle'][rng.integers(n)] = math.nan  # a tracker that restarts
        for est in (ref, got):
            for k, v in state.items():
                setattr(est, k, v.copy())
            est.hist.push(1.0)
        good = rng.uniform(size=n) > 0.2
        roll = state['b_angle'] + rng.uniform(-0.01, 0.01, n)
        t = 1.0 + float(rng.choice([0.01, 0.013, 0.5, 0.0]))  # (past the stale time, not after)
        for est in (ref, got):
            est.on_pot(t, roll, np.full(n, math.nan), good, np.full(n, 0.3))
        _assert_same(ref, got, TRACKERS + ('i_mr', 'w_mr', 'z_f', '_tau'))
        np.testing.assert_array_equal(got.hist.v[:, :, 1], ref.hist.v[:, :, 1])


def test_with_numpys_exp_they_agree_to_1e_12_over_100_s() -> None:
    ref, got = _pair()
    worst = dict.fromkeys(STATES + ('estimate',), 0.0)
    scale = dict.fromkeys(worst, 0.0)
    for k in _stream((ref, got), 100.0, 1e-4):
        if k % 5:
            continue
        _assert_same(ref, got, TRACKERS)
        pairs = [(name, getattr(ref, name), getattr(got, name)) for name in STATES]
        if k % 10 == 5:
            pairs += [('estimate', np.stack(ref.estimate(k * 0.01)), np.stack(got.estimate(k * 0.01)))]
        for name, a, b in pairs:
            ok = np.isfinite(a)
            np.testing.assert_array_equal(np.isfinite(b), ok, err_msg=name)
            if ok.any():
                worst[name] = max(worst[name], float(np.max(np.abs(a[ok] - b[ok]))))
                scale[name] = max(scale[name], float(np.max(np.abs(a[ok]))))
    # the libm/SIMD ulp of the hysteretic states' exp does show (not the same bits) ...
    assert worst['w_mr'] > 0.0
    for name in worst:  # ... and stays at round-off
        assert worst[name] <= 1e-12 * scale[name], (name, worst[name], scale[name])


def test_the_mr_table_is_np_interps_to_the_bit() -> None:
    table = suspension._TI
    rng = np.random.default_rng(2)
    currents = np.concatenate([rng.uniform(-0.5, 2.5, 2000), table, np.nextafter(table, 3.0),
                               np.nextafter(table, -1.0)])
    got = np.array([pendulum_kernels.table_rate(float(i)) for i in currents])
    np.testing.assert_array_equal(got, suspension.table_rate_array(currents))
