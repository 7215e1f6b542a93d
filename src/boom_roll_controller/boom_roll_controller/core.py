"""The controller core: samples in, one damper command per control tick out.

Vectorised over cases: Controller(params) runs one case (the node), Controller([p0, p1, ...])
runs a batch (the batch simulator) with the same code; every per-case quantity is an array
(n_cases,). Time is an argument: sample stamps and `now` are float seconds; the core never
reads a clock. Samples are filtered as they arrive (at the sensor rate); triggers, fail-safe
and the state machines run at `step(now)`, which uses every sample passed in before it.
Everything a tick changes is one `TickState` value: `step` computes the next one and keeps it,
`peek` computes the same from the current one and drops it.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from boom_roll_common.damper import CURRENT_MAX_A, CURRENT_MIN_A, current_to_rate, rate_to_current
from boom_roll_common.samples import BoomSample, ChassisSample, DamperCommandSample, DamperMode, HeightsSample

from . import triggers as tr
from .errors import InputShapeError, ParameterError
from .estimator import RollEstimator
from .filters import FILTER_SPECS, AngleRateFilter, History, RollingStd, WindowState
from .inputs import (
    BOOM_RATE_MAX,
    BOOM_ROLL_MAX,
    CHASSIS_RATE_MAX,
    CHASSIS_ROLL_MAX,
    CYLINDER_EXTENSION_RANGE,
    CYLINDER_RATE_MAX,
    HEIGHT_RANGE,
    Health,
    Input,
    reason_key,
    reason_texts,
)
from .params import STYLES, ControllerParams
from .pendulum_estimator import estimator_for
from .state_machine import MachineState, TriggerStateMachine

F = npt.NDArray[np.float64]
B = npt.NDArray[np.bool_]
Ints = npt.NDArray[np.int64]

STYLE_INDEX = {name: i for i, name in enumerate(STYLES)}  # constant 0, wing 1, '2'..'6', skyhook 7, estimated 8
_S_SKYHOOK, _S6 = STYLE_INDEX['skyhook'], STYLE_INDEX['6']
_S_EST = STYLE_INDEX['estimated']
# Trigger names as in DamperCommand.trigger; index = style index, plus 'wing' for the wing.
TRIGGER_NAMES = np.array(['', 'wing', 'style2', 'style3', 'style4', 'style5', 'style6', 'skyhook',
                          'estimated'], dtype=object)
_TRIG_WING = 1
# Plain ints in the hot path: Enum attribute access costs more than the numpy work on one case.
_OK = int(Health.OK)
_M_DEFAULT, _M_TRIGGERED, _M_FAILSAFE = (int(DamperMode.DEFAULT), int(DamperMode.TRIGGERED),
                                        int(DamperMode.FAILSAFE))
_STALE, _NO_SAMPLE, _AHEAD = int(Health.STALE), int(Health.NO_SAMPLE), int(Health.AHEAD)
_FLAGGED, _NOT_FINITE, _OUT_OF_RANGE = int(Health.FLAGGED), int(Health.NOT_FINITE), int(Health.OUT_OF_RANGE)
_BACKWARDS, _BAD_SHAPE, _MISSING_SENSOR = (int(Health.BACKWARDS), int(Health.BAD_SHAPE),
                                          int(Health.MISSING_SENSOR))
_CH, _BR, _CY, _HE = int(Input.CHASSIS), int(Input.BOOM_ROLL), int(Input.CYLINDERS), int(Input.HEIGHTS)
_CH_ONLY, _BOOM_INPUTS, _HE_ONLY = (_CH,), (_BR, _CY), (_HE,)


@dataclass(frozen=True)
class ControlOutput:
    """One control tick, arrays (n_cases,). Currents in A (per damper, finite, in [0, 2]),
    rates N*s/m, angular rates rad/s."""

    stamp: float
    current: F
    damping_rate: F
    mode: Ints  # DamperMode values
    failsafe: B
    terrain_severity: F
    gate_open: B
    chassis_rate_filtered: F
    boom_rate_to_ground_filtered: F
    duty_cycle: F
    trigger: tuple[str, ...]
    failsafe_reason: tuple[str, ...]
    trigger_count: Ints
    failsafe_count: Ints
    messages_received: Ints
    messages_rejected: Ints
    # The estimator's values (style 'estimated'; NaN for the cases of other styles and where it
    # has no data yet): rad, rad/s, at the tick
    est_chassis_roll: F | None = None
    est_chassis_rate: F | None = None
    est_boom_angle_to_ground: F | None = None
    est_boom_rate_to_ground: F | None = None
    # Style 'estimated': the mode term may act now (its estimate usable, its terrain gate open
    # or off, its gain on); False for the other styles. What an operator reads in a bag to
    # tell "the gate held it passive" from "the damper's motion did not let it push".
    est_mode_gate_open: B | None = None

    @property
    def n_cases(self) -> int:
        return int(self.current.shape[0])

    def command(self, i: int = 0) -> DamperCommandSample:
        """The damper command of case `i`: the same current on all four dampers."""
        return DamperCommandSample(
            stamp=self.stamp, currents=np.full(4, float(self.current[i])),
            damping_rate=float(self.damping_rate[i]), mode=DamperMode(int(self.mode[i])),
            trigger=self.trigger[i])

    def commands(self) -> DamperCommandSample:
        """All cases' commands as one batch sample: currents (n_cases, 4)."""
        return DamperCommandSample(
            stamp=self.stamp, currents=np.repeat(self.current[:, None], 4, axis=1),
            damping_rate=self.damping_rate.copy(), mode=self.mode.copy(), trigger=self.trigger)


_N_INPUTS = len(Input)


class Arrival(NamedTuple):
    """Arrival bookkeeping of every input: what the samples leave for the tick, and what a tick
    changes of it (AHEAD, and a clock that went back). Tuples in `Input` order, so a sample
    replaces its own input's arrays and copies nothing else."""

    last_stamp: tuple[float, ...]  # s, last stamp seen (all cases sample at the same instants)
    last_good: tuple[F, ...]  # per input (n,), s, stamp of the last valid sample, -inf = none
    code: tuple[Ints, ...]  # per input (n,), Health of the latest sample


class TickState(NamedTuple):
    """Everything a control tick reads and changes, as one value (arrays (n_cases,) unless
    noted). Never changed in place: `Controller.step` replaces it with the state its tick
    computed, `peek` computes the same and drops it; the sample methods replace `arrival`.
    The filters are not in it: only samples move them, a tick reads them."""

    arrival: Arrival
    ticks: int
    last_now: float  # s, `now` of the last tick
    last_dir: npt.NDArray[np.int8]  # style 2: the last chassis direction outside the deadband
    chassis: MachineState
    wing: MachineState
    severity: WindowState
    prev_mode: Ints  # DamperMode of the last tick
    prev_failsafe: B
    raised_ticks: Ints  # ticks above the default rate (duty cycle)
    trigger_count: Ints  # ticks that went to triggered from default or fail-safe
    failsafe_count: Ints  # ticks that entered fail-safe
    est_rate: F | None = None  # style 'estimated': the smoothed damping rate of the last tick
    est_lf: F | None = None  # style 'estimated': (2, n) the mode term's filter (low- or band-pass)
    est_gate: F | None = None  # style 'estimated': (11, n) the terrain gate's filters and powers


def _health(a: Arrival, now: float, stale_timeout: F) -> tuple[Ints, Ints | None]:
    """Health of every input at `now` (n_inputs, n), and the arrival codes with AHEAD marked
    if a tick finds a sample ahead (else None)."""
    last_good = np.stack(a.last_good)
    age = now - last_good
    code = np.stack(a.code)
    ok = code == _OK
    # A stamp far ahead of the clock would look fresh until the clock caught up, hiding a
    # dead sensor: invalid, and it stays so until a new sample replaces it.
    ahead = ok & (-age > stale_timeout)
    ahead_code = None
    if ahead.any():
        code = ahead_code = np.where(ahead, _AHEAD, code)
        ok = ok & ~ahead
    stale = ok & (age > stale_timeout)  # also true while never received (-inf)
    if not stale.any():
        return code, ahead_code
    never = np.isneginf(last_good)
    return np.where(stale, np.where(never, _NO_SAMPLE, _STALE), code), ahead_code


# The terrain gate's bands as resonators (centre sqrt(f1 f2), k = (f2 - f1) / centre): 1-3 Hz
# around the chassis' roll mode (1.7 Hz), 0.1-0.7 Hz the boom's band (pendulum mode and the
# forced motion the mode term would damp).
_GATE_HI_HZ, _GATE_HI_K = math.sqrt(1.0 * 3.0), 2.0 / math.sqrt(3.0)
_GATE_LO_HZ, _GATE_LO_K = math.sqrt(0.1 * 0.7), 0.6 / math.sqrt(0.07)
_GATE_F = np.array([[_GATE_HI_HZ], [_GATE_LO_HZ], [_GATE_LO_HZ]])
_GATE_K = np.array([[_GATE_HI_K], [_GATE_LO_K], [_GATE_LO_K]])


def _resonator(state: F, x: F, f_dt: F | float, k: F | float) -> tuple[F, F]:
    """One step of a second-order band-pass, H(s) = k w0 s / (s^2 + k w0 s + w0^2) (k = 1/Q):
    unit gain and zero phase at w0, -20 dB/decade either side. Trapezoidal state-variable form
    (the integrators' states in `state` (2, ...)), pre-warped so that the discrete centre is w0
    exactly whatever the tick; f_dt = f0 * dt (0 holds the state). Returns (new state, output)."""
    g = np.tan(np.pi * np.minimum(f_dt, 0.45))  # below Nyquist: a slow tick cannot blow it up
    a1 = 1.0 / (1.0 + g * (g + k))
    a2 = g * a1
    ic1, ic2 = state
    v3 = x - ic2
    v1 = a1 * ic1 + a2 * v3
    v2 = ic2 + a2 * ic1 + g * a2 * v3
    return np.stack([2.0 * v1 - ic1, 2.0 * v2 - ic2]), k * v1


class Controller:
    """Triggered semi-active damping for one or many cases (see module docstring)."""

    # Set by set_params (the first call creates them, later calls update them).
    _params: tuple[ControllerParams, ...]
    _sm_chassis: TriggerStateMachine
    _sm_wing: TriggerStateMachine
    _severity: RollingStd

    def __init__(self, params: ControllerParams | Sequence[ControllerParams]) -> None:
        plist = [params] if isinstance(params, ControllerParams) else list(params)
        if not plist or not all(isinstance(p, ControllerParams) for p in plist):
            raise ParameterError('Controller needs a ControllerParams or a non-empty sequence of them')
        rates = {p.control_rate for p in plist}
        if len(rates) != 1:
            raise ParameterError(
                f'parameter control_rate must be the same for all cases of a batch, got {sorted(rates)}')
        self.n_cases = len(plist)
        n = self.n_cases
        self._rows = np.arange(n)
        # Sample-side state: only the on_* methods change it.
        self._period = [math.nan] * _N_INPUTS  # s, smoothed sample interval (lag matching)
        self._heights_map: dict[tuple[str, ...], tuple[Ints, Ints, B]] = {}
        self._left_err = np.full(n, np.nan)
        self._right_err = np.full(n, np.nan)
        self._chassis_measured = np.zeros(n, dtype=bool)
        self._boom_measured = np.zeros(n, dtype=bool)
        self._boom_hist = History(n, 256)
        self.messages_received = np.zeros(n, dtype=np.int64)
        self.messages_rejected = np.zeros(n, dtype=np.int64)
        self._filters_key: tuple[str, ...] = ()
        self._window_key: tuple[float, ...] = ()
        self._mode_key: tuple[str, ...] = ()
        self._est: RollEstimator | None = None
        self._chassis_last = np.zeros(n)  # rad, the latest valid chassis roll (terrain gate)
        self.set_params(plist)
        zi = np.zeros(n, dtype=np.int64)
        self._state = TickState(
            arrival=Arrival((-math.inf,) * _N_INPUTS, (np.full(n, -np.inf),) * _N_INPUTS,
                            (np.full(n, _NO_SAMPLE, dtype=np.int64),) * _N_INPUTS),
            ticks=0, last_now=-math.inf, last_dir=np.zeros(n, dtype=np.int8),
            chassis=self._sm_chassis.initial(), wing=self._sm_wing.initial(),
            severity=self._severity.initial(), prev_mode=np.full(n, _M_DEFAULT, dtype=np.int64),
            prev_failsafe=np.zeros(n, dtype=bool), raised_ticks=zi, trigger_count=zi, failsafe_count=zi)

    @property
    def state(self) -> TickState:
        """The tick state after the last step and the samples since (read it, never change it)."""
        return self._state

    # ----------------------------------------------------------------- parameters
    @property
    def params(self) -> tuple[ControllerParams, ...]:
        return self._params

    @property
    def control_period(self) -> float:
        """s, 1 / control_rate."""
        return self._params[0].control_period

    def set_params(self, params: ControllerParams | Sequence[ControllerParams]) -> None:
        """Apply new parameters, keeping filter and trigger state where they still apply.

        A change of `filter` restarts the filters, of `severity_window` the severity estimate,
        of `estimated_mode_filter` the mode term's filter.
        """
        plist = [params] if isinstance(params, ControllerParams) else list(params)
        if len(plist) != self.n_cases:
            raise ParameterError(f'set_params needs {self.n_cases} cases, got {len(plist)}')
        if {p.control_rate for p in plist} != {plist[0].control_rate} or (
                hasattr(self, '_params') and plist[0].control_rate != self._params[0].control_rate):
            raise ParameterError('parameter control_rate cannot change on a running controller')
        self._params = tuple(plist)

        def arr(name: str) -> F:
            return np.array([getattr(p, name) for p in plist], dtype=np.float64)

        self._style = np.array([STYLE_INDEX[p.style] for p in plist], dtype=np.int64)
        self._default_rate = np.array([p.default_rate for p in plist])
        self._default_current = np.asarray(rate_to_current(self._default_rate), dtype=np.float64)
        self._trig_rate = np.array([p.triggered_rate for p in plist])
        self._wing_rate = np.array([p.wing_triggered_rate for p in plist])
        self._deadband = arr('chassis_rate_deadband')
        self._stale = arr('stale_timeout')
        self._wing_thr = arr('wing_rate_threshold')
        self._sky_gain = arr('skyhook_gain')
        self._sky_onoff = np.array([p.skyhook_mode == 'onoff' for p in plist])
        self._gate = arr('severity_gate')
        self._uses_wing = np.array([p.uses_wing for p in plist])
        s = self._style
        chassis_style = (s >= STYLE_INDEX['2'])
        self._need = np.stack([
            chassis_style,  # every chassis style and skyhook read the chassis
            np.isin(s, [STYLE_INDEX['3'], STYLE_INDEX['4'], STYLE_INDEX['5'], _S_SKYHOOK, _S_EST]),
            self._uses_wing,
            s == _S6,
        ])
        self._is_skyhook = s == _S_SKYHOOK
        self._is_est = s == _S_EST
        self._any_est = bool(self._is_est.any())
        est_args = (arr('estimator_latency'), arr('estimator_process_noise'),
                    arr('estimator_meas_noise'), arr('estimator_pot_bandwidth'),
                    np.array([p.estimator_track == 'boom' for p in plist]))
        self._est_angle_gain = arr('estimated_angle_gain')
        self._est_gate = arr('estimated_gate_angle')
        self._est_look = arr('estimated_gate_lookahead')
        self._est_force = np.array([p.estimated_force_law for p in plist])
        self._est_ref = arr('estimated_reference_rate')
        self._est_vmin = arr('estimated_min_relative_rate')
        self._est_smooth = arr('estimated_smoothing')
        self._est_mode_gain = arr('estimated_mode_gain')
        self._est_mode_w = 2.0 * math.pi * arr('estimated_mode_cutoff')
        self._est_mode_bp = np.array([p.estimated_mode_filter == 'bandpass' for p in plist])
        self._est_mode_f0 = arr('estimated_mode_frequency')
        self._est_mode_k = 1.0 / arr('estimated_mode_q')
        self._est_terrain_ratio = arr('estimated_terrain_ratio')
        self._est_terrain_tau = arr('estimated_terrain_window')
        self._est_free_ratio = arr('estimated_free_ratio')
        self._est_mode_max = np.maximum(
            np.asarray(current_to_rate(arr('estimated_mode_max_current')), dtype=np.float64),
            self._default_rate)
        self._any_mode = bool((self._is_est & (self._est_mode_gain > 0.0)).any())
        # created once some case runs the style (costs nothing otherwise)
        self._est = estimator_for(self._est, self._any_est, plist, est_args)
        self._styles_present = frozenset(int(x) for x in np.unique(s))
        self._any_wing = bool(self._uses_wing.any())
        self._no_reasons = ('',) * self.n_cases
        if hasattr(self, '_sm_chassis'):
            self._sm_chassis.set_rates(self._default_rate, self._trig_rate, arr('hold_time'),
                                       arr('ramp_time'))
            self._sm_wing.set_rates(self._default_rate, self._wing_rate, arr('wing_hold_time'),
                                    arr('wing_ramp_time'))
        else:
            self._sm_chassis = TriggerStateMachine(self._default_rate, self._trig_rate,
                                                   arr('hold_time'), arr('ramp_time'))
            self._sm_wing = TriggerStateMachine(self._default_rate, self._wing_rate,
                                                arr('wing_hold_time'), arr('wing_ramp_time'))
        specs = [FILTER_SPECS[p.filter] for p in plist]
        self._lag_angle = np.array([f.angle_lag_samples() for f in specs])
        self._lag_rate_diff = np.array([f.rate_lag_samples(False) for f in specs])
        self._lag_rate_meas = np.array([f.rate_lag_samples(True) for f in specs])
        self._lag_match = np.array([p.lag_match for p in plist])
        self._any_lag_match = bool(self._lag_match.any())
        self._latency = arr('chassis_latency')
        filters_key = tuple(p.filter for p in plist)
        if filters_key != self._filters_key:
            na = [FILTER_SPECS[f].angle_taps for f in filters_key]
            nr = [FILTER_SPECS[f].rate_taps for f in filters_key]
            self._f_chassis = AngleRateFilter(na, nr)
            self._f_boom = AngleRateFilter(na, nr)
            self._f_left = AngleRateFilter(na, nr)
            self._f_right = AngleRateFilter(na, nr)
            self._filters_key = filters_key
        window_key = tuple(p.severity_window for p in plist)
        if window_key != self._window_key:
            ticks = np.round(np.array(window_key) * plist[0].control_rate).astype(np.int64)
            self._severity = RollingStd(ticks)
            self._window_key = window_key
            if hasattr(self, '_state'):
                self._state = self._state._replace(severity=self._severity.initial())
        mode_key = tuple(p.estimated_mode_filter for p in plist)
        if hasattr(self, '_state') and mode_key != self._mode_key:
            # the other filter's state means something else: restart the mode term's
            self._state = self._state._replace(est_lf=None)
        self._mode_key = mode_key
        self._heights_map.clear()

    # ----------------------------------------------------------------- samples
    def _vec(self, x: Any, what: str) -> F:
        a = np.asarray(x, dtype=np.float64)
        if a.ndim == 0:
            return np.full(self.n_cases, float(a))
        if a.shape != (self.n_cases,):
            raise InputShapeError(f'{what}: shape {a.shape}, expected () or ({self.n_cases},)')
        return a

    def _flag(self, x: Any, what: str) -> B:
        a = np.asarray(x, dtype=bool)
        if a.ndim == 0:
            return np.full(self.n_cases, bool(a))
        if a.shape != (self.n_cases,):
            raise InputShapeError(f'{what}: shape {a.shape}, expected () or ({self.n_cases},)')
        return a

    def _arrive(self, inputs: Sequence[int], stamp: Any) -> tuple[float, bool, bool]:
        """Stamp bookkeeping shared by the inputs of one message: (stamp, ok, newer).
        A rejected stamp (not finite, backwards) marks the inputs here; an accepted one is
        recorded by `_accept`."""
        stamp = float(stamp)
        a = self._state.arrival
        last = a.last_stamp[inputs[0]]
        if not math.isfinite(stamp) or stamp < last:
            last_stamp, last_good = a.last_stamp, a.last_good
            if math.isfinite(stamp):
                # Time went back (a replay loop, a sim restart): this sample is rejected and
                # the inputs restart from it, so the next newer sample is accepted again.
                mark = np.full(self.n_cases, _BACKWARDS, dtype=np.int64)
                never = np.full(self.n_cases, -np.inf)
                last_good = tuple(never if i in inputs else g for i, g in enumerate(last_good))
                last_stamp = tuple(stamp if i in inputs else t for i, t in enumerate(last_stamp))
            else:
                mark = np.full(self.n_cases, _NOT_FINITE, dtype=np.int64)
            code = tuple(mark if i in inputs else c for i, c in enumerate(a.code))
            self._state = self._state._replace(arrival=Arrival(last_stamp, last_good, code))
            return stamp, False, False
        newer = stamp > last
        if newer and math.isfinite(last):
            self._observe_period(inputs[0], stamp - last)
        return stamp, True, newer

    def _observe_period(self, inp: int, dt: float) -> None:
        if dt > 1.0:  # an outage, not the sensor's rate
            return
        p = self._period[inp]
        self._period[inp] = dt if math.isnan(p) else 0.9 * p + 0.1 * dt

    @staticmethod
    def _code(flag_ok: B, finite: B, in_range: B) -> Ints:
        return np.where(~flag_ok, _FLAGGED,
                        np.where(~finite, _NOT_FINITE,
                                 np.where(~in_range, _OUT_OF_RANGE, _OK)))

    def _accept(self, inputs: Sequence[int], stamp: float, codes: Sequence[Ints]) -> list[B]:
        """Record an accepted stamp and its inputs' health codes (arrays (n,)); returns, per
        input, which cases' samples are good."""
        st = self._state
        a = st.arrival
        code, last_good, last_stamp = list(a.code), list(a.last_good), list(a.last_stamp)
        goods = []
        for inp, c in zip(inputs, codes, strict=True):
            good = c == _OK
            goods.append(good)
            code[inp] = c
            last_good[inp] = np.where(good, stamp, last_good[inp])
            last_stamp[inp] = stamp
        # (the constructor, not _replace: this runs once per sample)
        self._state = TickState(Arrival(tuple(last_stamp), tuple(last_good), tuple(code)), *st[1:])
        return goods

    def on_chassis(self, s: ChassisSample) -> None:
        """Take a chassis sample (roll rad, roll_rate rad/s or NaN = differentiate roll)."""
        self.messages_received += 1
        roll = self._vec(s.roll, 'ChassisSample.roll')
        rate = self._vec(s.roll_rate, 'ChassisSample.roll_rate')
        valid = self._flag(s.valid, 'ChassisSample.valid')
        stamp, ok, newer = self._arrive(_CH_ONLY, s.stamp)
        if not ok:
            self.messages_rejected += 1
            return
        with np.errstate(invalid='ignore'):
            finite = np.isfinite(roll) & ~np.isinf(rate)
            in_range = (np.abs(roll) <= CHASSIS_ROLL_MAX) & ~(np.abs(rate) > CHASSIS_RATE_MAX)
        code = self._code(valid, finite, in_range)
        good, = self._accept(_CH_ONLY, stamp, (code,))
        self.messages_rejected += ~good
        if newer:
            self._f_chassis.update(stamp, roll, rate, good, self._stale)
            if self._est is not None:
                self._est.on_gps(stamp, roll, good, self._stale)
                self._chassis_last = np.where(good, roll, self._chassis_last)
            self._chassis_measured = np.where(good, np.isfinite(rate), self._chassis_measured)

    def on_boom(self, s: BoomSample) -> None:
        """Take a boom sample: relative roll (rad, rate rad/s or NaN) and wing cylinders (m, m/s or NaN)."""
        self.messages_received += 1
        roll = self._vec(s.roll, 'BoomSample.roll')
        rate = self._vec(s.roll_rate, 'BoomSample.roll_rate')
        lx = self._vec(s.left_cylinder_extension, 'BoomSample.left_cylinder_extension')
        lv = self._vec(s.left_cylinder_rate, 'BoomSample.left_cylinder_rate')
        rx = self._vec(s.right_cylinder_extension, 'BoomSample.right_cylinder_extension')
        rv = self._vec(s.right_cylinder_rate, 'BoomSample.right_cylinder_rate')
        roll_valid = self._flag(s.roll_valid, 'BoomSample.roll_valid')
        cyl_valid = self._flag(s.cylinders_valid, 'BoomSample.cylinders_valid')
        stamp, ok, newer = self._arrive(_BOOM_INPUTS, s.stamp)
        if not ok:
            self.messages_rejected += 1
            return
        lo, hi = CYLINDER_EXTENSION_RANGE
        with np.errstate(invalid='ignore'):
            roll_code = self._code(roll_valid, np.isfinite(roll) & ~np.isinf(rate),
                                   (np.abs(roll) <= BOOM_ROLL_MAX) & ~(np.abs(rate) > BOOM_RATE_MAX))
            cyl_code = self._code(
                cyl_valid,
                np.isfinite(lx) & np.isfinite(rx) & ~np.isinf(lv) & ~np.isinf(rv),
                (lx >= lo) & (lx <= hi) & (rx >= lo) & (rx <= hi)
                & ~(np.abs(lv) > CYLINDER_RATE_MAX) & ~(np.abs(rv) > CYLINDER_RATE_MAX))
        roll_good, cyl_good = self._accept(_BOOM_INPUTS, stamp, (roll_code, cyl_code))
        # A machine without string pots sends cylinders_valid false: only count it if used.
        self.messages_rejected += ~roll_good | (~cyl_good & self._uses_wing)
        if newer:
            self._f_boom.update(stamp, roll, rate, roll_good, self._stale)
            if self._est is not None:
                self._est.on_pot(stamp, roll, rate, roll_good, self._stale)
            self._f_left.update(stamp, lx, lv, cyl_good, self._stale)
            self._f_right.update(stamp, rx, rv, cyl_good, self._stale)
            self._boom_measured = np.where(roll_good, np.isfinite(rate), self._boom_measured)
            self._boom_hist.push(stamp, self._f_boom.angle, self._f_boom.rate)

    def _sensor_index(self, names: tuple[str, ...]) -> tuple[Ints, Ints, B]:
        cached = self._heights_map.get(names)
        if cached is None:
            # Once per distinct names tuple, so the loop over cases is not in the hot path.
            lookup = {name: i for i, name in enumerate(names)}
            li = np.array([lookup.get(p.left_sensor, -1) for p in self._params], dtype=np.int64)
            ri = np.array([lookup.get(p.right_sensor, -1) for p in self._params], dtype=np.int64)
            cached = (li, ri, (li >= 0) & (ri >= 0))
            self._heights_map[names] = cached
        return cached

    def on_heights(self, s: HeightsSample) -> None:
        """Take boom heights (m, NaN = out of range): heights (k,) or (n_cases, k)."""
        self.messages_received += 1
        n = self.n_cases
        stamp, ok, _ = self._arrive(_HE_ONLY, s.stamp)
        if not ok:
            self.messages_rejected += 1
            return
        names = tuple(s.names)
        k = len(names)
        h = np.asarray(s.heights, dtype=np.float64)
        v = np.asarray(s.valid, dtype=bool)
        target = self._vec(s.target_height, 'HeightsSample.target_height')
        if h.ndim == 1 and h.shape == (k,):
            h = np.broadcast_to(h, (n, k))
        if v.ndim == 1 and v.shape == (k,):
            v = np.broadcast_to(v, (n, k))
        if h.shape != (n, k) or v.shape != (n, k):
            code = np.full(n, _BAD_SHAPE, dtype=np.int64)
        else:
            li, ri, found = self._sensor_index(names)
            lo, hi = HEIGHT_RANGE
            with np.errstate(invalid='ignore'):
                code = np.where(~found, _MISSING_SENSOR,
                                self._code(np.ones(n, bool), np.isfinite(target),
                                           (target >= lo) & (target <= hi)))
            li0, ri0 = np.maximum(li, 0), np.maximum(ri, 0)
            hl, hr = h[self._rows, li0], h[self._rows, ri0]
            with np.errstate(invalid='ignore'):
                okl = found & v[self._rows, li0] & (hl >= lo) & (hl <= hi)
                okr = found & v[self._rows, ri0] & (hr >= lo) & (hr <= hi)
            good = code == _OK
            # Out of range (no echo) is missing data, never a height, and never fail-safe.
            # (np.where evaluates both branches: inf - inf of a rejected sample is discarded.)
            with np.errstate(invalid='ignore'):
                self._left_err = np.where(good & okl, hl - target,
                                          np.where(good, np.nan, self._left_err))
                self._right_err = np.where(good & okr, hr - target,
                                           np.where(good, np.nan, self._right_err))
        good, = self._accept(_HE_ONLY, stamp, (code,))
        self.messages_rejected += ~good

    # ----------------------------------------------------------------- control tick
    def _boom_aligned(self, t_ch: float) -> tuple[F, F]:
        """Filtered boom (angle, rate), delayed where lag_match is on so that they refer to the
        instant the latest chassis values (stamped t_ch, s) stand for: a boom rate 45 ms old
        added to a chassis rate 0.45 s old is not a boom rate to ground."""
        angle, rate = self._f_boom.angle, self._f_boom.rate
        tc, tb = self._period[_CH], self._period[_BR]
        if not self._any_lag_match or math.isnan(tc) or math.isnan(tb) or self._boom_hist.count < 2:
            return angle, rate
        lag_c_rate = (np.where(self._chassis_measured, self._lag_rate_meas, self._lag_rate_diff) * tc
                      + self._latency)
        lag_b_rate = np.where(self._boom_measured, self._lag_rate_meas, self._lag_rate_diff) * tb
        lag_c_angle = self._lag_angle * tc + self._latency
        lag_b_angle = self._lag_angle * tb
        # The boom output stamped s stands for s - lag_b; we want the chassis' instant t_ch - lag_c.
        a_d = self._boom_hist.at(t_ch - lag_c_angle + lag_b_angle, 0)
        r_d = self._boom_hist.at(t_ch - lag_c_rate + lag_b_rate, 1)
        return np.where(self._lag_match, a_d, angle), np.where(self._lag_match, r_d, rate)

    def _mode_term(self, now: float, st: TickState, e_rate: F, e_ang: F, wb: F, ok_e: B,
                   er: F) -> tuple[F, F, F | None, B]:
        """Pendulum-mode skyhook (docs/controller2.md): the force law on the boom's rate to
        ground low-passed (two first-order stages at estimated_mode_cutoff) or band-passed
        (a resonator at estimated_mode_frequency), where the GPS
        estimate is good and the boom's 0.14 Hz mode is what amplifies the chassis roll; the
        larger of it and the end-stop term `er`. Returns (rate, the filter state (2, n), the
        terrain gate's state (11, n) or None when no case gates, where the term may act: its
        estimate usable and its gate open or off (n,))."""
        lf = st.est_lf
        dt = now - st.last_now if math.isfinite(st.last_now) and now > st.last_now else 0.0
        x = np.where(ok_e, e_rate, 0.0)
        if lf is None:
            lf = np.zeros((2, self.n_cases))
        # restart from zero where the estimate is not usable: a fail-safe leaves nothing behind
        if self._est_mode_bp.all():
            (s1, s2), v = _resonator(lf, x, self._est_mode_f0 * dt, self._est_mode_k)
        else:
            k = 1.0 - np.exp(-self._est_mode_w * dt)
            s1 = lf[0] + (x - lf[0]) * k
            s2 = lf[1] + (s1 - lf[1]) * k
            v = s2
            if self._est_mode_bp.any():
                bp, v_bp = _resonator(lf, x, self._est_mode_f0 * dt, self._est_mode_k)
                s1, s2 = np.where(self._est_mode_bp, bp, np.stack([s1, s2]))
                v = np.where(self._est_mode_bp, v_bp, v)
        s1, s2, v = (np.where(ok_e, a, 0.0) for a in (s1, s2, v))
        gate, terrain = st.est_gate, ok_e
        if (self._est_terrain_ratio > 0.0).any():
            gate, terrain = self._terrain_gate(gate, dt, ok_e, e_ang)
        with np.errstate(invalid='ignore'):
            c = np.clip(self._est_mode_gain * np.abs(v) / self._est_ref, self._default_rate,
                        self._est_mode_max)
            c = np.where(ok_e & terrain & (v * wb > 0.0) & (self._est_mode_gain > 0.0), c,
                         self._default_rate)
        return np.maximum(er, np.nan_to_num(c, nan=0.0)), np.stack([s1, s2]), gate, ok_e & terrain

    def _terrain_gate(self, gate: F | None, dt: float, ok_e: B, e_ang: F) -> tuple[F, B]:
        """Whether the boom's slow motion is one the mode term should damp (docs/controller2.md):
        (a) natural ground excites the chassis' own 1.7 Hz roll mode through the wheels, a
        scripted or slope-driven roll moves the chassis only slowly: the latest chassis roll's
        RMS at 1-3 Hz against its RMS at 0.1-0.7 Hz, above estimated_terrain_ratio; or (b) the
        boom moves on its own: its angle to ground at 0.1-0.7 Hz exceeds estimated_free_ratio
        times the chassis roll there (amplified, the pendulum mode; after a bump the chassis is
        still and the boom swings). A steady forced roll above the mode meets neither: there the
        passive boom is isolated. Powers are first-order means over estimated_terrain_window;
        all restart from zero where the estimate is not usable. Returns (state (11, n), open)."""
        n = self.n_cases
        if gate is None:
            gate = np.zeros((11, n))
        x = np.where(ok_e, self._chassis_last, 0.0)
        # rows 0-5: the chassis 1-3 Hz (first stage), chassis and boom 0.1-0.7 Hz resonators,
        # stepped together; 6-7 the 1-3 Hz second stage (steeper skirts); 8-10 the powers
        three, y3 = _resonator(gate[0:6].reshape(2, 3, n), np.stack([x, x, np.where(ok_e, e_ang, 0.0)]),
                               _GATE_F * dt, _GATE_K)
        hi2, y_hi = _resonator(gate[6:8], y3[0], _GATE_HI_HZ * dt, _GATE_HI_K)
        k = 1.0 - np.exp(-dt / self._est_terrain_tau)
        p = gate[8:11] + (np.stack([y_hi, y3[1], y3[2]]) ** 2 - gate[8:11]) * k
        new = np.where(ok_e, np.concatenate([three.reshape(6, n), hi2, p]), 0.0)
        p_hi, p_lo, p_bo = new[8:11]
        ratio, free = self._est_terrain_ratio, self._est_free_ratio
        return new, ((ratio <= 0.0) | (p_hi > ratio ** 2 * p_lo)
                     | ((free > 0.0) & (p_bo > free ** 2 * p_lo)))

    def peek(self, now: float) -> ControlOutput:
        """What step(now) would output, computed from the current state, which it leaves as is.

        For a node that publishes at once when a sample changes the command, between its
        periodic ticks, without disturbing the periodic sequence (node and batch stay equal).
        """
        return self._tick(float(now), self._state)[0]

    def step(self, now: float) -> ControlOutput:
        """One control tick at `now` (s): the command from every sample passed in so far."""
        out, state = self._tick(float(now), self._state)
        self._severity.store(state.severity)
        if self._est is not None:  # the model estimator's torque input (the others ignore it)
            self._est.on_command(out.current)
        self._state = state
        return out

    def _tick(self, now: float, st: TickState) -> tuple[ControlOutput, TickState]:
        """The tick at `now` from state `st`: (its output, the state after it). Changes nothing."""
        arrival = st.arrival
        n = self.n_cases
        if now < st.last_now:
            # The clock went back (sim restart, bag loop): nothing received so far is known to
            # be fresh any more; inputs count as not received until new samples arrive, and
            # the first of those is not "backwards".
            never = np.full(n, -np.inf)
            arrival = Arrival((-math.inf,) * _N_INPUTS, (never,) * _N_INPUTS, arrival.code)
        ticks = st.ticks + 1
        health, ahead_code = _health(arrival, now, self._stale)
        if ahead_code is not None:
            arrival = Arrival(arrival.last_stamp, arrival.last_good, tuple(ahead_code))
        usable = health == _OK
        failing = self._need & ~usable
        failsafe = failing.any(axis=0)

        cr = np.where(usable[_CH], self._f_chassis.rate, np.nan)
        b_angle, b_rate = self._boom_aligned(arrival.last_stamp[_CH])
        br = np.where(usable[_BR], b_rate, np.nan)
        bg = cr + br
        db = self._deadband
        present = self._styles_present

        # Each style's event for all cases, then each case takes its own style's (only the
        # styles some case runs are computed).
        chassis_event = np.zeros(n, dtype=bool)
        last_dir = st.last_dir
        if STYLE_INDEX['2'] in present:
            direction = tr.chassis_direction(cr, db)
            e = tr.style2_event(direction, last_dir)
            last_dir = np.where(failsafe, 0, np.where(direction != 0, direction, last_dir)).astype(np.int8)
            chassis_event |= e & (self._style == STYLE_INDEX['2'])
        if STYLE_INDEX['3'] in present:
            chassis_event |= tr.style3_event(cr, br, db) & (self._style == STYLE_INDEX['3'])
        if STYLE_INDEX['4'] in present:
            ca = np.where(usable[_CH], self._f_chassis.angle, np.nan)
            ba = np.where(usable[_BR], b_angle, np.nan)
            chassis_event |= tr.style4_event(ca, ba, cr, db) & (self._style == STYLE_INDEX['4'])
        if STYLE_INDEX['5'] in present:
            chassis_event |= tr.style5_event(cr, bg, db) & (self._style == STYLE_INDEX['5'])
        if _S6 in present:
            hmask = usable[_HE]
            e = tr.style6_event(cr, np.where(hmask, self._left_err, np.nan),
                                np.where(hmask, self._right_err, np.nan), db)
            chassis_event |= e & (self._style == _S6)

        severity, sev_state = self._severity.advance(st.severity, cr, np.isfinite(cr))
        gate_open = (self._gate <= 0.0) | (severity > self._gate)
        chassis_event &= gate_open & ~failsafe

        rate_c, mode_c, chassis_sm = self._sm_chassis.step(st.chassis, now, chassis_event, failsafe)
        if _S_SKYHOOK in present:
            # The damper's force acts on the relative rate of now: the law takes the freshest
            # one, while the rate to ground is the (lag-matched) best estimate.
            br_now = np.where(usable[_BR], self._f_boom.rate, np.nan)
            sky = tr.skyhook_rate(bg, br_now, self._default_rate, self._trig_rate, self._sky_gain,
                                  self._sky_onoff)
            sky_on = self._is_skyhook & gate_open & ~failsafe & (sky > self._default_rate)
            rate_c = np.where(self._is_skyhook, np.where(sky_on, sky, self._default_rate), rate_c)
            mode_c = np.where(self._is_skyhook, np.where(sky_on, _M_TRIGGERED, _M_DEFAULT), mode_c)

        est = None
        est_rate = st.est_rate
        est_lf, est_gate = st.est_lf, st.est_gate
        mode_open: B | None = None
        if self._est is not None:
            est = self._est.estimate(now)
            _, _, e_ang, e_rate = est
            # Semi-active skyhook-angle hybrid on the estimates (docs/controller2.md): desired
            # force ~ gain * (w_bg + k_theta * theta_bg); the damper gives it when it resists the
            # relative motion of now (the pot tracker's rate), clipped to the MR range.
            v_des = e_rate + self._est_angle_gain * e_ang
            ok_e = usable[_CH] & usable[_BR] & np.isfinite(v_des) & np.isfinite(self._est.b_rate)
            wb = self._est.b_rate
            er = tr.skyhook_rate(np.where(ok_e, v_des, np.nan), wb,
                                 self._default_rate, self._trig_rate, self._sky_gain,
                                 self._sky_onoff)
            with np.errstate(invalid='ignore'):
                # yield-dominated MR force ~ c(I) * v_ref whatever the velocity: the rate whose
                # force is the desired one is proportional to |v_des|, not to v_des / v_rel
                force = np.where(v_des * wb > 0.0, np.clip(
                    self._sky_gain * np.abs(v_des) / self._est_ref, self._default_rate,
                    self._trig_rate), self._default_rate)
                er = np.where(self._est_force, np.nan_to_num(force, nan=0.0), er)
                er = np.where(np.abs(wb) > self._est_vmin, er, self._default_rate)
            # end-stop gate: act only when the relative roll heads for the stops
            near = (self._est_gate <= 0.0) | (np.abs(self._est.b_angle + self._est.b_rate
                                                     * self._est_look) > self._est_gate)
            e_on = self._is_est & gate_open & ~failsafe & ok_e & near & (er > self._default_rate)
            er = np.where(e_on, er, self._default_rate)
            if self._any_mode:
                er, est_lf, est_gate, mode_open = self._mode_term(now, st, e_rate, e_ang, wb, ok_e, er)
                e_on = self._is_est & gate_open & ~failsafe & (er > self._default_rate)
            if st.est_rate is not None and (self._est_smooth > 0.0).any():
                dt = now - st.last_now if math.isfinite(st.last_now) and now > st.last_now else 0.0
                with np.errstate(divide='ignore', invalid='ignore'):
                    k = np.where(self._est_smooth > 0.0, 1.0 - np.exp(-dt / self._est_smooth), 1.0)
                er = st.est_rate + (er - st.est_rate) * k
                e_on = self._is_est & ~failsafe & (er > self._default_rate * (1.0 + 1e-9))
            est_rate = np.where(failsafe, self._default_rate, er)
            rate_c = np.where(self._is_est, np.where(e_on, er, self._default_rate), rate_c)
            mode_c = np.where(self._is_est, np.where(e_on, _M_TRIGGERED, _M_DEFAULT), mode_c)

        wing_sm = st.wing
        if self._any_wing:
            usable_cyl = usable[_CY]
            wing_ev = self._uses_wing & ~failsafe & tr.wing_event(
                np.where(usable_cyl, self._f_left.rate, np.nan),
                np.where(usable_cyl, self._f_right.rate, np.nan), self._wing_thr)
            rate_w, mode_w, wing_sm = self._sm_wing.step(wing_sm, now, wing_ev, failsafe)
            wing_wins = rate_w > rate_c
            rate = np.where(wing_wins, rate_w, rate_c)
            mode = np.where(wing_wins, mode_w, mode_c)
            trig_code = np.where(wing_wins, _TRIG_WING, self._style)
        else:
            rate, mode, trig_code = rate_c, mode_c, self._style
        raised = (mode != _M_DEFAULT) & ~failsafe
        rate = np.where(raised, rate, self._default_rate)
        mode = np.where(failsafe, _M_FAILSAFE, mode).astype(np.int64)
        current = np.where(raised, rate_to_current(rate), self._default_current)
        # Belt and braces: whatever happened above, a damper only ever sees a finite 0-2 A.
        if not np.all(np.isfinite(current)):
            current = np.nan_to_num(current, nan=CURRENT_MIN_A)
            rate = np.asarray(current_to_rate(current), dtype=np.float64)
        current = np.clip(current, CURRENT_MIN_A, CURRENT_MAX_A)
        trig_code = np.where(raised, trig_code, 0)

        prev = st.prev_mode
        rising = ((prev == _M_DEFAULT) | (prev == _M_FAILSAFE)) & (mode == _M_TRIGGERED)
        trigger_count = st.trigger_count + rising
        failsafe_count = st.failsafe_count + (failsafe & ~st.prev_failsafe)
        raised_ticks = st.raised_ticks + raised
        new = TickState(arrival, ticks, now, last_dir, chassis_sm, wing_sm, sev_state, mode, failsafe,
                        raised_ticks, trigger_count, failsafe_count, est_rate, est_lf, est_gate)

        if n == 1:
            trigger: tuple[str, ...] = (TRIGGER_NAMES[trig_code[0]],)
            reason = reason_texts(reason_key(health, failing)) if failsafe[0] else ('',)
        else:
            trigger = tuple(TRIGGER_NAMES[trig_code])
            reason = reason_texts(reason_key(health, failing)) if failsafe.any() else self._no_reasons
        out = ControlOutput(
            stamp=now, current=current, damping_rate=rate, mode=mode,
            failsafe=failsafe, terrain_severity=severity, gate_open=gate_open,
            chassis_rate_filtered=cr, boom_rate_to_ground_filtered=bg,
            duty_cycle=raised_ticks / ticks,
            trigger=trigger, failsafe_reason=reason,
            trigger_count=trigger_count.copy(), failsafe_count=failsafe_count.copy(),
            messages_received=self.messages_received.copy(),
            messages_rejected=self.messages_rejected.copy())
        if est is not None:
            m = self._is_est
            chassis_roll, chassis_rate, boom_angle, boom_rate = (np.where(m, v, np.nan) for v in est)
            out = dataclasses.replace(out, est_chassis_roll=chassis_roll, est_chassis_rate=chassis_rate,
                                      est_boom_angle_to_ground=boom_angle, est_boom_rate_to_ground=boom_rate,
                                      est_mode_gate_open=np.zeros(n, bool) if mode_open is None
                                      else m & (self._est_mode_gain > 0.0) & ~failsafe & mode_open)
        return out, new
