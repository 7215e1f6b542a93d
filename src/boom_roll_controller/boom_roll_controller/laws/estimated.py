"""Style 'estimated': a semi-active skyhook-angle hybrid on the lag-compensating estimator's
boom angle and rate to ground, with an end-stop gate, an optional pendulum-mode term behind a
terrain gate, an optional lock term (the boom held to a still chassis) and smoothing of the
commanded rate (docs/controller2.md, docs/controller3.md). Parameter groups 'estimated' (the
law) and 'estimator' (estimator_params.py); it also reads the skyhook group.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from boom_roll_common.damper import current_to_rate
from boom_roll_common.samples import DamperMode

from .. import compiled
from .. import law_kernels as lk
from ..estimator import RollEstimator
from ..estimator_params import ESTIMATOR_PARAMETERS
from ..filters import finite
from ..inputs import Input
from ..param_spec import ParamSpec
from ..pendulum_estimator import estimator_for
from ..triggers import skyhook_rate
from .base import B, ControlLaw, F, LawStep, TickInputs

if TYPE_CHECKING:
    from ..params import ControllerParams

MODE_FILTERS = ('lowpass', 'bandpass')
ESTIMATED_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('estimated_angle_gain', float, 0.0, 0.0, 20.0, '1/s',
              "style 'estimated': the desired force is skyhook_gain * (w_bg + this * angle to "
              'ground); 0 = pure skyhook on the estimated rate to ground'),
    ParamSpec('estimated_gate_angle', float, 0.0, 0.0, 0.2, 'rad',
              "style 'estimated': the law acts only while the relative roll predicted "
              'estimated_gate_lookahead ahead, |phi_b + w_b T|, exceeds this (the stops are at '
              '+-2.5 deg = 0.0436 rad); 0 = always'),
    ParamSpec('estimated_gate_lookahead', float, 0.2, 0.0, 2.0, 's',
              "style 'estimated': look-ahead T of the relative-roll gate"),
    ParamSpec('estimated_force_law', bool, False, unit='',
              description="style 'estimated': false = skyhook_mode's law on the estimates; true = "
              'the rate whose yield-dominated MR force matches the desired force: '
              'skyhook_gain * |v_des| / estimated_reference_rate, clipped'),
    ParamSpec('estimated_reference_rate', float, 0.05, 0.001, 1.0, 'rad/s',
              "style 'estimated', force law: relative roll rate at which the table rate holds "
              '(0.075 m/s / damper_lever_arm)'),
    ParamSpec('estimated_min_relative_rate', float, 0.0, 0.0, 0.5, 'rad/s',
              "style 'estimated': no raised rate while |relative roll rate| is below this "
              '(no lock-up at the relative motion\'s reversal)'),
    ParamSpec('estimated_smoothing', float, 0.0, 0.0, 2.0, 's',
              "style 'estimated': first-order time constant on the commanded damping rate (a "
              'force that changes slowly against the 1 Hz wing flex excites it less); 0 = none; '
              'a fail-safe drops to the default rate at once'),
    ParamSpec('estimated_mode_gain', float, 0.0, 0.0, 1e6, 'N*s/m',
              "style 'estimated': pendulum-mode skyhook, the force law's gain on the boom rate to "
              'ground low-passed at estimated_mode_cutoff (the band where the GPS estimate is good '
              'and the lightly damped 0.14 Hz boom mode amplifies the chassis roll); 0 = off'),
    ParamSpec('estimated_mode_cutoff', float, 0.6, 0.02, 5.0, 'Hz',
              "style 'estimated': corner of the two-pole low-pass on the rate of the mode term"),
    ParamSpec('estimated_mode_filter', str, 'lowpass', choices=MODE_FILTERS,
              description="style 'estimated': the mode term's filter on the boom rate to ground: "
              "'lowpass' (two poles at estimated_mode_cutoff) or 'bandpass' (a resonator at "
              'estimated_mode_frequency: zero phase there, attenuating the forced motion above it)'),
    ParamSpec('estimated_mode_frequency', float, 0.14, 0.02, 2.0, 'Hz',
              "style 'estimated', bandpass: centre of the resonator (the boom's pendulum mode)"),
    ParamSpec('estimated_mode_q', float, 1.0, 0.3, 10.0, '1',
              "style 'estimated', bandpass: quality factor of the resonator (bandwidth = "
              'estimated_mode_frequency / this)'),
    ParamSpec('estimated_terrain_ratio', float, 0.0, 0.0, 10.0, '1',
              "style 'estimated': the mode term acts only while the chassis roll's RMS at 1-3 Hz "
              '(its own roll mode, excited by natural ground) exceeds this times its RMS at '
              '0.1-0.7 Hz (a slow, forced roll the passive boom is isolated from); 0 = always'),
    ParamSpec('estimated_free_ratio', float, 1.0, 0.0, 10.0, '1',
              "style 'estimated', with estimated_terrain_ratio > 0: the gate opens also while the "
              "boom's angle to ground at 0.1-0.7 Hz exceeds this times the chassis roll there (the "
              'boom amplifies it: its own mode, or a swing after a bump); 0 = only the terrain test'),
    ParamSpec('estimated_terrain_window', float, 5.0, 0.5, 60.0, 's',
              "style 'estimated': time constant of the terrain gate's power estimates"),
    ParamSpec('estimated_mode_max_current', float, 2.0, 0.0, 2.0, 'A',
              "style 'estimated': the mode term's largest current per damper (small, continuous "
              'torques instead of 2 A pulses that ring the 1 Hz wing flex)'),
    ParamSpec('estimated_mode_cutoff_ratio', float, 0.0, 0.0, 50.0, '1',
              "style 'estimated': the mode term's low-pass corner as this times the estimator "
              "model's pendulum frequency, sqrt((estimator_centering_stiffness + "
              'estimator_gravity_stiffness) / estimator_boom_inertia) / 2 pi (a stiffer '
              'suspension moves the mode and the term with it); 0 = estimated_mode_cutoff'),
    ParamSpec('estimated_mode_damping_ratio', float, 0.0, 0.0, 100.0, '1',
              "style 'estimated': the mode term's gain as a damping ratio of the estimator "
              "model's pendulum: the yield-dominated damper torque asked for is 2 * this * "
              'estimator_boom_inertia * w_p * |rate| (w_p its pendulum frequency, rad/s), the '
              'damper force at 0.075 m/s times estimator_damper_lever_arm; 0 = '
              'estimated_mode_gain'),
    ParamSpec('estimated_lock_rate', float, 0.0, 0.0, 0.5, 'rad/s',
              "style 'estimated': the lock term: while the estimated chassis roll rate's RMS over "
              'estimated_lock_window is below this and the boom rate to ground\'s is above '
              'estimated_lock_ratio times it (a chassis that stands still, the boom swinging on '
              'it), the damper goes to estimated_lock_current whatever the other '
              'terms ask (its force resists the relative motion, which is then the boom\'s own); '
              '0 = off'),
    ParamSpec('estimated_lock_ratio', float, 0.0, 0.0, 100.0, '1',
              "style 'estimated', lock term: it acts only while the estimated boom rate to "
              "ground's RMS exceeds this times the chassis roll rate's (the boom swings on a "
              'still chassis; a slow sine or a reversal of the chassis roll moves the chassis '
              'more than the isolated boom); 0 = the chassis rate test alone'),
    ParamSpec('estimated_lock_window', float, 1.0, 0.05, 10.0, 's',
              "style 'estimated': time constant of the lock term's chassis rate power"),
    ParamSpec('estimated_lock_current', float, 2.0, 0.0, 2.0, 'A',
              "style 'estimated': the lock term's current per damper"),
)
OUTPUTS = ('est_chassis_roll', 'est_chassis_rate', 'est_boom_angle_to_ground',
           'est_boom_rate_to_ground', 'est_mode_gate_open')
TABLE_VELOCITY = 0.075  # m/s, the damper velocity at which the MR table's rates hold
_TRIGGERED, _DEFAULT = int(DamperMode.TRIGGERED), int(DamperMode.DEFAULT)
_CH, _BR = int(Input.CHASSIS), int(Input.BOOM_ROLL)

# The terrain gate's bands as resonators (centre sqrt(f1 f2), k = (f2 - f1) / centre): 1-3 Hz
# around the chassis' roll mode (1.7 Hz), 0.1-0.7 Hz the boom's band (pendulum mode and the
# forced motion the mode term would damp).
_GATE_HI_HZ, _GATE_HI_K = math.sqrt(1.0 * 3.0), 2.0 / math.sqrt(3.0)
_GATE_LO_HZ, _GATE_LO_K = math.sqrt(0.1 * 0.7), 0.6 / math.sqrt(0.07)
_GATE_F = np.array([[_GATE_HI_HZ], [_GATE_LO_HZ], [_GATE_LO_HZ]])
_GATE_K = np.array([[_GATE_HI_K], [_GATE_LO_K], [_GATE_LO_K]])
# the compiled path's: the three first stages' centres and k, then the second stage's
_GATE_F0 = _GATE_F[:, 0].copy()
_GATE_GAIN = np.array([_GATE_HI_K, _GATE_LO_K, _GATE_LO_K, _GATE_HI_K])


def resonator(state: F, x: F, f_dt: F | float, k: F | float) -> tuple[F, F]:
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


class EstimatedState(NamedTuple):
    """What a tick of the law changes (None until its first use)."""

    rate: F | None = None  # N*s/m, the smoothed damping rate of the last tick (n,)
    lf: F | None = None  # (2, n) the mode term's filter (low- or band-pass)
    gate: F | None = None  # (11, n) the terrain gate's filters and powers
    lock: F | None = None  # (rad/s)^2, the lock term's chassis and boom rate powers (2, n)


def _arr(plist: Sequence[ControllerParams], name: str) -> F:
    return np.array([getattr(p, name) for p in plist], dtype=np.float64)


def pendulum_frequency(p: ControllerParams) -> float:
    """Hz, the rigid boom's pendulum frequency in the estimator's model: centring spring and
    gravity against the boom's inertia."""
    k = p.estimator_centering_stiffness + p.estimator_gravity_stiffness
    return math.sqrt(max(k, 0.0) / p.estimator_boom_inertia) / (2.0 * math.pi)


def mode_terms(p: ControllerParams) -> tuple[float, float]:
    """(N*s/m, Hz) the mode term's gain and low-pass corner: estimated_mode_gain and
    estimated_mode_cutoff, or where their ratios are set, derived from the estimator model's
    pendulum (a skyhook of that damping ratio, a corner at that multiple of its frequency)."""
    f_p = pendulum_frequency(p)
    gain, cutoff = p.estimated_mode_gain, p.estimated_mode_cutoff
    if p.estimated_mode_damping_ratio > 0.0:
        # the force law's rate is gain |v| / v_ref and gives a torque of rate * 0.075 m/s * arm
        torque_per_rate = (2.0 * p.estimated_mode_damping_ratio * p.estimator_boom_inertia
                           * 2.0 * math.pi * f_p)
        gain = (torque_per_rate * p.estimated_reference_rate
                / (TABLE_VELOCITY * p.estimator_damper_lever_arm))
    if p.estimated_mode_cutoff_ratio > 0.0:
        cutoff = p.estimated_mode_cutoff_ratio * f_p
    return gain, cutoff


class EstimatedLaw(ControlLaw):
    """See the module docstring. Owns the estimator, which the samples and commands feed."""

    key = 'estimated'
    parameter_groups = (('estimated', ESTIMATED_PARAMETERS), ('estimator', ESTIMATOR_PARAMETERS))
    outputs = OUTPUTS
    _est: RollEstimator | None = None

    @classmethod
    def inputs(cls, p: ControllerParams) -> frozenset[Input]:
        return frozenset((Input.CHASSIS, Input.BOOM_ROLL))

    def configure(self, plist: Sequence[ControllerParams], mask: B) -> None:
        n = self.n = len(plist)
        if not hasattr(self, '_chassis_last'):
            self._chassis_last = np.zeros(n)  # rad, the latest valid chassis roll (terrain gate)
            self._mode_key: tuple[str, ...] = tuple(p.estimated_mode_filter for p in plist)
        self._mask = mask
        self._sky_gain = _arr(plist, 'skyhook_gain')
        self._sky_onoff = np.array([p.skyhook_mode == 'onoff' for p in plist])
        est_args = (_arr(plist, 'estimator_latency'), _arr(plist, 'estimator_process_noise'),
                    _arr(plist, 'estimator_meas_noise'), _arr(plist, 'estimator_pot_bandwidth'),
                    np.array([p.estimator_track == 'boom' for p in plist]))
        self._angle_gain = _arr(plist, 'estimated_angle_gain')
        self._gate_angle = _arr(plist, 'estimated_gate_angle')
        self._look = _arr(plist, 'estimated_gate_lookahead')
        self._force = np.array([p.estimated_force_law for p in plist])
        self._ref = _arr(plist, 'estimated_reference_rate')
        self._vmin = _arr(plist, 'estimated_min_relative_rate')
        self._smooth = _arr(plist, 'estimated_smoothing')
        gain, cutoff = np.array([mode_terms(p) for p in plist], dtype=np.float64).reshape(-1, 2).T
        self._mode_gain = gain
        self._mode_w = 2.0 * math.pi * cutoff
        self._mode_bp = np.array([p.estimated_mode_filter == 'bandpass' for p in plist])
        self._mode_f0 = _arr(plist, 'estimated_mode_frequency')
        self._mode_k = 1.0 / _arr(plist, 'estimated_mode_q')
        self._terrain_ratio = _arr(plist, 'estimated_terrain_ratio')
        self._terrain_tau = _arr(plist, 'estimated_terrain_window')
        self._free_ratio = _arr(plist, 'estimated_free_ratio')
        default_rate = np.array([p.default_rate for p in plist])
        self._mode_max = np.maximum(
            np.asarray(current_to_rate(_arr(plist, 'estimated_mode_max_current')), dtype=np.float64),
            default_rate)
        self._lock_rate = _arr(plist, 'estimated_lock_rate')
        self._lock_tau = _arr(plist, 'estimated_lock_window')
        self._lock_ratio = _arr(plist, 'estimated_lock_ratio')
        self._lock_c = np.asarray(current_to_rate(_arr(plist, 'estimated_lock_current')),
                                  dtype=np.float64)
        self._any_lock = bool((mask & (self._lock_rate > 0.0)).any())
        self._any_mode = bool((mask & (self._mode_gain > 0.0)).any())
        self._est = estimator_for(self._est, bool(mask.any()), plist, est_args)
        mode_key = tuple(p.estimated_mode_filter for p in plist)
        self._mode_changed = mode_key != self._mode_key
        self._mode_key = mode_key
        self._configure_compiled()

    def _configure_compiled(self) -> None:
        """The compiled path's packed parameters (law_kernels); its coefficients restart."""
        # 'compiled' or 'numpy' (compiled.py): the same floats either way
        self._backend = compiled.resolve_backend()
        self._any_terrain = bool((self._terrain_ratio > 0.0).any())
        self._any_smooth = bool((self._smooth > 0.0).any())
        self._end_par = np.stack([self._angle_gain, self._sky_gain, self._ref, self._vmin,
                                  self._gate_angle, self._look])
        self._lock_par = np.stack([self._lock_rate, self._lock_ratio, self._lock_c])
        self._zeros = np.zeros((11, self.n))
        self._coef: tuple[float, lk.Coefficients] | None = None

    def initial(self) -> EstimatedState:
        return EstimatedState()

    def adapt(self, state: EstimatedState) -> EstimatedState:
        # the other filter's state means something else: restart the mode term's
        return state._replace(lf=None) if self._mode_changed else state

    @property
    def estimator(self) -> RollEstimator:
        assert self._est is not None  # configure made it: some case runs the law
        return self._est

    def on_chassis(self, stamp: float, roll: F, good: B, stale: F) -> None:
        self.estimator.on_gps(stamp, roll, good, stale)
        self._chassis_last = np.where(good, roll, self._chassis_last)

    def on_boom(self, stamp: float, roll: F, rate: F, good: B, stale: F) -> None:
        self.estimator.on_pot(stamp, roll, rate, good, stale)

    def on_command(self, current: F) -> None:
        self.estimator.on_command(current)  # the model estimator's torque input

    def rate(self, state: EstimatedState, inp: TickInputs) -> LawStep:
        values = self.estimator.estimate(inp.now)
        if self._backend == 'compiled':
            return self._rate_compiled(state, inp, values)
        return self._rate_numpy(state, inp, values)

    def _outputs(self, values: tuple[F, F, F, F], mode_open: B | None, failsafe: B) -> dict[str, F | B]:
        out: dict[str, F | B] = dict(zip(OUTPUTS, (np.where(self._mask, v, np.nan) for v in values),
                                         strict=False))
        out['est_mode_gate_open'] = (np.zeros(self.n, bool) if mode_open is None
                                     else self._mask & (self._mode_gain > 0.0) & ~failsafe & mode_open)
        return out

    def _coefficients(self, dt: float) -> lk.Coefficients:
        """The compiled path's transcendentals for `dt`, kept while dt repeats."""
        if self._coef is None or self._coef[0] != dt:
            self._coef = (dt, lk.coefficients(dt, self._mode_f0, self._mode_w, self._terrain_tau,
                                              self._lock_tau, self._smooth, _GATE_F0, _GATE_HI_HZ))
        return self._coef[1]

    def _rate_compiled(self, state: EstimatedState, inp: TickInputs, values: tuple[F, F, F, F]) -> LawStep:
        """The tick on law_kernels: the numpy path's floats (`_rate_numpy`)."""
        est, co, z2 = self.estimator, self._coefficients(inp.dt), self._zeros[:2]
        dflt, fs, m, go = inp.default_rate, inp.failsafe, self._mask, inp.gate_open
        _, e_ch_rate, e_ang, e_rate = values
        wb = est.b_rate
        er, ok_e, on = lk.endstop(e_rate, e_ang, wb, est.b_angle, inp.usable[_CH], inp.usable[_BR],
                                  go, fs, m, dflt, inp.triggered_rate, self._end_par,
                                  self._sky_onoff, self._force)
        lf, gate, mode_open = state.lf, state.gate, None
        if self._any_mode:
            mode_open = ok_e
            if self._any_terrain:
                gate, terrain = lk.terrain(self._zeros if gate is None else gate, ok_e, self._chassis_last,
                                           e_ang, co.g_gate, _GATE_GAIN, co.e_terrain,
                                           self._terrain_ratio, self._free_ratio)
                mode_open = ok_e & terrain
            lf, er, on = lk.mode(z2 if lf is None else lf, ok_e, e_rate, wb, er, mode_open, self._mode_bp,
                                 co.g_mode, self._mode_k, co.e_mode, self._mode_gain, self._ref,
                                 dflt, self._mode_max, on, m, go, fs)
        lock, smooth = state.lock, state.rate is not None and self._any_smooth
        rate, raised, srate, new_lock = lk.finish(
            er, on, ok_e, z2 if lock is None else lock, lock is not None, self._any_lock,
            np.stack([e_ch_rate, e_rate]) if self._any_lock else z2, co.e_lock, self._lock_par,
            state.rate if state.rate is not None else dflt, smooth, co.e_smooth, self._smooth, m, go,
            fs, dflt)
        return LawStep(rate, np.where(raised, _TRIGGERED, _DEFAULT),
                       EstimatedState(srate, lf, gate, new_lock if self._any_lock else lock),
                       self._outputs(values, mode_open, fs))

    def _rate_numpy(self, state: EstimatedState, inp: TickInputs, values: tuple[F, F, F, F]) -> LawStep:
        est = self.estimator
        dflt, failsafe, m = inp.default_rate, inp.failsafe, self._mask
        _, e_ch_rate, e_ang, e_rate = values
        # Semi-active skyhook-angle hybrid on the estimates: desired force ~ gain * (w_bg +
        # k_theta * theta_bg); the damper gives it when it resists the relative motion of now
        # (the pot tracker's rate), clipped to the MR range.
        v_des = e_rate + self._angle_gain * e_ang
        ok_e = inp.usable[_CH] & inp.usable[_BR] & np.isfinite(v_des) & np.isfinite(est.b_rate)
        wb = est.b_rate
        er = skyhook_rate(np.where(ok_e, v_des, np.nan), wb, dflt, inp.triggered_rate,
                          self._sky_gain, self._sky_onoff)
        with np.errstate(invalid='ignore'):
            # yield-dominated MR force ~ c(I) * v_ref whatever the velocity: the rate whose
            # force is the desired one is proportional to |v_des|, not to v_des / v_rel
            force = np.where(v_des * wb > 0.0, np.clip(
                self._sky_gain * np.abs(v_des) / self._ref, dflt, inp.triggered_rate), dflt)
            er = np.where(self._force, finite(force), er)
            er = np.where(np.abs(wb) > self._vmin, er, dflt)
        # end-stop gate: act only when the relative roll heads for the stops
        near = (self._gate_angle <= 0.0) | (np.abs(est.b_angle + est.b_rate * self._look)
                                            > self._gate_angle)
        e_on = m & inp.gate_open & ~failsafe & ok_e & near & (er > dflt)
        er = np.where(e_on, er, dflt)
        lf, gate, mode_open = state.lf, state.gate, None
        if self._any_mode:
            er, lf, gate, mode_open = self._mode_term(inp, state, e_rate, e_ang, wb, ok_e, er)
            e_on = m & inp.gate_open & ~failsafe & (er > dflt)
        lock = state.lock
        if self._any_lock:
            er, lock = self._lock_term(lock, inp.dt, np.stack([e_ch_rate, e_rate]), ok_e, er)
            e_on = m & inp.gate_open & ~failsafe & (er > dflt)
        if state.rate is not None and (self._smooth > 0.0).any():
            with np.errstate(divide='ignore', invalid='ignore'):
                k = np.where(self._smooth > 0.0, 1.0 - np.exp(-inp.dt / self._smooth), 1.0)
            er = state.rate + (er - state.rate) * k
            e_on = m & ~failsafe & (er > dflt * (1.0 + 1e-9))
        return LawStep(np.where(e_on, er, dflt), np.where(e_on, _TRIGGERED, _DEFAULT),
                       EstimatedState(np.where(failsafe, dflt, er), lf, gate, lock),
                       self._outputs(values, mode_open, failsafe))

    def _lock_term(self, lock: F | None, dt: float, rates: F, ok_e: B, er: F) -> tuple[F, F]:
        """The lock term: estimated_lock_current where the estimated chassis roll rate's mean
        power (first-order over estimated_lock_window) is below estimated_lock_rate squared and
        the boom rate to ground's is above estimated_lock_ratio squared times it; restarted
        as a moving chassis where the estimate is not usable. The larger of it and `er`.
        Returns (rate, the powers (2, n): chassis, boom)."""
        big = np.stack([self._lock_rate ** 2 * 4.0, np.zeros(self.n)])  # a restart: no lock
        if lock is None:
            lock = big
        k = 1.0 - np.exp(-dt / self._lock_tau)
        x = np.where(ok_e, rates, 0.0)
        lock = np.where(ok_e, lock + (x * x - lock) * k, big)
        on = (ok_e & (self._lock_rate > 0.0) & (lock[0] < self._lock_rate ** 2)
              & (lock[1] >= self._lock_ratio ** 2 * lock[0]))
        return np.where(on, np.maximum(er, self._lock_c), er), lock

    def _mode_term(self, inp: TickInputs, st: EstimatedState, e_rate: F, e_ang: F, wb: F, ok_e: B,
                   er: F) -> tuple[F, F, F | None, B]:
        """Pendulum-mode skyhook (docs/controller2.md): the force law on the boom's rate to
        ground low-passed (two first-order stages at estimated_mode_cutoff) or band-passed
        (a resonator at estimated_mode_frequency), where the GPS estimate is good and the
        boom's 0.14 Hz mode is what amplifies the chassis roll; the larger of it and the
        end-stop term `er`. Returns (rate, the filter state (2, n), the terrain gate's state
        (11, n) or None when no case gates, where the term may act: its estimate usable and
        its gate open or off (n,))."""
        lf = st.lf
        dt = inp.dt
        x = np.where(ok_e, e_rate, 0.0)
        if lf is None:
            lf = np.zeros((2, self.n))
        # restart from zero where the estimate is not usable: a fail-safe leaves nothing behind
        if self._mode_bp.all():
            (s1, s2), v = resonator(lf, x, self._mode_f0 * dt, self._mode_k)
        else:
            k = 1.0 - np.exp(-self._mode_w * dt)
            s1 = lf[0] + (x - lf[0]) * k
            s2 = lf[1] + (s1 - lf[1]) * k
            v = s2
            if self._mode_bp.any():
                bp, v_bp = resonator(lf, x, self._mode_f0 * dt, self._mode_k)
                s1, s2 = np.where(self._mode_bp, bp, np.stack([s1, s2]))
                v = np.where(self._mode_bp, v_bp, v)
        s1, s2, v = (np.where(ok_e, a, 0.0) for a in (s1, s2, v))
        gate, terrain = st.gate, ok_e
        if self._any_terrain:
            gate, terrain = self._terrain_gate(gate, dt, ok_e, e_ang)
        with np.errstate(invalid='ignore'):
            c = np.clip(self._mode_gain * np.abs(v) / self._ref, inp.default_rate, self._mode_max)
            c = np.where(ok_e & terrain & (v * wb > 0.0) & (self._mode_gain > 0.0), c,
                         inp.default_rate)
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
        n = self.n
        if gate is None:
            gate = np.zeros((11, n))
        x = np.where(ok_e, self._chassis_last, 0.0)
        # rows 0-5: the chassis 1-3 Hz (first stage), chassis and boom 0.1-0.7 Hz resonators,
        # stepped together; 6-7 the 1-3 Hz second stage (steeper skirts); 8-10 the powers
        three, y3 = resonator(gate[0:6].reshape(2, 3, n), np.stack([x, x, np.where(ok_e, e_ang, 0.0)]),
                              _GATE_F * dt, _GATE_K)
        hi2, y_hi = resonator(gate[6:8], y3[0], _GATE_HI_HZ * dt, _GATE_HI_K)
        k = 1.0 - np.exp(-dt / self._terrain_tau)
        p = gate[8:11] + (np.stack([y_hi, y3[1], y3[2]]) ** 2 - gate[8:11]) * k
        new = np.where(ok_e, np.concatenate([three.reshape(6, n), hi2, p]), 0.0)
        p_hi, p_lo, p_bo = new[8:11]
        ratio, free = self._terrain_ratio, self._free_ratio
        return new, ((ratio <= 0.0) | (p_hi > ratio ** 2 * p_lo)
                     | ((free > 0.0) & (p_bo > free ** 2 * p_lo)))
