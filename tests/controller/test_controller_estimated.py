"""Style 'estimated' (docs/controller2.md): the lag-compensating estimator on a scripted
sine, the fail-safe, batch == one-by-one, and the per-tick cost (printed, not asserted)."""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

from boom_roll_common.samples import BoomSample, ChassisSample, ChassisSource, DamperMode
from boom_roll_controller.core import Controller
from boom_roll_controller.params import ControllerParams, load_params_file

REPO = Path(__file__).resolve().parents[2]
A_C, A_B, F_HZ = 0.06, 0.03, 0.25  # chassis roll amplitude, boom-to-ground amplitude, rad, Hz
LAT = 0.1


def chassis(t: float) -> float:
    return A_C * math.sin(2 * math.pi * F_HZ * t)


def ground(t: float) -> float:  # the boom's angle to ground, lagging the chassis
    return A_B * math.sin(2 * math.pi * F_HZ * t - 1.0)


def _chassis_sample(stamp: float, roll: float, valid: bool = True) -> ChassisSample:
    return ChassisSample(stamp=stamp, roll=roll, roll_rate=math.nan, pitch=0.0, yaw_rate=0.0,
                         speed=0.0, source=ChassisSource.GPS, valid=valid)


def _boom_sample(stamp: float, roll: float, valid: bool = True) -> BoomSample:
    return BoomSample(stamp=stamp, roll=roll, roll_rate=math.nan, left_cylinder_extension=0.2,
                      right_cylinder_extension=0.2, left_cylinder_rate=math.nan,
                      right_cylinder_rate=math.nan, roll_valid=valid, cylinders_valid=True)


def run_script(params: ControllerParams, t_end: float = 20.0, gps_until: float = math.inf,
               noise: float = 0.0) -> list[tuple[float, object]]:
    """GPS 10 Hz (value LAT old), pot 100 Hz, ticks 50 Hz; returns (t, output) per tick."""
    rng = np.random.default_rng(0)
    ctl = Controller(params)
    outs = []
    for k in range(1, round(t_end * 100) + 1):
        t = round(k * 0.01, 9)
        ctl.on_boom(_boom_sample(t, ground(t) - chassis(t) + noise / 3 * rng.standard_normal()))
        if k % 10 == 0 and t <= gps_until:
            ctl.on_chassis(_chassis_sample(t, chassis(t - LAT) + noise * rng.standard_normal()))
        if k % 2 == 0:
            outs.append((t, ctl.step(t)))
    return outs


def _lag_and_rms(t: np.ndarray, est: np.ndarray, true_fn) -> tuple[float, float]:
    best = (0.0, math.inf)
    for lag in np.arange(-0.1, 1.0, 0.02):
        e = float(np.sqrt(np.mean((est - np.array([true_fn(x - lag) for x in t])) ** 2)))
        if e < best[1]:
            best = (float(lag), e)
    rms0 = float(np.sqrt(np.mean((est - np.array([true_fn(x) for x in t])) ** 2)))
    return best[0], rms0


def test_estimator_removes_most_of_the_gps_lag_on_a_sine() -> None:
    outs = run_script(ControllerParams(style='estimated'), noise=3e-4)
    t = np.array([x for x, _ in outs])
    keep = t > 5.0
    w = 2 * math.pi * F_HZ
    c_rate = np.array([o.est_chassis_rate[0] for _, o in outs])[keep]
    g_rate = np.array([o.est_boom_rate_to_ground[0] for _, o in outs])[keep]
    c_ang = np.array([o.est_chassis_roll[0] for _, o in outs])[keep]
    ma5 = np.array([o.chassis_rate_filtered[0] for _, o in outs])[keep]
    tk = t[keep]
    lag, rms = _lag_and_rms(tk, c_rate, lambda x: A_C * w * math.cos(w * x))
    lag_ma5, rms_ma5 = _lag_and_rms(tk, ma5, lambda x: A_C * w * math.cos(w * x))
    print(f'chassis rate: lag {lag:.2f} s, RMS {rms:.4f} rad/s of amplitude {A_C * w:.4f}; '
          f'ma5: lag {lag_ma5:.2f} s, RMS {rms_ma5:.4f}')
    assert abs(lag) <= 0.06 and rms < 0.2 * A_C * w, (lag, rms)
    assert lag_ma5 > 0.45 and rms_ma5 > 3 * rms  # the study's chain: about 0.58 s late
    lag_g, rms_g = _lag_and_rms(tk, g_rate, lambda x: A_B * w * math.cos(w * x - 1.0))
    print(f'boom rate to ground: lag {lag_g:.2f} s, RMS {rms_g:.4f} of {A_B * w:.4f}')
    assert abs(lag_g) <= 0.06 and rms_g < 0.5 * A_B * w, (lag_g, rms_g)  # the GPS noise, differentiated
    lag_a, rms_a = _lag_and_rms(tk, c_ang, chassis)
    print(f'chassis roll: lag {lag_a:.2f} s, RMS {rms_a:.5f} of {A_C}')
    assert abs(lag_a) <= 0.02 and rms_a < 0.05 * A_C, (lag_a, rms_a)


def test_other_styles_publish_no_estimates() -> None:
    ctl = Controller([ControllerParams(style='5'), ControllerParams(style='estimated')])
    out = ctl.step(0.0)
    assert np.isnan(out.est_chassis_roll).all()
    assert Controller(ControllerParams(style='5')).step(0.0).est_chassis_roll is None


@pytest.mark.parametrize('what', ['gps', 'pot'])
def test_estimated_falls_back_to_passive_on_stale_or_invalid_input(what: str) -> None:
    # the terrain gate off: the scripted sine is a forced roll, where the gate keeps it passive
    p = load_params_file(REPO / 'config' / 'controller_estimated.yaml').replace(
        estimated_gate_angle=0.0, estimated_terrain_ratio=0.0)
    ctl = Controller(p)
    raised = False
    for k in range(1, 1001):
        t = round(k * 0.01, 9)
        bad = t > 8.0
        ctl.on_boom(_boom_sample(t, ground(t) - chassis(t), valid=not (bad and what == 'pot')))
        if k % 10 == 0 and not (bad and what == 'gps'):
            ctl.on_chassis(_chassis_sample(t, chassis(t - LAT)))
        if k % 2 == 0:
            out = ctl.step(t)
            if t < 8.0:
                raised |= out.mode[0] == int(DamperMode.TRIGGERED)
            elif t > 8.0 + (0.31 if what == 'gps' else 0.0):
                assert out.mode[0] == int(DamperMode.FAILSAFE), t
                assert out.current[0] == 0.0
                assert out.failsafe_reason[0]
                # the mode term's low-pass restarts: nothing of before the fault survives it
                lf = ctl.state.laws['estimated'].lf
                assert lf is not None and not lf.any()
    assert raised  # the law did act before the fault


def test_batch_equals_one_by_one() -> None:
    ps = [ControllerParams(style='estimated'),
          ControllerParams(style='estimated', skyhook_mode='onoff', estimator_track='chassis'),
          ControllerParams(style='5'),
          load_params_file(REPO / 'config' / 'controller_estimated.yaml'),
          load_params_file(REPO / 'config' / 'controller_estimated.yaml').replace(
              estimated_mode_gain=30e3, estimated_mode_cutoff=1.5, skyhook_gain=60e3)]
    batch = Controller(ps)
    singles = [Controller(p) for p in ps]
    for k in range(1, 801):
        t = round(k * 0.01, 9)
        b = _boom_sample(t, ground(t) - chassis(t))
        c = _chassis_sample(t, chassis(t - LAT))
        for ctl in [batch, *singles]:
            ctl.on_boom(b)
            if k % 10 == 0:
                ctl.on_chassis(c)
        if k % 2 == 0:
            ob = batch.step(t)
            for i, ctl in enumerate(singles):
                o = ctl.step(t)
                assert o.current[0] == pytest.approx(ob.current[i], abs=1e-12)
                assert o.mode[0] == ob.mode[i]
                if ps[i].style == 'estimated':
                    assert o.est_boom_rate_to_ground[0] == pytest.approx(
                        ob.est_boom_rate_to_ground[i], abs=1e-12, nan_ok=True)


def _mode_run(f_hz: float, t_end: float = 40.0, **changes: float) -> tuple[float, list[tuple]]:
    """The mode term alone on a scripted boom: angle to ground A_B sin(2 pi f t), the chassis
    still; returns (duty, per tick (t, low-passed rate, pot relative rate, current, mode))."""
    p = ControllerParams(style='estimated', skyhook_gain=0.0, estimated_mode_gain=90e3,
                         estimated_mode_cutoff=0.6, estimated_mode_max_current=1.0,
                         estimated_force_law=True).replace(**changes)
    ctl = Controller(p)
    w = 2 * math.pi * f_hz
    rows = []
    for k in range(1, round(t_end * 100) + 1):
        t = round(k * 0.01, 9)
        ctl.on_boom(_boom_sample(t, A_B * math.sin(w * t)))
        if k % 10 == 0:
            ctl.on_chassis(_chassis_sample(t, 0.0))
        if k % 2 == 0:
            out = ctl.step(t)
            lf = ctl.state.laws['estimated'].lf
            assert lf is not None
            rows.append((t, float(lf[1, 0]), A_B * w * math.cos(w * t), float(out.current[0]),
                         int(out.mode[0])))
    late = [r for r in rows if r[0] > 10.0]
    return float(np.mean([r[3] > 0.0 for r in late])), late


def test_mode_term_pushes_only_where_the_relative_motion_lets_it() -> None:
    duty, rows = _mode_run(0.15)
    # with the chassis still, the relative motion is the motion to ground: the law pushes all
    # the time but where the low-pass lag (2 atan(0.15 / 0.6) = 28 deg, 16 % of a period)
    # puts its rate on the other side of a reversal
    lag_share = 2 * 2 * math.atan(0.15 / 0.6) / (2 * math.pi)
    assert 1.0 - lag_share - 0.08 < duty < 1.0 - lag_share + 0.03, duty
    for t, v, wb, cur, mode in rows:
        if cur > 0.0:
            # the damper resists the relative motion: it brakes the boom's motion to ground
            # only when both go the same way (here the chassis is still: they are one motion)
            # (the pot tracker's rate lags the true one by a sample near a reversal)
            assert v * wb > 0.0 or abs(wb) < 0.05 * A_B * 2 * math.pi * 0.15, t
            assert mode == int(DamperMode.TRIGGERED)
            assert cur <= 1.0 + 1e-9  # estimated_mode_max_current
    assert max(r[3] for r in rows) > 0.5  # and it does reach the larger currents


def _jiggle(p: ControllerParams, a: float = 0.01, f_hz: float = 1.7) -> float:
    """Duty on a still boom under a chassis rolling at its 1.7 Hz mode (the terrain's broadband
    part): the pot reads minus the chassis roll, the GPS the chassis roll, late and noisy."""
    rng = np.random.default_rng(1)
    ctl = Controller(p)
    w = 2 * math.pi * f_hz
    raised = []
    for k in range(1, 3001):
        t = round(k * 0.01, 9)
        ctl.on_boom(_boom_sample(t, -a * math.sin(w * t) + 1e-4 * rng.standard_normal()))
        if k % 10 == 0:
            ctl.on_chassis(_chassis_sample(t, a * math.sin(w * (t - LAT)) + 3e-4 * rng.standard_normal()))
        if k % 2 == 0:
            out = ctl.step(t)
            if t > 10.0:
                raised.append(out.current[0] > 0.0)
    return float(np.mean(raised))


def test_mode_term_leaves_a_still_boom_alone_under_a_rolling_chassis() -> None:
    mode = ControllerParams(style='estimated', skyhook_gain=0.0, estimated_mode_gain=90e3,
                            estimated_mode_cutoff=0.6, estimated_mode_max_current=1.0,
                            estimated_force_law=True)
    end_stop = ControllerParams(style='estimated', skyhook_gain=60e3, estimated_force_law=True)
    # damping here would only drag the isolated boom along with the chassis (docs/controller2.md)
    assert _jiggle(mode) < 0.02
    # the unfiltered estimate's 1-2 Hz error makes the ungated end-stop law act on it
    assert _jiggle(end_stop) > 0.2


def test_mode_term_off_is_the_end_stop_law() -> None:
    p = load_params_file(REPO / 'config' / 'controller_estimated.yaml').replace(
        skyhook_gain=60e3, estimated_terrain_ratio=0.0)
    off = dict(estimated_mode_gain=0.0, estimated_mode_damping_ratio=0.0)  # the preset's gain is the ratio's
    a = run_script(p.replace(**off))
    b = run_script(p.replace(**off, estimated_mode_cutoff=3.0, estimated_mode_cutoff_ratio=0.0,
                             estimated_mode_filter='lowpass', estimated_mode_max_current=0.2))
    c = run_script(p)
    assert [o.current[0] for _, o in a] == [o.current[0] for _, o in b]
    assert [o.current[0] for _, o in a] != [o.current[0] for _, o in c]


@pytest.mark.parametrize(('name', 'value'), [('estimated_mode_cutoff', 0.0),
                                             ('estimated_mode_cutoff', 6.0),
                                             ('estimated_mode_gain', -1.0),
                                             ('estimated_mode_max_current', 2.5)])
def test_mode_parameters_are_range_checked(name: str, value: float) -> None:
    from boom_roll_controller.errors import ParameterError
    with pytest.raises(ParameterError, match=name):
        ControllerParams(style='estimated', **{name: value})


def test_per_tick_cost_is_reported() -> None:
    """Benchmark number (printed with -s), no timed assertion."""
    for n in (1, 1000):
        ctl = Controller([ControllerParams(style='estimated')] * n)
        t0 = time.perf_counter()
        ticks = 200
        for k in range(1, ticks * 2 + 1):
            t = round(k * 0.01, 9)
            ctl.on_boom(_boom_sample(t, ground(t) - chassis(t)))
            if k % 10 == 0:
                ctl.on_chassis(_chassis_sample(t, chassis(t - LAT)))
            if k % 2 == 0:
                ctl.step(t)
        dt = (time.perf_counter() - t0) / ticks
        print(f"style 'estimated', {n} case(s): {dt * 1e3:.3f} ms per tick incl. 2 pot + 0.2 GPS samples")
