"""The study's central closed-loop findings on the simulator (issue 4), and how far they hold.

StDev R2 on the sinusoid is taken from the model's exact R2 height (RunSeries.truth_heights),
as the study's 2D model measured it: at constant 0 A the boom swings the R2 sensor out of its
0.25-2.5 m range for about a third of the samples, and the StDev of the in-range samples alone
hides most of the error of the case it is compared against (docs/model.md, sine investigation).
"""
from __future__ import annotations

import numpy as np
import pytest

from boom_roll_common.damper import current_to_rate, rate_to_current
from boom_roll_controller.params import ControllerParams as P
from boom_roll_sim.batch import Case, run_batch
from boom_roll_sim.machine import load_machine
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.simulation import Simulation

SINE = 'sine_3.5deg_4s'
STYLES = ('2', '3', '4', '5', '6')
HOLD_RAMPS = ((0.5, 0.5), (0.5, 0.1))  # the study's comparison; the field's chassis trigger
GPS, IMU = '30m', '30m_imu'  # the test machine (10 Hz GPS), the study's recommended 100 Hz IMU


def _true_std_r2(result) -> float:
    s = result.series
    i = s.height_names.index('R2')
    t0, t1 = result.window
    w = (s.truth_t >= t0) & (s.truth_t <= t1)
    return float(np.std(s.truth_heights[w, i], ddof=1))


@pytest.fixture(scope='module')
def sine_results():
    """{(machine, case): (exact StDev R2 m, trigger duty)}; case 'constant', 'constant_2A' or
    (style, hold, ramp); 123 kN*s/m (2.0 A) triggered, 5 kN*s/m (0 A) default, ma5 filter."""
    keys, cases = [], []
    for m in (GPS, IMU):
        keys += [(m, 'constant'), (m, 'constant_2A')]
        cases += [Case(SINE, P(), machine=m), Case(SINE, P(default_current=2.0), machine=m)]
        for hold, ramp in HOLD_RAMPS:
            for s in STYLES:
                keys.append((m, (s, hold, ramp)))
                cases.append(Case(SINE, P(style=s, triggered_current=2.0, hold_time=hold,
                                          ramp_time=ramp), machine=m))
    res = run_batch(cases, truth=True)
    return {k: (_true_std_r2(r), r.metrics['trigger_duty_cycle']) for k, r in zip(keys, res)}


def _styles(results, machine, hold, ramp):
    return {s: results[(machine, (s, hold, ramp))][0] for s in STYLES}


def test_wing_trigger_2A_cuts_wing_raise_r2_by_40_percent():
    res = run_batch([Case('wing_raise', P()),
                     Case('wing_raise', P(style='wing', wing_triggered_current=1.0)),
                     Case('wing_raise', P(style='wing', wing_triggered_current=2.0))])
    r0, r1, r2 = (r.metrics['std_r2_height_m'] for r in res)
    assert r2 <= 0.6 * r0
    assert r2 < r1 < r0  # more triggered damping, less R2 error in the raise


def test_style5_at_the_study_hold_is_a_stiff_damper_on_both_machines(sine_results):
    # On the identified plant (MR yield force, stick-slip suspension friction, wing flex:
    # docs/model.md) the boom rolls faster to ground than the chassis nearly all the time on
    # this sine, with the 10 Hz GPS and with the 100 Hz IMU alike: style 5 holds the triggered
    # rate ~98 % of the time and gives what constant 2 A gives (-37 %). The previous, linear
    # model had the study's simulation result (style 5 -44 %, best of 2-6 with the IMU); the
    # field found the trigger rarely helped: docs/results.md says which finding holds where.
    for machine in (GPS, IMU):
        c0, c2 = sine_results[(machine, 'constant')][0], sine_results[(machine, 'constant_2A')][0]
        assert c2 <= 0.7 * c0, (machine, c0, c2)
        for hold, ramp in HOLD_RAMPS:
            r = _styles(sine_results, machine, hold, ramp)
            duty = sine_results[(machine, ('5', hold, ramp))][1]
            assert r['5'] <= 0.65 * c0, (machine, hold, ramp, r)
            assert abs(r['5'] / c2 - 1.0) < 0.03, (machine, hold, ramp, c2, r)
            assert duty > 0.9, (machine, hold, ramp, duty)


def test_style2_fires_least_and_helps_least(sine_results):
    # Style 2 (chassis roll reverses) fires at the reversals only: the lowest duty and the
    # highest StDev R2 of the trigger styles, on both machines and both hold/ramp settings.
    for machine in (GPS, IMU):
        for hold, ramp in HOLD_RAMPS:
            r = _styles(sine_results, machine, hold, ramp)
            duties = {s: sine_results[(machine, (s, hold, ramp))][1] for s in STYLES}
            assert all(r['2'] > r[s] for s in STYLES if s != '2'), (machine, hold, ramp, r)
            assert all(duties['2'] < duties[s] for s in STYLES if s != '2'), (machine, hold, ramp, duties)


def _exact_signal_run(styles: tuple[str, ...], hold: float, ramp: float) -> dict[str, tuple[float, float]]:
    """Test-only closed loop: the study's trigger events from the plant's exact rates (no
    sensor, latency or filter), the study's state machine, 50 Hz. Returns per style
    (StDev of the exact R2 height over 30 s, share of ticks above the default rate)."""
    m = load_machine('30m')
    n = len(styles)
    sim = Simulation(m, load_scenario(SINE, m), n_cases=n)
    lo, hi = current_to_rate(0.0), current_to_rate(2.0)
    r2 = m.sensor_names.index('R2')
    t_off = np.full(n, -np.inf)
    current = np.zeros(n)
    heights, raised = [], []
    for k in range(1, 1501):
        t = k * 0.02
        sim.advance(round(t, 9), current)
        tr = sim.truth()
        cr, bg = np.asarray(tr.chassis_roll_rate), np.asarray(tr.boom_rate_to_ground)
        ca, ba = np.asarray(tr.chassis_roll), np.asarray(tr.boom_angle_to_ground)
        event = np.array([{'5': abs(bg[i]) > abs(cr[i]), '4': abs(ba[i]) > abs(ca[i])}.get(s, False)
                          for i, s in enumerate(styles)])
        t_off = np.where(event, t, t_off)
        since = t - t_off
        rate = np.where(since <= hold, hi,
                        np.where(since <= hold + ramp, hi - (hi - lo) * (since - hold) / ramp, lo))
        rate = np.where([s == 'constant' for s in styles], lo, rate)
        rate = np.where([s == 'constant_2A' for s in styles], hi, rate)
        current = np.asarray(rate_to_current(rate), dtype=float)
        heights.append(np.asarray(tr.heights)[:, r2].copy())
        raised.append(rate > lo * 1.01)
    h, on = np.array(heights), np.array(raised)
    return {s: (float(np.std(h[:, i], ddof=1)), float(on[:, i].mean())) for i, s in enumerate(styles)}


def test_style5_mechanism_with_exact_signals():
    # What the study describes: style 5 brakes the boom while it rolls faster than the
    # chassis, then lets go so the chassis carries it back. On exact rates the mechanism is
    # there on the identified plant, but only without the hold: with hold 0 (ramp 0.1 s) it
    # releases half the time and beats the stiff damper; with the study's 0.5 s hold the
    # events overlap and it is the stiff damper.
    released = _exact_signal_run(('constant', 'constant_2A', '5'), hold=0.0, ramp=0.1)
    c0, c2, s5 = (released[k][0] for k in ('constant', 'constant_2A', '5'))
    assert s5 <= 0.55 * c0, released
    assert s5 < 0.85 * c2, released
    assert released['5'][1] < 0.6, released  # it releases: not a stiff damper
    held = _exact_signal_run(('constant_2A', '5'), hold=0.5, ramp=0.1)
    assert abs(held['5'][0] / held['constant_2A'][0] - 1.0) < 0.03, held
    assert held['5'][1] > 0.9, held
