"""The reading sentences of the experiments, made from the numbers.

Every sentence of docs/results.md that states a comparison or a verdict comes from one of
these functions, so it cannot go stale when the model changes: the numbers go in, the verdict
word is chosen by a rule stated here, and tests/study/experiments/test_experiments_verdicts.py
feeds synthetic numbers both ways and checks that the sentence flips. The fixed text of
docs/experiments.md keeps only what does not depend on the runs (definitions, method, the
study's own figures).

Rules (thresholds):
- a trigger "acts as a stiff damper" when it fires at least STIFF_DUTY of the time and its
  StDev R2 is within SAME_R2 of constant 2 A; otherwise it is better or worse than 2 A by the
  sign of the difference (or "as good as" inside SAME_R2 at a lower duty);
- two settings "hardly differ" when their mean changes are within SAME_POINTS percentage
  points (or their StDevs within SAME_R2);
- a change between two currents is "significant" when the test the caller names says so
  (experiment 4 on terrain: a paired t-test over the seeds, p < 0.05, because a seed is the
  same terrain profile at every current); without that it is "no significant change"
  whatever its sign.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

STIFF_DUTY = 0.90
SAME_R2 = 0.03
SAME_POINTS = 2.0
SMALL_CHANGE = 0.05


def _pct(x: float) -> str:
    return 'n/a' if math.isnan(x) else f'{x * 100:+.0f} %'


def rel(new: float, base: float) -> float:
    return (new - base) / base if base and math.isfinite(base) and math.isfinite(new) else math.nan


def stiff_damper(who: str, duty: float, r2: float, r2_2a: float) -> str:
    """`who` fires `duty` (fraction) of the time; is it constant 2 A in effect?"""
    d = rel(r2, r2_2a)
    head = f'{who} fires {duty * 100:.0f} % of the time and its StDev R2 is '
    if math.isnan(d):
        return head + 'not comparable with constant 2 A.'
    if abs(d) <= SAME_R2:
        where = f'within {abs(d) * 100:.1f} % of constant 2 A'
        if duty >= STIFF_DUTY:
            return head + where + ': it acts as a stiff damper, not as a trigger.'
        return head + where + ' at a lower duty: as good as the stiff damper, with less damping.'
    side = 'below' if d < 0 else 'above'
    verdict = ('better than the stiff damper: the trigger adds something over constant 2 A'
               if d < 0 else 'worse than the stiff damper')
    return head + f'{abs(d) * 100:.1f} % {side} constant 2 A: {verdict}.'


def ramp_release(who: str, fast: tuple[float, float], slow: tuple[float, float]) -> str:
    """The field's ramp 0.1 s against ramp 0.5 s: (change vs 0 A, duty) each, fractions."""
    (cf, df), (cs, ds) = fast, slow
    head = (f'{who}: ramp 0.1 s {_pct(cf)} at {df * 100:.0f} % duty against ramp 0.5 s '
            f'{_pct(cs)} at {ds * 100:.0f} %')
    if abs(df - ds) * 100 < SAME_POINTS and abs(cf - cs) * 100 < SAME_POINTS:
        return head + ': the shorter ramp changes nothing (the trigger hardly ever lets go).'
    lets_go = 'lets go more' if df < ds else 'holds more'
    better = 'and cuts more' if cf < cs else 'but cuts less' if df < ds else 'and cuts less'
    return head + f': the shorter ramp {lets_go} {better}.'


def timings(who: str, cuts: Mapping[str, float], duty: tuple[float, float]) -> str:
    """Mean change vs constant (percent points) per timing and the duty range (fractions)."""
    best = min(cuts, key=lambda n: cuts[n])
    spread = max(cuts.values()) - min(cuts.values())
    span = (f'{duty[0] * 100:.0f}' if round(duty[0] * 100) == round(duty[1] * 100)
            else f'{duty[0] * 100:.0f}-{duty[1] * 100:.0f}')
    head = f'{who}: the trigger fires {span} % of the time over the grid'
    if spread < SAME_POINTS:
        return head + (f', and the timings hardly differ (mean changes within {spread:.1f} '
                       'points): no timing is better.')
    return head + (f', and the timing matters: {best} is best by the mean change '
                   f'({cuts[best]:+.0f} %, {spread:.0f} points between the timings)'
                   + (', though still above constant 0 A on average.' if cuts[best] > 0
                      else ', below constant 0 A on average.'))


def raised_lowered(who: str, raised: Sequence[str], lowered: Sequence[str], what: str) -> str:
    """Where `what` raises and lowers the error against constant 0 A."""
    r = ', '.join(raised) or 'none'
    lo = ', '.join(lowered) or 'none'
    return f'{who}: {what} raises the error against constant 0 A on {r}; lowers it on {lo}.'


def stiffer_word(base: float, stiff: float, separated: bool) -> str:
    """'worse', 'better' or 'no significant change' for 0 A -> the stiffest current."""
    d = rel(stiff, base)
    if math.isnan(d) or not separated:
        return 'no significant change'
    return 'worse' if d > 0 else 'better'


def stiffer(where: str, base: float, stiff: float, separated: bool,
            field_says_worse: bool = True, test: str = '') -> str:
    """0 A -> the stiffest current on `where`: better, worse or no significant change, and
    whether that agrees with the field (stiffer damping made height error worse). `test`
    names the test behind `separated` and its result, e.g. 'paired t-test over 5 seeds,
    p = 0.01; higher in 4 of 5'."""
    word = stiffer_word(base, stiff, separated)
    head = f'{where}: 0 -> 2 A changes StDev R2 by {_pct(rel(stiff, base))}' + (
        f' ({test})' if test else '')
    if word == 'no significant change':
        return head + (': no significant change'
                       + ('; the field found it worse.' if field_says_worse else '.'))
    if word == 'worse':
        return head + (': stiffer damping made the height error worse'
                       + (', as in the field.' if field_says_worse else '.'))
    return head + (': stiffer damping made the height error better'
                   + (', the opposite of the field (worse).' if field_says_worse else '.'))


def terrain_tally(words: Mapping[str, str]) -> str:
    """One verdict over the terrain classes from their stiffer_word()s."""
    worse = [t for t, w in words.items() if w == 'worse']
    better = [t for t, w in words.items() if w == 'better']
    n = len(words)
    head = (f'Stiffer constant damping (0 -> 2 A) made the measured height error worse on '
            f'{len(worse)} and better on {len(better)} of the {n} terrain classes (the rest: no '
            'significant change)')
    if len(worse) == n:
        return head + ': the model agrees with the field (worse).'
    if len(better) == n:
        return head + ': the model contradicts the field (worse) on every class.'
    if not worse:
        return head + ': the model does not show the field\'s finding (worse) on any class.'
    return head + ': the model agrees with the field (worse) only on ' + ', '.join(worse) + '.'


def wing_current_shape(model: Mapping[float, float], field: Mapping[float, float]) -> str:
    """Constant current on the wing raise, model vs the study's machine (StDev R2 by current):
    the share of the 0 A -> best gain reached by 0.25 A, and whether 2 A is worse than 1 A."""
    def shape(v: Mapping[float, float]) -> tuple[float, float, float]:
        best = min(v.values())
        gain = v[0.0] - best
        share = (v[0.0] - v[0.25]) / gain if gain > 0 else math.nan
        return share, rel(v[2.0], v[1.0]), min(v, key=lambda c: v[c])

    ms, m21, mbest = shape(model)
    fs, f21, fbest = shape(field)
    early = 'most' if ms > 0.5 else 'less than half'
    agree_early = (ms > 0.5) == (fs > 0.5)
    tail = ('2 A is worse than 1 A' if m21 > SAME_R2 else '2 A is better than 1 A'
            if m21 < -SAME_R2 else '2 A and 1 A are within 3 %')
    ftail = 'worse' if f21 > SAME_R2 else 'better' if f21 < -SAME_R2 else 'within 3 %'
    agree_tail = (m21 > SAME_R2) == (f21 > SAME_R2)
    return (f'Wing raise, constant current: the model reaches {ms * 100:.0f} % of its gain '
            f'(0 A to its lowest StDev R2, at {mbest:g} A) by 0.25 A, {early} of it '
            f'(the machine: {fs * 100:.0f} %, lowest at {fbest:g} A), '
            + ('as on the machine' if agree_early else 'unlike the machine')
            + f'; {tail} ({_pct(m21)}; the machine: {ftail}, {_pct(f21)}), '
            + ('as on the machine.' if agree_tail else 'unlike the machine.'))


def boom_rate_vs_field(where: str, model_deg_s: float, field_deg_s: float) -> str:
    ratio = model_deg_s / field_deg_s if field_deg_s else math.nan
    verdict = ('close to the field (within 30 %)' if abs(ratio - 1) <= 0.3 else
               f'{ratio:.1f}x the field' if ratio > 1 else f'{ratio:.2f}x the field, below it')
    return (f'{where}: StDev boom roll rate relative to the chassis at 0 A {model_deg_s:.2f} '
            f'deg/s against the field\'s {field_deg_s:.2f} deg/s: {verdict}.')


def ramp_reading(last: Mapping[str, tuple[float, float]], std_change: Mapping[str, float],
                 later_peaks: Mapping[str, float]) -> str:
    """Style 5 (field) vs constant on the ramp, per machine: last excursion (constant, style 5)
    [s], change of the whole-run StDev of the boom angle to ground, mean change of the abs
    peaks after the largest one."""
    parts = []
    for m, (c, s) in last.items():
        if math.isnan(c) or math.isnan(s):
            ends = 'the last excursion cannot be compared'
        elif abs(s - c) < 0.3:
            ends = f'it ends the oscillation at about the same time ({s:.1f} s vs {c:.1f} s)'
        else:
            ends = (f'it ends the oscillation {"sooner" if s < c else "later"} ({s:.1f} s vs '
                    f'{c:.1f} s)')
        lp = later_peaks.get(m, math.nan)
        peaks = ('no later peaks to compare' if math.isnan(lp) else
                 f'the peaks after the largest change by {_pct(lp)} on average')
        sd = std_change[m]
        std = (f'the whole-run StDev hardly moves ({_pct(sd)})' if abs(sd) < SMALL_CHANGE else
               f'the whole-run StDev {"drops" if sd < 0 else "rises"} by {abs(sd) * 100:.0f} %')
        parts.append(f'{m}: {ends}, {peaks}, {std}.')
    return 'Style 5 (field) vs constant 0 A: ' + ' '.join(parts)


def skyhook_lag(change_gps: float, change_imu: float) -> str:
    d = (change_gps - change_imu) * 100
    head = (f'On sine_3.5deg_4s skyhook changes StDev R2 by {_pct(change_gps)} on the GPS and '
            f'{_pct(change_imu)} on the IMU')
    if abs(d) < SAME_POINTS:
        return head + ': the GPS chain\'s lag makes no difference here.'
    return head + (f': {abs(d):.0f} points apart; the machines differ only in the chassis '
                   'sensor, so that is the GPS chain\'s lag acting on the law.')


def wing_trigger(cut_top: float, share88: float) -> str:
    """The wing trigger's StDev R2 cut at the MR set's maximum (percent) and the share of it
    reached by 88 kN*s/m (percent), against the study's "more than half, most by 88"."""
    if cut_top > 50:
        verdict = ('Agrees: the cut is more than half even though the 123 kN*s/m maximum of the '
                   'MR set stops short of the study\'s 175 kN*s/m.')
    elif cut_top > 45:
        verdict = (f'About half ({cut_top:.0f} %), not more than half: close to the study, and '
                   'the highest rate here is the MR set\'s 123 kN*s/m maximum, not the study\'s '
                   '175 kN*s/m ideal damper, which would cut further.')
    else:
        verdict = (f'Does not agree: {cut_top:.0f} % against the study\'s more than half (at the '
                   '123 kN*s/m maximum instead of 175 kN*s/m).')
    verdict += (f' Diminishing returns above 88 kN*s/m are reproduced ({share88:.0f} % of the '
                'cut is reached there).' if share88 > 75 else
                f' The gain above 88 kN*s/m is not small here ({share88:.0f} % of the cut is '
                'reached at 88): the model\'s boom still profits from damping beyond it.')
    return verdict
