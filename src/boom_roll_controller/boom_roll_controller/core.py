"""The controller core: samples in, one damper command per control tick out.

Vectorised over cases: Controller(params) runs one case (the node), Controller([p0, p1, ...])
runs a batch (the batch simulator) with the same code; every per-case quantity is an array
(n_cases,). Time is an argument: sample stamps and `now` are float seconds; the core never
reads a clock. Samples are filtered as they arrive (at the sensor rate); triggers, fail-safe
and the state machines run at `step(now)`, which uses every sample passed in before it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence, Union

import numpy as np
import numpy.typing as npt

from . import triggers as tr
from boom_roll_common.damper import CURRENT_MAX_A, CURRENT_MIN_A, current_to_rate, rate_to_current
from .errors import InputShapeError, ParameterError
from .filters import FILTER_SPECS, AngleRateFilter, History, RollingStd
from .inputs import (BOOM_RATE_MAX, BOOM_ROLL_MAX, CHASSIS_RATE_MAX, CHASSIS_ROLL_MAX,
                     CYLINDER_EXTENSION_RANGE, CYLINDER_RATE_MAX, HEIGHT_RANGE, Health, Input,
                     reason_key, reason_texts)
from .params import STYLES, ControllerParams
from boom_roll_common.samples import (BoomSample, ChassisSample, DamperCommandSample, DamperMode,
                      HeightsSample)
from .state_machine import TriggerStateMachine

F = npt.NDArray[np.float64]
B = npt.NDArray[np.bool_]
I = npt.NDArray[np.int64]

STYLE_INDEX = {name: i for i, name in enumerate(STYLES)}  # constant 0, wing 1, '2'..'6', skyhook 7
_S_WING, _S_SKYHOOK, _S6 = STYLE_INDEX['wing'], STYLE_INDEX['skyhook'], STYLE_INDEX['6']
# Trigger names as in DamperCommand.trigger; index = style index, plus 'wing' for the wing.
TRIGGER_NAMES = np.array(['', 'wing', 'style2', 'style3', 'style4', 'style5', 'style6', 'skyhook'],
                         dtype=object)
_TRIG_WING = 1
# Plain ints in the hot path: Enum attribute access costs more than the numpy work on one case.
_OK = int(Health.OK)
_M_DEFAULT, _M_TRIGGERED, _M_FAILSAFE = int(DamperMode.DEFAULT), int(DamperMode.TRIGGERED), int(DamperMode.FAILSAFE)
_STALE, _NO_SAMPLE, _AHEAD = int(Health.STALE), int(Health.NO_SAMPLE), int(Health.AHEAD)
_FLAGGED, _NOT_FINITE, _OUT_OF_RANGE = int(Health.FLAGGED), int(Health.NOT_FINITE), int(Health.OUT_OF_RANGE)
_BACKWARDS, _BAD_SHAPE, _MISSING_SENSOR = int(Health.BACKWARDS), int(Health.BAD_SHAPE), int(Health.MISSING_SENSOR)
_CH, _BR, _CY, _HE = int(Input.CHASSIS), int(Input.BOOM_ROLL), int(Input.CYLINDERS), int(Input.HEIGHTS)


@dataclass(frozen=True)
class ControlOutput:
    """One control tick, arrays (n_cases,). Currents in A (per damper, finite, in [0, 2]),
    rates N*s/m, angular rates rad/s."""

    stamp: float
    current: F
    damping_rate: F
    mode: I  # DamperMode values
    failsafe: B
    terrain_severity: F
    gate_open: B
    chassis_rate_filtered: F
    boom_rate_to_ground_filtered: F
    duty_cycle: F
    trigger: tuple[str, ...]
    failsafe_reason: tuple[str, ...]
    trigger_count: I
    failsafe_count: I
    messages_received: I
    messages_rejected: I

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


class _InputState:
    """Arrival bookkeeping of one input: last stamp seen, last good stamp, health of the latest sample."""

    def __init__(self, n: int) -> None:
        self.last_stamp = -np.inf  # one float: all cases sample at the same instants
        self.last_good = np.full(n, -np.inf)
        self.code = np.full(n, _NO_SAMPLE, dtype=np.int64)
        self.period = math.nan  # s, smoothed sample interval (lag matching), NaN until known

    def observe_period(self, dt: float) -> None:
        if dt > 1.0:  # an outage, not the sensor's rate
            return
        self.period = dt if math.isnan(self.period) else 0.9 * self.period + 0.1 * dt

    def health(self, now: float, stale_timeout: F) -> I:
        age = now - self.last_good
        ok = self.code == _OK
        # A stamp far ahead of the clock would look fresh until the clock caught up, hiding a
        # dead sensor: invalid, and it stays so until a new sample replaces it.
        ahead = ok & (-age > stale_timeout)
        if ahead.any():
            self.code = np.where(ahead, _AHEAD, self.code)
            ok = ok & ~ahead
        stale = age > stale_timeout  # also true while never received (-inf)
        if not (ok & stale).any():
            return self.code
        never = np.isneginf(self.last_good)
        return np.where(ok & stale, np.where(never, _NO_SAMPLE, _STALE), self.code)


class Controller:
    """Triggered semi-active damping for one or many cases (see module docstring)."""

    def __init__(self, params: Union[ControllerParams, Sequence[ControllerParams]]) -> None:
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
        self._inputs = [_InputState(n) for _ in Input]
        self._heights_map: dict[tuple[str, ...], tuple[I, I, B]] = {}
        self._left_err = np.full(n, np.nan)
        self._right_err = np.full(n, np.nan)
        self._last_dir = np.zeros(n, dtype=np.int8)
        self._chassis_measured = np.zeros(n, dtype=bool)
        self._boom_measured = np.zeros(n, dtype=bool)
        self._boom_hist = History(n, 256)
        self._ticks = 0
        self._last_now = -np.inf
        self._raised_ticks = np.zeros(n, dtype=np.int64)
        self._prev_mode = np.full(n, _M_DEFAULT, dtype=np.int64)
        self._prev_failsafe = np.zeros(n, dtype=bool)
        self.trigger_count = np.zeros(n, dtype=np.int64)
        self.failsafe_count = np.zeros(n, dtype=np.int64)
        self.messages_received = np.zeros(n, dtype=np.int64)
        self.messages_rejected = np.zeros(n, dtype=np.int64)
        self._filters_key: tuple[str, ...] = ()
        self._window_key: tuple[float, ...] = ()
        self.set_params(plist)

    # ----------------------------------------------------------------- parameters
    @property
    def params(self) -> tuple[ControllerParams, ...]:
        return self._params

    @property
    def control_period(self) -> float:
        """s, 1 / control_rate."""
        return self._params[0].control_period

    def set_params(self, params: Union[ControllerParams, Sequence[ControllerParams]]) -> None:
        """Apply new parameters, keeping filter and trigger state where they still apply.

        A change of `filter` restarts the filters, of `severity_window` the severity estimate.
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
            np.isin(s, [STYLE_INDEX['3'], STYLE_INDEX['4'], STYLE_INDEX['5'], _S_SKYHOOK]),
            self._uses_wing,
            s == _S6,
        ])
        self._is_skyhook = s == _S_SKYHOOK
        self._styles_present = frozenset(int(x) for x in np.unique(s))
        self._any_wing = bool(self._uses_wing.any())
        self._no_reasons = ('',) * self.n_cases
        if hasattr(self, '_sm_chassis'):
            self._sm_chassis.set_rates(self._default_rate, self._trig_rate, arr('hold_time'), arr('ramp_time'))
            self._sm_wing.set_rates(self._default_rate, self._wing_rate, arr('wing_hold_time'), arr('wing_ramp_time'))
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

    def _arrive(self, inputs: Sequence[Input], stamp: Any) -> tuple[float, bool, bool]:
        """Stamp bookkeeping shared by the inputs of one message: (stamp, ok, newer)."""
        stamp = float(stamp)
        st = self._inputs[inputs[0]]
        if not np.isfinite(stamp):
            return stamp, False, False
        if stamp < st.last_stamp:
            # Time went back (a replay loop, a sim restart): this sample is rejected and the
            # inputs restart from it, so the next newer sample is accepted again.
            for inp in inputs:
                s = self._inputs[inp]
                s.last_stamp = stamp
                s.last_good[:] = -np.inf
                s.code[:] = _BACKWARDS
            return stamp, False, False
        newer = stamp > st.last_stamp
        if newer and np.isfinite(st.last_stamp):
            st.observe_period(stamp - st.last_stamp)
        for inp in inputs:
            self._inputs[inp].last_stamp = stamp
        return stamp, True, newer

    @staticmethod
    def _code(flag_ok: B, finite: B, in_range: B) -> I:
        return np.where(~flag_ok, _FLAGGED,
                        np.where(~finite, _NOT_FINITE,
                                 np.where(~in_range, _OUT_OF_RANGE, _OK)))

    def _accept(self, inp: Input, stamp: float, code: I) -> B:
        st = self._inputs[inp]
        good = code == _OK
        st.code = code
        st.last_good = np.where(good, stamp, st.last_good)
        return good

    def on_chassis(self, s: ChassisSample) -> None:
        """Take a chassis sample (roll rad, roll_rate rad/s or NaN = differentiate roll)."""
        self.messages_received += 1
        roll = self._vec(s.roll, 'ChassisSample.roll')
        rate = self._vec(s.roll_rate, 'ChassisSample.roll_rate')
        valid = self._flag(s.valid, 'ChassisSample.valid')
        stamp, ok, newer = self._arrive([_CH], s.stamp)
        if not ok:
            self.messages_rejected += 1
            if not np.isfinite(stamp):
                self._inputs[_CH].code[:] = _NOT_FINITE
            return
        with np.errstate(invalid='ignore'):
            finite = np.isfinite(roll) & ~np.isinf(rate)
            in_range = (np.abs(roll) <= CHASSIS_ROLL_MAX) & ~(np.abs(rate) > CHASSIS_RATE_MAX)
        code = self._code(valid, finite, in_range)
        good = self._accept(_CH, stamp, code)
        self.messages_rejected += ~good
        if newer:
            self._f_chassis.update(stamp, roll, rate, good, self._stale)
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
        stamp, ok, newer = self._arrive([_BR, _CY], s.stamp)
        if not ok:
            self.messages_rejected += 1
            if not np.isfinite(stamp):
                self._inputs[_BR].code[:] = _NOT_FINITE
                self._inputs[_CY].code[:] = _NOT_FINITE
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
        roll_good = self._accept(_BR, stamp, roll_code)
        cyl_good = self._accept(_CY, stamp, cyl_code)
        # A machine without string pots sends cylinders_valid false: only count it if used.
        self.messages_rejected += ~roll_good | (~cyl_good & self._uses_wing)
        if newer:
            self._f_boom.update(stamp, roll, rate, roll_good, self._stale)
            self._f_left.update(stamp, lx, lv, cyl_good, self._stale)
            self._f_right.update(stamp, rx, rv, cyl_good, self._stale)
            self._boom_measured = np.where(roll_good, np.isfinite(rate), self._boom_measured)
            self._boom_hist.push(stamp, self._f_boom.angle, self._f_boom.rate)

    def _sensor_index(self, names: tuple[str, ...]) -> tuple[I, I, B]:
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
        stamp, ok, _ = self._arrive([_HE], s.stamp)
        if not ok:
            self.messages_rejected += 1
            if not np.isfinite(stamp):
                self._inputs[_HE].code[:] = _NOT_FINITE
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
        good = self._accept(_HE, stamp, code)
        self.messages_rejected += ~good

    # ----------------------------------------------------------------- control tick
    def _tick_state(self) -> list[tuple[Any, str, Any]]:
        """Everything step() changes, copied (for peek)."""
        objs: list[tuple[Any, tuple[str, ...]]] = [
            (self, ('_ticks', '_raised_ticks', '_prev_mode', '_prev_failsafe', '_last_dir',
                    'trigger_count', 'failsafe_count', '_last_now')),
            *((st, ('code', 'last_good', 'last_stamp')) for st in self._inputs),
            (self._sm_chassis, ('t_off', 'active')), (self._sm_wing, ('t_off', 'active')),
            (self._severity, ('buf', 'ok', 'pos', 's1', 's2', 'cnt')),
        ]
        return [(o, a, np.copy(getattr(o, a))) for o, names in objs for a in names]

    def _boom_aligned(self) -> tuple[F, F]:
        """Filtered boom (angle, rate), delayed where lag_match is on so that they refer to the
        instant the latest chassis values stand for: a boom rate 45 ms old added to a chassis
        rate 0.45 s old is not a boom rate to ground."""
        angle, rate = self._f_boom.angle, self._f_boom.rate
        tc, tb = self._inputs[_CH].period, self._inputs[_BR].period
        if not self._any_lag_match or math.isnan(tc) or math.isnan(tb) or self._boom_hist.count < 2:
            return angle, rate
        t_ch = self._inputs[_CH].last_stamp
        lag_c_rate = np.where(self._chassis_measured, self._lag_rate_meas, self._lag_rate_diff) * tc + self._latency
        lag_b_rate = np.where(self._boom_measured, self._lag_rate_meas, self._lag_rate_diff) * tb
        lag_c_angle = self._lag_angle * tc + self._latency
        lag_b_angle = self._lag_angle * tb
        # The boom output stamped s stands for s - lag_b; we want the chassis' instant t_ch - lag_c.
        a_d = self._boom_hist.at(t_ch - lag_c_angle + lag_b_angle, 0)
        r_d = self._boom_hist.at(t_ch - lag_c_rate + lag_b_rate, 1)
        return np.where(self._lag_match, a_d, angle), np.where(self._lag_match, r_d, rate)

    def peek(self, now: float) -> ControlOutput:
        """What step(now) would output, without advancing any tick state.

        For a node that publishes at once when a sample changes the command, between its
        periodic ticks, without disturbing the periodic sequence (node and batch stay equal).
        """
        saved = self._tick_state()
        try:
            return self.step(now)
        finally:
            for obj, attr, value in saved:
                setattr(obj, attr, value if np.ndim(value) else value.item())

    def step(self, now: float) -> ControlOutput:
        """One control tick at `now` (s): the command from every sample passed in so far."""
        now = float(now)
        if now < self._last_now:
            # The clock went back (sim restart, bag loop): nothing received so far is known to
            # be fresh any more; inputs count as not received until new samples arrive, and
            # the first of those is not "backwards".
            for st in self._inputs:
                st.last_good[:] = -np.inf
                st.last_stamp = -np.inf
        self._last_now = now
        self._ticks += 1
        n = self.n_cases
        health = np.stack([st.health(now, self._stale) for st in self._inputs])
        usable = health == _OK
        failing = self._need & ~usable
        failsafe = failing.any(axis=0)

        cr = np.where(usable[_CH], self._f_chassis.rate, np.nan)
        b_angle, b_rate = self._boom_aligned()
        br = np.where(usable[_BR], b_rate, np.nan)
        bg = cr + br
        db = self._deadband
        present = self._styles_present

        # Each style's event for all cases, then each case takes its own style's (only the
        # styles some case runs are computed).
        chassis_event = np.zeros(n, dtype=bool)
        if STYLE_INDEX['2'] in present:
            direction = tr.chassis_direction(cr, db)
            e = tr.style2_event(direction, self._last_dir)
            self._last_dir = np.where(failsafe, 0, np.where(direction != 0, direction, self._last_dir)).astype(np.int8)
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

        severity = self._severity.push(cr, np.isfinite(cr))
        gate_open = (self._gate <= 0.0) | (severity > self._gate)
        chassis_event &= gate_open & ~failsafe

        self._sm_chassis.reset(failsafe)
        rate_c, mode_c = self._sm_chassis.step(now, chassis_event)
        if _S_SKYHOOK in present:
            # The damper's force acts on the relative rate of now: the law takes the freshest
            # one, while the rate to ground is the (lag-matched) best estimate.
            br_now = np.where(usable[_BR], self._f_boom.rate, np.nan)
            sky = tr.skyhook_rate(bg, br_now, self._default_rate, self._trig_rate, self._sky_gain, self._sky_onoff)
            sky_on = self._is_skyhook & gate_open & ~failsafe & (sky > self._default_rate)
            rate_c = np.where(self._is_skyhook, np.where(sky_on, sky, self._default_rate), rate_c)
            mode_c = np.where(self._is_skyhook, np.where(sky_on, _M_TRIGGERED, _M_DEFAULT), mode_c)

        if self._any_wing:
            usable_cyl = usable[_CY]
            wing_ev = self._uses_wing & ~failsafe & tr.wing_event(
                np.where(usable_cyl, self._f_left.rate, np.nan),
                np.where(usable_cyl, self._f_right.rate, np.nan), self._wing_thr)
            self._sm_wing.reset(failsafe)
            rate_w, mode_w = self._sm_wing.step(now, wing_ev)
            wing_wins = rate_w > rate_c
            rate = np.where(wing_wins, rate_w, rate_c)
            mode = np.where(wing_wins, mode_w, mode_c)
            trig_code = np.where(wing_wins, _TRIG_WING, self._style)
        else:
            rate, mode, trig_code = rate_c, mode_c, self._style
        raised = (mode != _M_DEFAULT) & ~failsafe
        rate = np.where(raised, rate, self._default_rate)
        mode = np.where(failsafe, _M_FAILSAFE, mode)
        current = np.where(raised, rate_to_current(rate), self._default_current)
        # Belt and braces: whatever happened above, a damper only ever sees a finite 0-2 A.
        if not np.all(np.isfinite(current)):
            current = np.nan_to_num(current, nan=CURRENT_MIN_A)
            rate = np.asarray(current_to_rate(current), dtype=np.float64)
        current = np.clip(current, CURRENT_MIN_A, CURRENT_MAX_A)
        trig_code = np.where(raised, trig_code, 0)

        prev = self._prev_mode
        self.trigger_count += ((prev == _M_DEFAULT) | (prev == _M_FAILSAFE)) & (mode == _M_TRIGGERED)
        self.failsafe_count += failsafe & ~self._prev_failsafe
        self._prev_mode = mode
        self._prev_failsafe = failsafe
        self._raised_ticks += raised

        if n == 1:
            trigger: tuple[str, ...] = (TRIGGER_NAMES[trig_code[0]],)
            reason = reason_texts(reason_key(health, failing)) if failsafe[0] else ('',)
        else:
            trigger = tuple(TRIGGER_NAMES[trig_code])
            reason = reason_texts(reason_key(health, failing)) if failsafe.any() else self._no_reasons
        return ControlOutput(
            stamp=now, current=current, damping_rate=rate, mode=mode.astype(np.int64),
            failsafe=failsafe, terrain_severity=severity, gate_open=gate_open,
            chassis_rate_filtered=cr, boom_rate_to_ground_filtered=bg,
            duty_cycle=self._raised_ticks / self._ticks,
            trigger=trigger, failsafe_reason=reason,
            trigger_count=self.trigger_count.copy(), failsafe_count=self.failsafe_count.copy(),
            messages_received=self.messages_received.copy(),
            messages_rejected=self.messages_rejected.copy())
