"""The vectorised batch equals the same cases run one by one (styles and parameters per case)."""
from __future__ import annotations

import numpy as np
import pytest

from boom_roll_controller.core import Controller
from boom_roll_controller.errors import InputShapeError, ParameterError
from boom_roll_controller.params import STYLES, ControllerParams
from support import synthetic as syn

N = 16
DT = 0.02


def _params(rng: np.random.Generator) -> list[ControllerParams]:
    out = []
    for i in range(N):
        out.append(ControllerParams(
            style=STYLES[i % len(STYLES)],
            filter=('ma5', 'lowlag')[int(rng.integers(2))],
            hold_time=float(rng.uniform(0, 0.6)), ramp_time=float(rng.uniform(0, 0.6)),
            chassis_rate_deadband=float(rng.uniform(0, 0.02)),
            triggered_current=float(rng.uniform(1.0, 2.0)),
            default_current=float(rng.uniform(0.0, 0.5)),
            wing_trigger=bool(rng.integers(2)), wing_triggered_current=float(rng.uniform(0.5, 2.0)),
            skyhook_mode=('onoff', 'continuous')[int(rng.integers(2))],
            severity_gate=float(rng.choice([0.0, 0.02])),
            severity_window=float(rng.choice([1.0, 2.0])),
            stale_timeout=float(rng.choice([0.1, 0.3])),
            lag_match=bool(rng.integers(2)), chassis_latency=float(rng.choice([0.0, 0.1])),
        ))
    return out


def _signals(rng: np.random.Generator, ticks: int) -> dict[str, np.ndarray]:
    t = np.arange(ticks) * DT
    ph = rng.uniform(0, 2 * np.pi, size=(N, 1))
    amp = rng.uniform(0.01, 0.06, size=(N, 1))
    sig = {
        'croll': amp * np.sin(2 * np.pi * t / 4 + ph),
        'crate': np.where(rng.random((N, 1)) < 0.5, np.nan, amp * 2 * np.pi / 4 * np.cos(2 * np.pi * t / 4 + ph)),
        'broll': -0.8 * amp * np.sin(2 * np.pi * t / 4 + ph - 0.6),
        'lrate': np.where((t > 1.0) & (t < 2.0), 0.09, 0.0) * (rng.random((N, 1)) < 0.5),
        'hl': 1.0 + 0.3 * np.sin(2 * np.pi * t / 3 + ph),
        'hr': 1.0 - 0.3 * np.sin(2 * np.pi * t / 3 + ph),
    }
    # Faults per case at random ticks: NaN chassis roll, invalid boom, out-of-range heights.
    sig['croll'][rng.random((N, ticks)) < 0.03] = np.nan
    sig['bvalid'] = rng.random((N, ticks)) > 0.03
    sig['hr'][rng.random((N, ticks)) < 0.1] = np.nan
    return sig


def _feed(ctl: Controller, sig: dict, k: int, i: slice | int):
    t = k * DT
    if k % 5 == 0:  # 10 Hz chassis
        ctl.on_chassis(syn.chassis(t, roll=sig['croll'][i, k], roll_rate=sig['crate'][i, k]))
    ctl.on_boom(syn.boom(t, roll=sig['broll'][i, k], left_rate=sig['lrate'][i, k], roll_valid=sig['bvalid'][i, k]))
    if k % 2 == 0:
        h = np.stack([sig['hl'][i, k], np.full_like(sig['hl'][i, k], 1.0), np.full_like(sig['hl'][i, k], 1.0), sig['hr'][i, k]], axis=-1)
        ctl.on_heights(syn.heights(t, h))
    return ctl.step(t)


def test_batch_equals_one_by_one() -> None:
    rng = np.random.default_rng(7)
    params = _params(rng)
    ticks = 250
    sig = _signals(rng, ticks)
    batch = Controller(params)
    singles = [Controller(p) for p in params]
    fired = np.zeros(N, dtype=bool)
    for k in range(ticks):
        ob = _feed(batch, sig, k, slice(None))
        for i, c in enumerate(singles):
            o1 = _feed(c, sig, k, i)
            for name in ('current', 'damping_rate', 'mode', 'failsafe', 'terrain_severity', 'gate_open',
                         'chassis_rate_filtered', 'boom_rate_to_ground_filtered', 'duty_cycle',
                         'trigger_count', 'failsafe_count', 'messages_received', 'messages_rejected'):
                np.testing.assert_allclose(getattr(ob, name)[i], getattr(o1, name)[0], rtol=1e-12,
                                           atol=1e-15, err_msg=f'{name} case {i} tick {k}')
            assert ob.trigger[i] == o1.trigger[0]
            assert ob.failsafe_reason[i] == o1.failsafe_reason[0]
        fired |= ob.trigger_count > 0
    # The comparison means something only if cases actually triggered and failed safe.
    assert fired.sum() >= N // 2
    assert (ob.failsafe_count > 0).sum() >= N // 4


def test_batch_commands_shape() -> None:
    ctl = Controller([ControllerParams(), ControllerParams(style='5')])
    out = ctl.step(0.0)
    cmd = out.commands()
    assert cmd.currents.shape == (2, 4)
    assert out.command(1).currents.shape == (4,)


@pytest.mark.parametrize('value', [np.zeros(3), np.zeros((2, 1))])
def test_wrong_case_count_raises(value: np.ndarray) -> None:
    ctl = Controller([ControllerParams(), ControllerParams()])
    with pytest.raises(InputShapeError, match=r'ChassisSample.roll: shape .* expected \(\) or \(2,\)'):
        ctl.on_chassis(syn.chassis(0.0, roll=value))


def test_batch_needs_one_control_rate() -> None:
    with pytest.raises(ParameterError, match='control_rate must be the same for all cases'):
        Controller([ControllerParams(control_rate=50.0), ControllerParams(control_rate=100.0)])


def test_set_params_keeps_state_and_validates() -> None:
    ctl = Controller(ControllerParams(style='5', filter='lowlag'))
    for k in range(10):
        ctl.on_chassis(syn.chassis(k * DT, 0.0, 0.05))
        ctl.on_boom(syn.boom(k * DT, 0.0, 0.02))
        ctl.step(k * DT)
    ctl.set_params(ControllerParams(style='5', filter='lowlag', triggered_current=1.0))
    out = ctl.step(10 * DT)
    assert out.current[0] == pytest.approx(1.0) and out.chassis_rate_filtered[0] == pytest.approx(0.05)
    with pytest.raises(ParameterError, match='control_rate cannot change'):
        ctl.set_params(ControllerParams(control_rate=10.0))
    with pytest.raises(ParameterError, match='set_params needs 1 cases, got 2'):
        ctl.set_params([ControllerParams(), ControllerParams()])
