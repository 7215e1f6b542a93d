"""The estimated law's compiled tick (law_kernels) against its numpy path, the reference: the
same floats to the last bit, on a batch that runs every term (skyhook and force law, on/off,
the end-stop gate, low- and band-pass mode terms, the terrain gate, the lock term, smoothing)
beside a trigger case, through outages, a fail-safe, a jittered tick and a clock that goes back;
and on single ticks from hand-made states with the edge values (a relative rate of exactly 0,
NaN and infinite estimates)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_common.samples import BoomSample, ChassisSample, ChassisSource
from boom_roll_controller import compiled
from boom_roll_controller.core import Controller
from boom_roll_controller.laws import TickInputs
from boom_roll_controller.laws.estimated import EstimatedLaw, EstimatedState
from boom_roll_controller.params import ControllerParams, load_params_file
from boom_roll_controller.presets import config_file

needs_numba = pytest.mark.skipif(not compiled.available(), reason='numba does not import here')


def _params() -> list[ControllerParams]:
    base = load_params_file(config_file('controller_estimated.yaml'))
    return [
        base,
        base.replace(estimator_model='kinematic', estimated_lock_rate=0.05, estimated_smoothing=0.3),
        base.replace(estimated_mode_filter='bandpass', estimated_terrain_ratio=0.0, skyhook_gain=60e3,
                     estimated_min_relative_rate=0.002),
        base.replace(skyhook_gain=60e3, estimated_force_law=False, estimated_angle_gain=0.5,
                     estimated_mode_damping_ratio=0.0, estimated_mode_gain=0.0, estimated_gate_angle=0.0),
        base.replace(skyhook_gain=60e3, estimated_force_law=False, skyhook_mode='onoff',
                     estimated_lock_rate=0.1, estimated_lock_ratio=0.0, estimated_smoothing=0.05,
                     estimated_mode_filter='bandpass', estimated_mode_q=3.0),
        ControllerParams(style='5'),
    ]


def _run(monkeypatch: pytest.MonkeyPatch, backend: str) -> tuple[list[np.ndarray], np.ndarray]:
    """12 s of pot (100 Hz), GPS (10 Hz, a 0.6 s outage: fail-safe) and cylinders (a wing
    raise), ticks at 50 Hz with a jittered stamp, the clock back by 2 s once; every tick's
    outputs and the law's state after it, a peek before every seventh; and the damping
    rates (ticks, cases)."""
    monkeypatch.setenv(compiled.ENV_VAR, backend)
    params = _params()
    n = len(params)
    ctl = Controller(params)
    rng = np.random.default_rng(7)
    phase = np.arange(n) * 0.7
    out: list[np.ndarray] = []
    rates = []
    t_back = 0.0
    for k in range(1, 1201):
        t = k * 0.01 - t_back
        ext = 0.2 + (0.09 * (t - 3.0) if 3.0 < t < 4.0 else 0.0)
        ctl.on_boom(BoomSample(stamp=t, roll=0.02 * np.sin(0.9 * t + phase) + 0.004 * np.sin(9.0 * t),
                               roll_rate=math.nan, left_cylinder_extension=ext, right_cylinder_extension=0.2,
                               left_cylinder_rate=math.nan, right_cylinder_rate=math.nan,
                               roll_valid=True, cylinders_valid=True))
        if k % 10 == 0 and not 600 <= k < 660:
            ctl.on_chassis(ChassisSample(stamp=t, roll=0.03 * np.sin(0.4 * t + phase) + 0.01 * np.sin(11.0 * t),
                                         roll_rate=math.nan, pitch=0.0, yaw_rate=0.0, speed=5.0,
                                         source=ChassisSource.GPS, valid=True))
        if k % 2 == 0:
            now = t + 2e-4 * float(rng.standard_normal())
            if k % 14 == 0:
                out += _values(ctl.peek(now))
            o = ctl.step(now)
            out += _values(o)
            rates.append(o.damping_rate)
            st: EstimatedState = ctl.state.laws['estimated']
            out += [a for a in st if a is not None]
        if k == 900:
            t_back = 2.0
    return out, np.array(rates)


def _values(o: object) -> list[np.ndarray]:
    names = ('current', 'damping_rate', 'mode', 'failsafe', 'trigger_count', 'est_chassis_rate',
             'est_boom_rate_to_ground', 'est_mode_gate_open')
    return [np.asarray(getattr(o, a)) for a in names]


@needs_numba
def test_compiled_law_is_the_numpy_path_to_the_last_bit(monkeypatch: pytest.MonkeyPatch) -> None:
    (ref, rates), (got, _) = _run(monkeypatch, 'numpy'), _run(monkeypatch, 'compiled')
    assert len(ref) == len(got) > 5000
    # every estimated case's terms raised the rate at times, and each fell back in the outage
    assert ((rates[:, :5] > 5.1e3).mean(axis=0) > 0.01).all()
    assert (rates[315:328, :5] == 5e3).all()
    for a, b in zip(ref, got, strict=True):
        np.testing.assert_array_equal(a, b)


def _law(monkeypatch: pytest.MonkeyPatch) -> tuple[Controller, EstimatedLaw]:
    monkeypatch.setenv(compiled.ENV_VAR, 'compiled')
    ctl = Controller(_params()[:5])
    law = ctl.law('estimated')
    assert isinstance(law, EstimatedLaw)
    return ctl, law


@needs_numba
@pytest.mark.parametrize('seed', range(6))
def test_one_tick_from_any_state_is_the_numpy_paths(monkeypatch: pytest.MonkeyPatch, seed: int) -> None:
    ctl, law = _law(monkeypatch)
    n = ctl.n_cases
    rng = np.random.default_rng(seed)

    def pick(scale: float) -> np.ndarray:
        x = scale * rng.standard_normal(n)
        edge = np.array([0.0, -0.0, math.nan, math.inf, -math.inf, 1e-300])
        return np.where(rng.random(n) < 0.3, rng.choice(edge, n), x)

    est = law.estimator
    est.b_rate, est.b_angle = pick(0.05), pick(0.03)
    values = (pick(0.03), pick(0.05), pick(0.03), pick(0.05))
    usable = rng.random((4, n)) < 0.8
    failsafe = rng.random(n) < 0.2
    dflt = np.full(n, 5e3)
    f = ctl._f_chassis  # the filters: unused by the law
    inp = TickInputs(1.0, float(rng.choice([0.0, 0.02, 0.021, 0.5])), usable, failsafe, rng.random(n) < 0.8,
                     pick(0.05), pick(0.05), pick(0.05), pick(0.03), f, f, f, f, pick(0.1), pick(0.1),
                     dflt, np.full(n, 123e3))
    states = [EstimatedState(),
              EstimatedState(rate=np.abs(pick(5e4)), lf=np.stack([pick(0.05), pick(0.05)]),
                             gate=np.abs(rng.standard_normal((11, n))) * 1e-4,
                             lock=np.abs(np.stack([pick(1e-3), pick(1e-3)])))]
    for st in states:
        with np.errstate(all='ignore'):  # the edge values' inf - inf on the numpy path
            ref = law._rate_numpy(st, inp, values)
        got = law._rate_compiled(st, inp, values)
        np.testing.assert_array_equal(ref.rate, got.rate)
        np.testing.assert_array_equal(ref.mode, got.mode)
        for a, b in zip(ref.state, got.state, strict=True):
            assert (a is None) == (b is None)
            if a is not None:
                np.testing.assert_array_equal(a, b)
        assert ref.values is not None and got.values is not None
        for name, v in ref.values.items():
            np.testing.assert_array_equal(v, got.values[name])


def test_without_numba_the_law_runs_its_numpy_path(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(compiled.ENV_VAR, 'numpy')
    law = Controller(_params()[0]).law('estimated')
    assert isinstance(law, EstimatedLaw) and law._backend == 'numpy'


@needs_numba
def test_the_compiled_state_machine_is_the_numpy_one(monkeypatch: pytest.MonkeyPatch) -> None:
    from boom_roll_controller.state_machine import TriggerStateMachine

    hold = np.array([0.5, 0.0, 0.5, 0.0, 2.0, 0.13])
    ramp = np.array([0.1, 0.5, 0.0, 0.0, 3.0, 0.07])
    rates = (np.full(6, 5e3), np.array([123e3, 64e3, 123e3, 9e3, 5e3, 40e3]), hold, ramp)
    machines = {}
    for backend in ('numpy', 'compiled'):
        monkeypatch.setenv(compiled.ENV_VAR, backend)
        machines[backend] = TriggerStateMachine(*rates)
        assert machines[backend].backend == backend
    rng = np.random.default_rng(3)
    states = {b: m.initial() for b, m in machines.items()}
    seen = set()
    for k in range(3000):
        now = k * 0.02 + 1e-4 * float(rng.standard_normal())
        event = rng.random(6) < (0.3 if (k // 100) % 2 else 0.02)
        reset = rng.random(6) < 0.01 if k % 3 else None
        got = {}
        for b, m in machines.items():
            rate, mode, states[b] = m.step(states[b], now, event, reset)
            got[b] = (rate, mode, *states[b])
        for a, c in zip(got['numpy'], got['compiled'], strict=True):
            np.testing.assert_array_equal(a, c)
        seen |= set(got['numpy'][1].tolist())
    assert len(seen) == 4  # triggered, hold, ramp and default all ran
