"""The controller core: samples in, one damper command per control tick out.

Vectorised over cases: Controller(params) runs one case (the node), Controller([p0, p1, ...])
runs a batch (the batch simulator) with the same code; every per-case quantity is an array
(n_cases,). Time is an argument: sample stamps and `now` are float seconds; the core never
reads a clock. Samples are filtered as they arrive (at the sensor rate); triggers, fail-safe
and the state machines run at `step(now)`, which uses every sample passed in before it.
Everything a tick changes is one `TickState` value: `step` computes the next one and keeps it,
`peek` computes the same from the current one and drops it.

Each case runs its style's control law (laws/, the table LAWS): the tick computes what all
share (input health and fail-safe, the filtered signals, terrain severity), hands them to
every law some case runs and then to the overlays (laws.OVERLAYS), and turns the rate each
case's law gave into a current, counters and the output. The core names no style.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from boom_roll_common.damper import rate_to_current
from boom_roll_common.samples import BoomSample, ChassisSample, DamperMode, HeightsSample, SensorSample

from . import compiled
from .errors import InputShapeError, ParameterError
from .filters import FILTER_SPECS, AngleRateFilter, History, RollingStd, WindowState
from .height_errors import sensor_errors
from .inputs import (
    Health,
    Input,
    boom_code,
    boom_codes,
    chassis_code,
    chassis_codes,
    reason_key,
    reason_texts,
)
from .laws import OVERLAYS, ControlLaw, Overlay, TickInputs, law_for
from .output import ControlOutput as ControlOutput
from .params import ControllerParams
from .tick_parts import finish, health

F = npt.NDArray[np.float64]
B = npt.NDArray[np.bool_]
Ints = npt.NDArray[np.int64]

# Plain ints in the hot path: Enum attribute access costs more than the numpy work on one case.
_OK = int(Health.OK)
_M_DEFAULT = int(DamperMode.DEFAULT)
_NO_SAMPLE, _NOT_FINITE = int(Health.NO_SAMPLE), int(Health.NOT_FINITE)
_BACKWARDS, _BAD_SHAPE, _MISSING_SENSOR = (int(Health.BACKWARDS), int(Health.BAD_SHAPE),
                                          int(Health.MISSING_SENSOR))
_CH, _BR, _CY, _HE = int(Input.CHASSIS), int(Input.BOOM_ROLL), int(Input.CYLINDERS), int(Input.HEIGHTS)
_CH_ONLY, _BOOM_INPUTS, _HE_ONLY = (_CH,), (_BR, _CY), (_HE,)


_N_INPUTS = len(Input)
_PLAIN_TYPES = frozenset((float, bool))


def _plain_ok(*codes: Ints | int) -> bool:
    """Whether `codes` are one case's plain Health ints, all OK: then a sample adds nothing to
    the rejected count, and no ufunc needs to say so."""
    return all(type(c) is int and c == _OK for c in codes)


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
    severity: WindowState
    prev_mode: Ints  # DamperMode of the last tick
    prev_failsafe: B
    raised_ticks: Ints  # ticks above the default rate (duty cycle)
    trigger_count: Ints  # ticks that went to triggered from default or fail-safe
    failsafe_count: Ints  # ticks that entered fail-safe
    laws: Mapping[str, Any]  # each running law's and overlay's state, by its key


class Controller:
    """Semi-active damping for one or many cases, each case by its style's control law (see
    the module docstring and laws/)."""

    # Set by set_params (the first call creates them, later calls update them).
    _params: tuple[ControllerParams, ...]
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
        self._backend = compiled.resolve_backend()  # of the tick's shared parts (tick_parts)
        self._rows = np.arange(n)
        self._shape = (n,)
        self._ones = np.ones(n)
        # one case's samples of plain floats are checked without numpy (inputs.chassis_code):
        # their codes are these shared arrays, read-only as every stored code is
        self._codes = tuple(np.full(n, int(h), dtype=np.int64) for h in Health)
        self._goods = tuple(c == _OK for c in self._codes)
        self._default_mode = np.full(n, _M_DEFAULT, dtype=np.int64)
        for c in (*self._codes, *self._goods, self._default_mode):
            c.flags.writeable = False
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
        self._laws: dict[type[ControlLaw], ControlLaw] = {}
        self._law_masks: list[tuple[ControlLaw, B]] = []
        self._overlay_runs: list[tuple[Overlay, int, bool]] = []
        # one dict lookup on the exact type per sample (on_sample)
        self._handlers: dict[type, Callable[[Any], None]] = {
            ChassisSample: self.on_chassis, BoomSample: self.on_boom, HeightsSample: self.on_heights}
        self._overlays: dict[type[Overlay], Overlay] = {}
        self.set_params(plist)
        zi = np.zeros(n, dtype=np.int64)
        self._state = TickState(
            arrival=Arrival((-math.inf,) * _N_INPUTS, (np.full(n, -np.inf),) * _N_INPUTS,
                            (np.full(n, _NO_SAMPLE, dtype=np.int64),) * _N_INPUTS),
            ticks=0, last_now=-math.inf, severity=self._severity.initial(),
            prev_mode=np.full(n, _M_DEFAULT, dtype=np.int64), prev_failsafe=np.zeros(n, dtype=bool),
            raised_ticks=zi, trigger_count=zi, failsafe_count=zi, laws=self._law_states({}))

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

    def law(self, style: str) -> ControlLaw | None:
        """The law object that runs the cases of `style` (None while no case runs it)."""
        return self._laws.get(law_for(style))

    def set_params(self, params: ControllerParams | Sequence[ControllerParams]) -> None:
        """Apply new parameters, keeping filter, law and trigger state where they still apply.

        A change of `filter` restarts the filters, of `severity_window` the severity estimate;
        a law that no case runs any more is dropped with its state; each law keeps or restarts
        its own state (laws/).
        """
        plist = [params] if isinstance(params, ControllerParams) else list(params)
        if len(plist) != self.n_cases:
            raise ParameterError(f'set_params needs {self.n_cases} cases, got {len(plist)}')
        if {p.control_rate for p in plist} != {plist[0].control_rate} or (
                hasattr(self, '_params') and plist[0].control_rate != self._params[0].control_rate):
            raise ParameterError('parameter control_rate cannot change on a running controller')
        self._params = tuple(plist)
        self._default_rate = np.array([p.default_rate for p in plist])
        self._default_current = np.asarray(rate_to_current(self._default_rate), dtype=np.float64)
        self._trig_rate = np.array([p.triggered_rate for p in plist])
        self._stale = np.array([p.stale_timeout for p in plist], dtype=np.float64)
        self._gate = np.array([p.severity_gate for p in plist], dtype=np.float64)
        self._no_reasons = ('',) * self.n_cases
        self._configure_laws(plist)
        self._configure_filters(plist)
        self._heights_map.clear()

    def _configure_laws(self, plist: Sequence[ControllerParams]) -> None:
        """One law object per law class some case runs, and the overlays; the inputs every
        case needs; the trigger name codes."""
        classes = [law_for(p.style) for p in plist]
        laws: dict[type[ControlLaw], ControlLaw] = {}
        self._law_masks = []
        for cls in dict.fromkeys(classes):
            mask = np.array([c is cls for c in classes])
            law = self._laws.get(cls)
            if law is None:
                law = cls(plist, mask)
            else:
                law.configure(plist, mask)
            laws[cls] = law
            self._law_masks.append((law, mask))
        self._laws = laws
        need = np.zeros((_N_INPUTS, self.n_cases), dtype=bool)
        for i, p in enumerate(plist):
            need[[int(x) for x in classes[i].inputs(p)], i] = True
        # Trigger names as in DamperCommand.trigger: code 0 = none, then the cases' laws' and
        # the overlays' names.
        names = [cls.trigger(p) for cls, p in zip(classes, plist, strict=True)]
        table = ['', *dict.fromkeys(n for n in (*names, *(o.key for o in OVERLAYS)) if n)]
        self._trigger_names = np.array(table, dtype=object)
        self._trigger_code = np.array([table.index(n) for n in names], dtype=np.int64)
        self._overlay_runs = []
        for ocls in OVERLAYS:
            omask = np.array([ocls.active(p) for p in plist])
            overlay = self._overlays.get(ocls) or ocls()
            overlay.configure(plist, omask)
            self._overlays[ocls] = overlay
            self._overlay_runs.append((overlay, table.index(ocls.key), bool(omask.any())))
            for i, p in enumerate(plist):
                if omask[i]:
                    need[[int(x) for x in ocls.inputs(p)], i] = True
        self._need = need
        if hasattr(self, '_state'):
            self._state = self._state._replace(laws=self._law_states(self._state.laws))

    def _law_states(self, old: Mapping[str, Any]) -> dict[str, Any]:
        """The state of every running law and overlay: its old one, adapted to its new
        parameters, or its initial one."""
        states: dict[str, Any] = {}
        for obj in (*self._laws.values(), *self._overlays.values()):
            states[obj.key] = obj.adapt(old[obj.key]) if obj.key in old else obj.initial()
        return states

    def _configure_filters(self, plist: Sequence[ControllerParams]) -> None:
        specs = [FILTER_SPECS[p.filter] for p in plist]
        self._lag_angle = np.array([f.angle_lag_samples() for f in specs])
        self._lag_rate_diff = np.array([f.rate_lag_samples(False) for f in specs])
        self._lag_rate_meas = np.array([f.rate_lag_samples(True) for f in specs])
        self._lag_match = np.array([p.lag_match for p in plist])
        self._any_lag_match = bool(self._lag_match.any())
        self._latency = np.array([p.chassis_latency for p in plist], dtype=np.float64)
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

    # ----------------------------------------------------------------- samples
    def _vec(self, x: Any, what: str) -> F:
        if type(x) is np.ndarray and x.dtype == np.float64 and x.shape == self._shape:
            return x  # a batch's own arrays: no conversion (this runs ~10 times per sample)
        if type(x) is float:
            return self._ones * x  # one case's floats: one ufunc, not np.full (x * 1.0 is x)
        a = np.asarray(x, dtype=np.float64)
        if a.ndim == 0:
            return np.full(self.n_cases, float(a))
        if a.shape != (self.n_cases,):
            raise InputShapeError(f'{what}: shape {a.shape}, expected () or ({self.n_cases},)')
        return a

    def _flag(self, x: Any, what: str) -> B:
        if type(x) is np.ndarray and x.dtype == np.bool_ and x.shape == self._shape:
            return x
        if type(x) is bool:
            return self._ones > 0.0 if x else self._ones < 0.0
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

    def _plain(self, *values: Any) -> bool:
        """One case whose sample fields are plain floats and bools (the node's, the replay's)."""
        return self.n_cases == 1 and all(map(_PLAIN_TYPES.__contains__, map(type, values)))

    def _accept(self, inputs: Sequence[int], stamp: float, codes: Sequence[Ints | int]) -> list[B]:
        """Record an accepted stamp and its inputs' health codes (arrays (n,), or one case's
        Health ints: the plain path, whose arrays are shared and its good masks too); returns,
        per input, which cases' samples are good."""
        st = self._state
        a = st.arrival
        code, last_good, last_stamp = list(a.code), list(a.last_good), list(a.last_stamp)
        goods = []
        for inp, c in zip(inputs, codes, strict=True):
            if isinstance(c, int):
                good = self._goods[c]
                if c == _OK:  # (np.where(good, stamp, ...) on one good case, one ufunc fewer)
                    last_good[inp] = self._ones * stamp
                c = self._codes[c]
            else:
                good = c == _OK
                last_good[inp] = np.where(good, stamp, last_good[inp])
            goods.append(good)
            code[inp] = c
            last_stamp[inp] = stamp
        # (the constructor, not _replace: this runs once per sample)
        self._state = TickState(Arrival(tuple(last_stamp), tuple(last_good), tuple(code)), *st[1:])
        return goods

    def on_chassis(self, s: ChassisSample) -> None:
        """Take a chassis sample (roll rad, roll_rate rad/s or NaN = differentiate roll)."""
        self.messages_received += 1
        roll = self._vec(s.roll, 'ChassisSample.roll')
        rate = self._vec(s.roll_rate, 'ChassisSample.roll_rate')
        valid = None if self._plain(s.roll, s.roll_rate, s.valid) else self._flag(s.valid, 'ChassisSample.valid')
        stamp, ok, newer = self._arrive(_CH_ONLY, s.stamp)
        if not ok:
            self.messages_rejected += 1
            return
        code: Ints | int = (chassis_code(float(s.roll), float(s.roll_rate), bool(s.valid)) if valid is None
                            else chassis_codes(roll, rate, valid))
        good, = self._accept(_CH_ONLY, stamp, (code,))
        if not _plain_ok(code):
            self.messages_rejected += ~good
        if newer:
            self._f_chassis.update(stamp, roll, rate, good, self._stale)
            for law in self._laws.values():
                law.on_chassis(stamp, roll, good, self._stale)
            self._chassis_measured = np.where(good, np.isfinite(rate), self._chassis_measured)

    def on_boom(self, s: BoomSample) -> None:
        """Take a boom sample: relative roll (rad, rate rad/s or NaN) and cylinder extensions (m, m/s or NaN)."""
        self.messages_received += 1
        raw = (s.left_cylinder_extension, s.left_cylinder_rate, s.right_cylinder_extension,
               s.right_cylinder_rate)
        flags = None
        if self._plain(s.roll, s.roll_rate, *raw, s.roll_valid, s.cylinders_valid):
            # one case's six floats: one array, a (1,) row each (six ufuncs otherwise)
            roll, rate, lx, lv, rx, rv = np.array((s.roll, s.roll_rate, *raw), dtype=np.float64)[:, None]
        else:
            roll = self._vec(s.roll, 'BoomSample.roll')
            rate = self._vec(s.roll_rate, 'BoomSample.roll_rate')
            lx = self._vec(s.left_cylinder_extension, 'BoomSample.left_cylinder_extension')
            lv = self._vec(s.left_cylinder_rate, 'BoomSample.left_cylinder_rate')
            rx = self._vec(s.right_cylinder_extension, 'BoomSample.right_cylinder_extension')
            rv = self._vec(s.right_cylinder_rate, 'BoomSample.right_cylinder_rate')
            flags = (self._flag(s.roll_valid, 'BoomSample.roll_valid'),
                     self._flag(s.cylinders_valid, 'BoomSample.cylinders_valid'))
        stamp, ok, newer = self._arrive(_BOOM_INPUTS, s.stamp)
        if not ok:
            self.messages_rejected += 1
            return
        codes: tuple[Ints | int, Ints | int] = (
            boom_code(float(s.roll), float(s.roll_rate), tuple(float(x) for x in raw),
                      bool(s.roll_valid), bool(s.cylinders_valid)) if flags is None
            else boom_codes(roll, rate, (lx, lv, rx, rv), *flags))
        roll_good, cyl_good = self._accept(_BOOM_INPUTS, stamp, codes)
        if not _plain_ok(*codes):
            # A machine without string pots sends cylinders_valid false: only count it if used.
            self.messages_rejected += ~roll_good | (~cyl_good & self._need[_CY])
        if newer:
            self._f_boom.update(stamp, roll, rate, roll_good, self._stale)
            for law in self._laws.values():
                law.on_boom(stamp, roll, rate, roll_good, self._stale)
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
        # every case the same heights: one case's a view (cheaper than broadcast_to)
        if h.ndim == 1 and h.shape == (k,):
            h = h[None, :] if n == 1 else np.broadcast_to(h, (n, k))
        if v.ndim == 1 and v.shape == (k,):
            v = v[None, :] if n == 1 else np.broadcast_to(v, (n, k))
        if h.shape != (n, k) or v.shape != (n, k):
            code = np.full(n, _BAD_SHAPE, dtype=np.int64)
        else:
            code, self._left_err, self._right_err = sensor_errors(
                self._backend, h, v, target, *self._sensor_index(names), self._left_err, self._right_err)
        good, = self._accept(_HE_ONLY, stamp, (code,))
        self.messages_rejected += ~good

    def on_sample(self, s: SensorSample) -> None:
        """Take any sensor sample: on_chassis, on_boom or on_heights by its type (a subclass
        too). Raises InputShapeError for anything else."""
        handler = self._handlers.get(type(s))
        if handler is None:
            handler = next((h for t, h in self._handlers.items() if isinstance(s, t)), None)
            if handler is None:
                raise InputShapeError(f'on_sample: {type(s).__name__} is no sensor sample '
                                      '(ChassisSample, BoomSample, HeightsSample)')
        handler(s)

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
        for law in self._laws.values():
            law.on_command(out.current)
        self._state = state
        return out

    def _inputs(self, now: float, st: TickState) -> tuple[TickInputs, Arrival, Ints, B, F, Any]:
        """The tick's inputs from state `st`: (them, the arrival after the tick, the health of
        every input, the inputs failing a case's needs, the terrain severity and its state)."""
        arrival = st.arrival
        if now < st.last_now:
            # The clock went back (sim restart, bag loop): nothing received so far is known to
            # be fresh any more; inputs count as not received until new samples arrive, and
            # the first of those is not "backwards".
            never = np.full(self.n_cases, -np.inf)
            arrival = Arrival((-math.inf,) * _N_INPUTS, (never,) * _N_INPUTS, arrival.code)
        b_angle, b_rate = self._boom_aligned(arrival.last_stamp[_CH])
        h = health(self._backend, now, arrival.last_good, arrival.code, self._stale, self._need,
                   self._f_chassis.rate, b_rate)
        if h.ahead_code is not None:
            arrival = Arrival(arrival.last_stamp, arrival.last_good, tuple(h.ahead_code))
        severity, sev_state = self._severity.advance(st.severity, h.chassis_rate, h.chassis_rate_ok)
        gate_open = (self._gate <= 0.0) | (severity > self._gate)
        dt = now - st.last_now if math.isfinite(st.last_now) and now > st.last_now else 0.0
        inp = TickInputs(now, dt, h.usable, h.failsafe, gate_open, h.chassis_rate, h.boom_rate,
                         h.rate_to_ground, b_angle, self._f_chassis, self._f_boom, self._f_left,
                         self._f_right, self._left_err, self._right_err, self._default_rate,
                         self._trig_rate)
        return inp, arrival, h.health, h.failing, severity, sev_state

    def _tick(self, now: float, st: TickState) -> tuple[ControlOutput, TickState]:
        """The tick at `now` from state `st`: (its output, the state after it). Changes nothing."""
        inp, arrival, health, failing, severity, sev_state = self._inputs(now, st)
        failsafe = inp.failsafe
        # Each law computes over all cases; each case takes its own law's rate and mode.
        rate, mode = self._default_rate, self._default_mode
        states: dict[str, Any] = dict(st.laws)
        values: dict[str, Any] = {}
        for law, mask in self._law_masks:
            step = law.rate(st.laws[law.key], inp)
            if len(self._law_masks) == 1:  # one law runs every case: its arrays, read only
                rate, mode = step.rate, step.mode
            else:
                rate, mode = np.where(mask, step.rate, rate), np.where(mask, step.mode, mode)
            states[law.key] = step.state
            if step.values:
                values.update(step.values)
        code = self._trigger_code
        for overlay, ocode, active in self._overlay_runs:
            if active:
                rate, mode, wins, states[overlay.key] = overlay.apply(st.laws[overlay.key], inp, rate, mode)
                code = np.where(wins, ocode, code)
        done = finish(self._backend, rate, mode, failsafe, self._default_rate, self._default_current,
                      code, st.prev_mode, st.prev_failsafe, st.raised_ticks, st.trigger_count,
                      st.failsafe_count, st.ticks + 1)
        code = done.code
        new = TickState(arrival, st.ticks + 1, now, sev_state, done.mode, failsafe, done.raised_ticks,
                        done.trigger_count, done.failsafe_count, states)
        if self.n_cases == 1:
            trigger: tuple[str, ...] = (self._trigger_names[code[0]],)
            reason = reason_texts(reason_key(health, failing)) if failsafe[0] else ('',)
        else:
            trigger = tuple(self._trigger_names[code])
            reason = reason_texts(reason_key(health, failing)) if failsafe.any() else self._no_reasons
        out = ControlOutput(
            stamp=now, current=done.current, damping_rate=done.rate, mode=done.mode,
            failsafe=failsafe, terrain_severity=severity, gate_open=inp.gate_open,
            chassis_rate_filtered=inp.chassis_rate, boom_rate_to_ground_filtered=inp.boom_rate_to_ground,
            duty_cycle=done.duty_cycle,
            trigger=trigger, failsafe_reason=reason,
            trigger_count=done.trigger_count.copy(), failsafe_count=done.failsafe_count.copy(),
            messages_received=self.messages_received.copy(),
            messages_rejected=self.messages_rejected.copy(), law_values=values)
        return out, new
