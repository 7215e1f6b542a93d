"""Controller parameters: one table of specs (names, types, ranges, units) that both the core
validation and the ROS node's ParameterDescriptors come from, the frozen ControllerParams, and
the loader for ROS params YAML files (config/controller*.yaml)."""
from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import yaml

from boom_roll_common.damper import RATE_MAX_NS_M, RATE_MIN_NS_M, current_to_rate

from .errors import ParameterError

STYLES = ('constant', 'wing', '2', '3', '4', '5', '6', 'skyhook', 'estimated')
CHASSIS_STYLES = ('2', '3', '4', '5', '6', 'skyhook')
FILTERS = ('ma5', 'lowlag')
SKYHOOK_MODES = ('onoff', 'continuous')
ESTIMATOR_TRACKS = ('boom', 'chassis')
MODE_FILTERS = ('lowpass', 'bandpass')
ESTIMATOR_MODELS = ('kinematic', 'pendulum')
# Names a ROS params file may carry that belong to rclpy itself, not to the controller.
ROS_OWN_PARAMETERS = ('use_sim_time', 'start_type_description_service')


@dataclass(frozen=True)
class ParamSpec:
    """One public parameter: its ROS type, default, allowed range or choices, unit, meaning."""

    name: str
    type: type
    default: Any
    min: float | None = None
    max: float | None = None
    unit: str = ''
    description: str = ''
    choices: tuple[str, ...] = ()
    read_only: bool = False

    def allowed(self) -> str:
        """The allowed values in words, for error messages."""
        if self.choices:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        if self.type is bool:
            return 'true or false'
        if self.min is not None and self.max is not None:
            return f'[{self.min:g}, {self.max:g}]{(" " + self.unit) if self.unit else ""}'
        return f'a {self.type.__name__}'


_K = 'kN*s/m'
PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('style', str, 'constant', unit='', choices=STYLES,
              description="trigger style: 'constant' (study style 1, production), 'wing' (wing "
              "trigger alone), '2'..'6' (the study's chassis trigger styles), 'skyhook' "
              "(semi-active skyhook law), 'estimated' (skyhook-angle hybrid on the lag-compensating "
              'estimator, issue 15)'),
    ParamSpec('default_current', float, 0.0, 0.0, 2.0, 'A',
              'current per damper when no trigger raises the rate; also the fail-safe current'),
    ParamSpec('triggered_current', float, 2.0, 0.0, 2.0, 'A',
              'current per damper while a chassis trigger (styles 2-6) fires; skyhook maximum'),
    ParamSpec('default_rate_kNs_m', float, 0.0, 0.0, 123.0, _K,
              'default total damping rate; 0 = use default_current, else 5-123 and it wins'),
    ParamSpec('triggered_rate_kNs_m', float, 0.0, 0.0, 123.0, _K,
              'chassis triggered total damping rate; 0 = use triggered_current, else 5-123 and it wins'),
    ParamSpec('hold_time', float, 0.5, 0.0, 10.0, 's',
              'chassis trigger: time the triggered rate is held after the event ends'),
    ParamSpec('ramp_time', float, 0.1, 0.0, 10.0, 's',
              'chassis trigger: linear ramp from triggered to default rate after the hold'),
    ParamSpec('chassis_rate_deadband', float, 0.0, 0.0, 0.2, 'rad/s',
              'chassis styles 2-6 fire only while |filtered chassis roll rate| exceeds this '
              '(field style 5: 0.5 deg/s = 0.008727 rad/s)'),
    ParamSpec('stale_timeout', float, 0.3, 0.01, 10.0, 's',
              'an input the active style needs with no valid sample for this long -> fail-safe '
              '(default 3 GPS periods)'),
    ParamSpec('control_rate', float, 50.0, 1.0, 1000.0, 'Hz',
              'control tick rate: one damper command per tick', read_only=True),
    ParamSpec('wing_trigger', bool, False, unit='',
              description="run the wing trigger alongside the chassis style (style 'wing' is the "
              'wing trigger alone); the higher rate wins'),
    ParamSpec('wing_triggered_current', float, 1.0, 0.0, 2.0, 'A',
              'current per damper while the wing trigger fires (study: 1.0 A = 64 kN*s/m)'),
    ParamSpec('wing_triggered_rate_kNs_m', float, 0.0, 0.0, 123.0, _K,
              'wing triggered total damping rate; 0 = use wing_triggered_current, else 5-123 and it wins'),
    ParamSpec('wing_hold_time', float, 0.5, 0.0, 10.0, 's',
              'wing trigger: hold after the wing cylinders stop'),
    ParamSpec('wing_ramp_time', float, 0.5, 0.0, 10.0, 's',
              'wing trigger: linear ramp down after the hold'),
    ParamSpec('wing_rate_threshold', float, 0.02, 0.001, 1.0, 'm/s',
              'a wing is moving while |filtered cylinder extension rate| exceeds this'),
    ParamSpec('filter', str, 'ma5', choices=FILTERS, read_only=True,
              description="signal filter: 'ma5' (the study's 5-sample moving averages) or "
              "'lowlag' (3-sample, for a 100 Hz IMU)"),
    ParamSpec('lag_match', bool, False, unit='',
              description='delay the boom roll signals so that they refer to the same instant as '
              'the (slower, more filtered) chassis signals before they are combined'),
    ParamSpec('chassis_latency', float, 0.0, 0.0, 1.0, 's',
              'sensor latency inside the chassis values (GPS: about 0.1 s), added to the chassis '
              'filter lag for lag_match'),
    ParamSpec('skyhook_mode', str, 'continuous', choices=SKYHOOK_MODES,
              description="skyhook law: 'onoff' (triggered rate when the boom's motion to ground "
              "and the relative motion agree) or 'continuous' (gain * v_ground / v_rel, clipped)"),
    ParamSpec('skyhook_gain', float, 60e3, 0.0, 1e6, 'N*s/m',
              'continuous skyhook: equivalent sky damping rate'),
    ParamSpec('estimator_track', str, 'boom', choices=ESTIMATOR_TRACKS,
              description="style 'estimated': the angle the Kalman filter tracks from the late GPS "
              "(plus the pot at the measurement instant): 'boom' (angle to ground) or 'chassis'"),
    ParamSpec('estimator_latency', float, 0.1, 0.0, 0.5, 's',
              "style 'estimated': age of the chassis roll value at its stamp (the machine's "
              'gps_latency)'),
    ParamSpec('estimator_process_noise', float, 2.0, 1e-4, 1e4, 'rad^2/s^5',
              "style 'estimated': white-jerk density of the tracked angle's constant-acceleration "
              'model (higher: faster, noisier)'),
    ParamSpec('estimator_meas_noise', float, 5e-4, 1e-5, 0.05, 'rad',
              "style 'estimated': StDev of the tracked-angle measurement (GPS roll + pot)"),
    ParamSpec('estimator_pot_bandwidth', float, 60.0, 1.0, 500.0, 'rad/s',
              "style 'estimated': bandwidth of the pot's alpha-beta tracker (relative roll and rate)"),
    ParamSpec('estimator_model', str, 'kinematic', choices=ESTIMATOR_MODELS,
              description="style 'estimated': 'kinematic' (constant-acceleration Kalman filter of "
              "the tracked angle) or 'pendulum' (Kalman filter of a roll-plane boom model driven by "
              "the pot's suspension torque and the damper command; tracks the boom's angle to "
              'ground; docs/estimator_model.md)'),
    ParamSpec('estimator_boom_inertia', float, 19007.0, 1000.0, 200000.0, 'kg*m^2',
              "estimator_model pendulum: rigid boom's roll inertia about the pivot, wings level, flex modal "
              'masses excluded (30m: 12095 + 4 x 1080 kg*m x 1.6 m)'),
    ParamSpec('estimator_pivot_coupling', float, -630.0, -10000.0, 10000.0, 'kg*m^2',
              'estimator_model pendulum: boom mass x pivot height x CG height above the pivot (30m: 1300 kg x '
              '1.2 m x -0.404 m); couples the chassis roll acceleration'),
    ParamSpec('estimator_gravity_stiffness', float, 5150.0, 0.0, 100000.0, 'N*m/rad',
              'estimator_model pendulum: pendulum stiffness of the boom on its absolute angle, m_b g d (30m: '
              '1300 kg x 9.81 x 0.404 m)'),
    ParamSpec('estimator_flex_inertia', float, 22500.0, 0.0, 200000.0, 'kg*m^2',
              'estimator_model pendulum: antisymmetric wing flex modal inertia about the pivot, 2 m_q L_q^2 '
              '(30m: 2 x 50 kg x 15 m^2); 0 = rigid wings'),
    ParamSpec('estimator_flex_frequency', float, 1.0, 0.2, 10.0, 'Hz',
              "estimator_model pendulum: wings' first bending mode, clamped (30m: wing_flex_frequency)"),
    ParamSpec('estimator_flex_damping_ratio', float, 0.01, 0.0, 1.0, '1',
              "estimator_model pendulum: its damping ratio (30m: wing_flex_damping_ratio)"),
    ParamSpec('estimator_centering_stiffness', float, 25000.0, 0.0, 1000000.0, 'N*m/rad',
              "estimator_model pendulum: centring spring on the relative roll (30m: centering_stiffness)"),
    ParamSpec('estimator_suspension_damping', float, 5000.0, 0.0, 1000000.0, 'N*m*s/rad',
              'estimator_model pendulum: viscous suspension damping on the relative rate (30m: '
              'suspension_damping)'),
    ParamSpec('estimator_friction', float, 1200.0, 0.0, 20000.0, 'N*m',
              'estimator_model pendulum: LuGre sliding friction torque of the suspension (30m: '
              'suspension_friction)'),
    ParamSpec('estimator_friction_breakaway', float, 6029.0, 0.0, 20000.0, 'N*m',
              "estimator_model pendulum: LuGre breakaway torque (30m: friction_breakaway)"),
    ParamSpec('estimator_bristle_stiffness', float, 404400.0, 1000.0, 100000000.0, 'N*m/rad',
              "estimator_model pendulum: LuGre bristle stiffness sigma0 (30m: bristle_stiffness)"),
    ParamSpec('estimator_bristle_damping', float, 22560.0, 0.0, 1000000.0, 'N*m*s/rad',
              "estimator_model pendulum: LuGre bristle damping sigma1 (30m: bristle_damping)"),
    ParamSpec('estimator_stribeck_velocity', float, 0.005, 0.0001, 1.0, 'rad/s',
              "estimator_model pendulum: LuGre Stribeck relative rate (30m: stribeck_velocity)"),
    ParamSpec('estimator_damper_lever_arm', float, 1.488, 0.1, 3.0, 'm',
              "estimator_model pendulum: damper velocity per relative roll rate (30m: damper_lever_arm)"),
    ParamSpec('estimator_yield_fraction_0A', float, 0.7653, 0.0, 1.0, '1',
              'estimator_model pendulum: MR yield share of the table force at 0 A (30m: mr_yield_fraction_0A); '
              '0 = linear damper'),
    ParamSpec('estimator_yield_fraction_2A', float, 0.907, 0.0, 1.0, '1',
              "estimator_model pendulum: MR yield share at 2 A (30m: mr_yield_fraction_2A)"),
    ParamSpec('estimator_preyield_displacement', float, 0.002206, 1e-05, 0.05, 'm',
              'estimator_model pendulum: Bouc-Wen pre-yield stroke of the damper (30m: '
              'mr_preyield_displacement)'),
    ParamSpec('estimator_coil_time_constant', float, 0.02, 0.0, 1.0, 's',
              "estimator_model pendulum: coil current lag behind the command (30m: mr_time_constant)"),
    ParamSpec('estimator_stop_angle', float, 0.0436332, 0.005, 0.2, 'rad',
              "estimator_model pendulum: roll stops at +- this relative roll (30m: roll_stop_angle)"),
    ParamSpec('estimator_stop_stiffness', float, 50000000.0, 0.0, 1000000000.0, 'N*m/rad',
              "estimator_model pendulum: roll stop stiffness (30m: roll_stop_stiffness)"),
    ParamSpec('estimator_stop_damping', float, 600000.0, 0.0, 100000000.0, 'N*m*s/rad',
              "estimator_model pendulum: roll stop damping in contact (30m: roll_stop_damping)"),
    ParamSpec('estimator_model_noise', float, 0.01, 0.0001, 10000.0, 'rad^2/s^5',
              "estimator_model pendulum: density of the rate of the model's unmodelled angular acceleration (a "
              'random-walk state)'),
    ParamSpec('estimator_flex_noise', float, 0.003, 0.0, 1e4, 'rad^2/s^3',
              "estimator_model pendulum: density of a white angular acceleration on the flex mode "
              '(lets the GPS correct a flex frequency or damping the model has wrong); 0 = none'),
    ParamSpec('estimator_pot_bandwidth_model', float, 200.0, 1.0, 1000.0, 'rad/s',
              "estimator_model pendulum: bandwidth of its own pot tracker (the relative roll and rate "
              'of the torque model and of the chassis rate: lag costs more there than noise)'),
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
    ParamSpec('severity_gate', float, 0.0, 0.0, 1.0, 'rad/s',
              'chassis triggers enabled only while terrain severity exceeds this; 0 = always'),
    ParamSpec('severity_window', float, 10.0, 0.5, 120.0, 's',
              'window of the rolling StDev of the filtered chassis roll rate (terrain severity)',
              read_only=True),
    ParamSpec('left_sensor', str, 'L2', description='boom height sensor for the left wing (style 6)'),
    ParamSpec('right_sensor', str, 'R2', description='boom height sensor for the right wing (style 6)'),
)
SPECS: dict[str, ParamSpec] = {s.name: s for s in PARAMETERS}


def _d(name: str) -> Any:
    return SPECS[name].default


def check_value(name: str, value: Any, source: str = '') -> Any:
    """Check one parameter value against its spec; returns it converted (int -> float).

    Raises ParameterError naming the source (file), the parameter, the value and the range.
    """
    where = f'{source}: ' if source else ''
    spec = SPECS.get(name)
    if spec is None:
        raise ParameterError(f'{where}unknown parameter {name!r}; known: {", ".join(SPECS)}')
    if spec.type is bool:
        if not isinstance(value, bool):
            raise ParameterError(f'{where}parameter {name!r} = {value!r} must be true or false')
        return value
    if spec.type is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(
                f'{where}parameter {name!r} = {value!r} must be a number in {spec.allowed()}')
        value = float(value)
        assert spec.min is not None and spec.max is not None
        if not (math.isfinite(value) and spec.min <= value <= spec.max):
            raise ParameterError(
                f'{where}parameter {name!r} = {value!r} out of range: allowed {spec.allowed()}')
        return value
    if not isinstance(value, str):
        hint = f" (quote it: '{value}')" if isinstance(value, (int, float)) else ''
        raise ParameterError(
            f'{where}parameter {name!r} = {value!r} must be a string, {spec.allowed()}{hint}')
    if spec.choices and value not in spec.choices:
        raise ParameterError(f'{where}parameter {name!r} = {value!r} invalid: allowed {spec.allowed()}')
    if not spec.choices and not value:
        raise ParameterError(f'{where}parameter {name!r} must not be empty')
    return value


def _rate(current: float, rate_kNs_m: float) -> float:
    return rate_kNs_m * 1e3 if rate_kNs_m > 0.0 else float(current_to_rate(current))


@dataclass(frozen=True)
class ControllerParams:
    """Every controller parameter, validated on construction (see PARAMETERS for units/ranges).

    Rates may be given as currents (A) or as total damping rates (``*_rate_kNs_m``, nonzero
    wins); the damper table converts. Raises ParameterError on any invalid value.
    """

    style: str = _d('style')
    default_current: float = _d('default_current')
    triggered_current: float = _d('triggered_current')
    default_rate_kNs_m: float = _d('default_rate_kNs_m')
    triggered_rate_kNs_m: float = _d('triggered_rate_kNs_m')
    hold_time: float = _d('hold_time')
    ramp_time: float = _d('ramp_time')
    chassis_rate_deadband: float = _d('chassis_rate_deadband')
    stale_timeout: float = _d('stale_timeout')
    control_rate: float = _d('control_rate')
    wing_trigger: bool = _d('wing_trigger')
    wing_triggered_current: float = _d('wing_triggered_current')
    wing_triggered_rate_kNs_m: float = _d('wing_triggered_rate_kNs_m')
    wing_hold_time: float = _d('wing_hold_time')
    wing_ramp_time: float = _d('wing_ramp_time')
    wing_rate_threshold: float = _d('wing_rate_threshold')
    filter: str = _d('filter')
    lag_match: bool = _d('lag_match')
    chassis_latency: float = _d('chassis_latency')
    skyhook_mode: str = _d('skyhook_mode')
    skyhook_gain: float = _d('skyhook_gain')
    estimator_track: str = _d('estimator_track')
    estimator_latency: float = _d('estimator_latency')
    estimator_process_noise: float = _d('estimator_process_noise')
    estimator_meas_noise: float = _d('estimator_meas_noise')
    estimator_pot_bandwidth: float = _d('estimator_pot_bandwidth')
    estimator_model: str = _d('estimator_model')
    estimator_boom_inertia: float = _d('estimator_boom_inertia')
    estimator_pivot_coupling: float = _d('estimator_pivot_coupling')
    estimator_gravity_stiffness: float = _d('estimator_gravity_stiffness')
    estimator_flex_inertia: float = _d('estimator_flex_inertia')
    estimator_flex_frequency: float = _d('estimator_flex_frequency')
    estimator_flex_damping_ratio: float = _d('estimator_flex_damping_ratio')
    estimator_centering_stiffness: float = _d('estimator_centering_stiffness')
    estimator_suspension_damping: float = _d('estimator_suspension_damping')
    estimator_friction: float = _d('estimator_friction')
    estimator_friction_breakaway: float = _d('estimator_friction_breakaway')
    estimator_bristle_stiffness: float = _d('estimator_bristle_stiffness')
    estimator_bristle_damping: float = _d('estimator_bristle_damping')
    estimator_stribeck_velocity: float = _d('estimator_stribeck_velocity')
    estimator_damper_lever_arm: float = _d('estimator_damper_lever_arm')
    estimator_yield_fraction_0A: float = _d('estimator_yield_fraction_0A')
    estimator_yield_fraction_2A: float = _d('estimator_yield_fraction_2A')
    estimator_preyield_displacement: float = _d('estimator_preyield_displacement')
    estimator_coil_time_constant: float = _d('estimator_coil_time_constant')
    estimator_stop_angle: float = _d('estimator_stop_angle')
    estimator_stop_stiffness: float = _d('estimator_stop_stiffness')
    estimator_stop_damping: float = _d('estimator_stop_damping')
    estimator_model_noise: float = _d('estimator_model_noise')
    estimator_flex_noise: float = _d('estimator_flex_noise')
    estimator_pot_bandwidth_model: float = _d('estimator_pot_bandwidth_model')
    estimated_angle_gain: float = _d('estimated_angle_gain')
    estimated_gate_angle: float = _d('estimated_gate_angle')
    estimated_gate_lookahead: float = _d('estimated_gate_lookahead')
    estimated_force_law: bool = _d('estimated_force_law')
    estimated_reference_rate: float = _d('estimated_reference_rate')
    estimated_min_relative_rate: float = _d('estimated_min_relative_rate')
    estimated_smoothing: float = _d('estimated_smoothing')
    estimated_mode_gain: float = _d('estimated_mode_gain')
    estimated_mode_cutoff: float = _d('estimated_mode_cutoff')
    estimated_mode_filter: str = _d('estimated_mode_filter')
    estimated_mode_frequency: float = _d('estimated_mode_frequency')
    estimated_mode_q: float = _d('estimated_mode_q')
    estimated_terrain_ratio: float = _d('estimated_terrain_ratio')
    estimated_free_ratio: float = _d('estimated_free_ratio')
    estimated_terrain_window: float = _d('estimated_terrain_window')
    estimated_mode_max_current: float = _d('estimated_mode_max_current')
    severity_gate: float = _d('severity_gate')
    severity_window: float = _d('severity_window')
    left_sensor: str = _d('left_sensor')
    right_sensor: str = _d('right_sensor')

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, check_value(f.name, getattr(self, f.name)))
        for name in ('default_rate_kNs_m', 'triggered_rate_kNs_m', 'wing_triggered_rate_kNs_m'):
            v = getattr(self, name)
            if 0.0 < v < RATE_MIN_NS_M / 1e3:
                raise ParameterError(
                    f'parameter {name!r} = {v!r} out of range: allowed 0 (use the current) or '
                    f'[{RATE_MIN_NS_M / 1e3:g}, {RATE_MAX_NS_M / 1e3:g}] kN*s/m')
        if self.triggered_rate < self.default_rate:
            raise ParameterError(
                f'parameter triggered_current/triggered_rate_kNs_m gives {self.triggered_rate:g} N*s/m, '
                f'below the default rate {self.default_rate:g} N*s/m: a trigger must not lower damping')
        if self.uses_wing and self.wing_triggered_rate < self.default_rate:
            raise ParameterError(
                f'parameter wing_triggered_current/wing_triggered_rate_kNs_m gives '
                f'{self.wing_triggered_rate:g} N*s/m, below the default rate {self.default_rate:g} N*s/m')
        if self.left_sensor == self.right_sensor:
            raise ParameterError(
                f'parameters left_sensor and right_sensor are both {self.left_sensor!r}: must differ')

    @property
    def default_rate(self) -> float:
        """Default total damping rate, N*s/m."""
        return _rate(self.default_current, self.default_rate_kNs_m)

    @property
    def triggered_rate(self) -> float:
        """Chassis triggered (and skyhook maximum) total damping rate, N*s/m."""
        return _rate(self.triggered_current, self.triggered_rate_kNs_m)

    @property
    def wing_triggered_rate(self) -> float:
        """Wing triggered total damping rate, N*s/m."""
        return _rate(self.wing_triggered_current, self.wing_triggered_rate_kNs_m)

    @property
    def uses_wing(self) -> bool:
        """True when the wing trigger runs (style 'wing', or wing_trigger with another style)."""
        return self.style == 'wing' or (self.wing_trigger and self.style != 'constant')

    @property
    def control_period(self) -> float:
        """s."""
        return 1.0 / self.control_rate

    def replace(self, **changes: Any) -> ControllerParams:
        """A copy with `changes` applied, validated."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        for name in changes:
            if name not in values:
                raise ParameterError(f'unknown parameter {name!r}; known: {", ".join(SPECS)}')
        values.update(changes)
        return ControllerParams(**values)


def params_from_mapping(values: Mapping[str, Any], source: str = '') -> ControllerParams:
    """ControllerParams from a name -> value mapping (missing names take their defaults).

    Errors name `source` (a file name, say) and the parameter.
    """
    checked = {}
    for name, value in values.items():
        if name in ROS_OWN_PARAMETERS:
            continue
        checked[name] = check_value(name, value, source)
    try:
        return ControllerParams(**checked)
    except ParameterError as e:
        raise ParameterError(f'{source}: {e}' if source else str(e)) from None


def _node_matches(key: Any, node_name: str) -> bool:
    if not isinstance(key, str):
        return False
    return key == '/**' or key.lstrip('/').split('/')[-1] == node_name


def key_matches_node(key: Any, fqn: str) -> bool:
    """True when a ROS params-file key applies to the node with fully qualified name `fqn`
    (`/sprayer1/controller`), as rcl matches them: a key without a leading `/` is rooted
    (`controller` is `/controller` only), `*` is one name token, `/**` any number of them
    (`/**/controller` is a controller in any namespace, `/**` every node)."""
    if not isinstance(key, str) or not key:
        return False
    pattern = ''
    for token in key.strip('/').split('/'):
        if token == '**':
            pattern += '(?:/[^/]+)*'
        else:
            pattern += '/' + '[^/]*'.join(re.escape(part) for part in token.split('*'))
    return re.fullmatch(pattern, fqn) is not None


def _read_params_doc(path: Path, node_name: str) -> dict[Any, Any]:
    try:
        doc = yaml.safe_load(path.read_text(encoding='utf-8'))
    except OSError as e:
        raise ParameterError(f'{path}: cannot read parameter file: {e.strerror}') from None
    except UnicodeDecodeError as e:
        raise ParameterError(f'{path}: not a UTF-8 text file (byte {e.start}): a YAML parameter '
                             'file is expected') from None
    except yaml.YAMLError as e:
        raise ParameterError(f'{path}: not valid YAML: {e}') from None
    if not isinstance(doc, dict):
        raise ParameterError(f'{path}: expected a mapping with a {node_name!r} or "/**" key')
    return doc


def entries_for_node(path: str | Path, fqn: str) -> tuple[list[str], list[str]]:
    """(the keys of a ROS params file that apply to node `fqn` (see key_matches_node), all its
    keys), in file order. Raises ParameterError naming the file when it cannot be read."""
    doc = _read_params_doc(Path(path), fqn.rsplit('/', 1)[-1])
    return [k for k in doc if key_matches_node(k, fqn)], [str(k) for k in doc]


def load_params_file(path: str | Path, overrides: Mapping[str, Any] | None = None,
                     node_name: str = 'controller') -> ControllerParams:
    """ControllerParams from a ROS params YAML file (`/**/controller:`, `controller:`,
    `/<ns>/controller:` or `/**:` then `ros__parameters:`), with `overrides` applied on top.
    Wildcard `/**` entries apply first; the namespace of a key is not checked here.

    Raises ParameterError naming the file and the parameter.
    """
    path = Path(path)
    doc = _read_params_doc(path, node_name)
    values: dict[str, Any] = {}
    keys = sorted((k for k in doc if _node_matches(k, node_name)), key=lambda k: k != '/**')
    if not keys:
        raise ParameterError(
            f'{path}: no {node_name!r} or "/**" entry (found {", ".join(map(str, doc)) or "nothing"})')
    for key in keys:
        entry = doc[key]
        if not isinstance(entry, dict) or not isinstance(entry.get('ros__parameters'), dict):
            raise ParameterError(f'{path}: entry {key!r} has no "ros__parameters:" mapping')
        values.update(entry['ros__parameters'])
    if overrides:
        values.update(overrides)
    return params_from_mapping(values, str(path))


def parse_assignments(pairs: Sequence[str], option: str = '--set') -> dict[str, Any]:
    """Command-line `NAME=VALUE` strings -> values typed by the parameter specs (not yet range
    checked: load_params_file / params_from_mapping do that, naming the parameter)."""
    values: dict[str, Any] = {}
    for pair in pairs:
        name, sep, raw = pair.partition('=')
        name, raw = name.strip(), raw.strip()
        spec = SPECS.get(name)
        if not sep or spec is None:
            raise ParameterError(f'{option} {pair!r}: expected NAME=VALUE with NAME one of '
                                 f'{", ".join(SPECS)}')
        if spec.type is str:
            values[name] = raw
        elif spec.type is bool:
            if raw.lower() not in ('true', 'false'):
                raise ParameterError(f'{option} {name}={raw}: must be true or false')
            values[name] = raw.lower() == 'true'
        else:
            try:
                values[name] = spec.type(raw)
            except ValueError:
                raise ParameterError(f'{option} {name}={raw}: must be a number in '
                                     f'{spec.allowed()}') from None
    return values
