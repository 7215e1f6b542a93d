"""Controller parameters: one table of specs (names, types, ranges, units) that both the core
validation and the ROS node's ParameterDescriptors come from, the frozen ControllerParams, and
the loader for ROS params YAML files (config/controller*.yaml).

The table is assembled from groups: 'common' here, and each control law's own (laws/: trigger,
skyhook, estimated, estimator), read from the law registry at every use, so a law registered
later (a plug-in, a test's) brings its parameters with it. ControllerParams keeps the shipped
laws' parameters as flat fields under their ROS names; the parameters of a group without
fields (a new law's own) are in `law_values`, and `value(name)` reads either. A params file
has one flat `ros__parameters:` mapping."""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, NamedTuple

import yaml

from boom_roll_common.damper import RATE_MAX_NS_M, RATE_MIN_NS_M, current_to_rate
from boom_roll_common.param_specs import ParamSpecError, read_params_doc
from boom_roll_common.param_specs import entries_for_node as common_entries_for_node
from boom_roll_common.param_specs import key_matches_node as key_matches_node

from . import laws as _laws
from .errors import ParameterError
from .estimator_params import ESTIMATOR_MODELS as ESTIMATOR_MODELS
from .estimator_params import ESTIMATOR_TRACKS as ESTIMATOR_TRACKS
from .laws import LAWS, law_classes, style_names
from .laws.estimated import MODE_FILTERS as MODE_FILTERS
from .laws.skyhook import SKYHOOK_MODES as SKYHOOK_MODES
from .param_spec import K_NS_M, LiveMapping, LiveNames, LiveSequence
from .param_spec import ParamSpec as ParamSpec

STYLES: Sequence[str] = LiveNames(style_names)  # every style of the law registry
# The styles that raise the damping on the chassis' motion up to the triggered rate (the
# tuning study's search space), as their laws declare them.
CHASSIS_STYLES = tuple(s for s, law in LAWS.items() if s in law.chassis_styles)
FILTERS = ('ma5', 'lowlag')
# Names a ROS params file may carry that belong to rclpy itself, not to the controller.
ROS_OWN_PARAMETERS = ('use_sim_time', 'start_type_description_service')

_K = K_NS_M
# The parameters every law shares; each law declares its own groups (laws/).
COMMON_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('style', str, 'constant', unit='', choices=STYLES,
              description="control law: 'constant' (study style 1, production), 'wing' (wing "
              "trigger alone), '2'..'6' (the study's chassis trigger styles), 'skyhook' "
              "(semi-active skyhook law), 'estimated' (skyhook-angle hybrid on the lag-compensating "
              'estimator)'),
    ParamSpec('default_current', float, 0.0, 0.0, 2.0, 'A',
              'current per damper when no trigger raises the rate; also the fail-safe current'),
    ParamSpec('triggered_current', float, 2.0, 0.0, 2.0, 'A',
              'current per damper while a chassis trigger (styles 2-6) fires; skyhook maximum'),
    ParamSpec('default_rate_kNs_m', float, 0.0, 0.0, 123.0, _K,
              'default total damping rate; 0 = use default_current, else 5-123 and it wins'),
    ParamSpec('triggered_rate_kNs_m', float, 0.0, 0.0, 123.0, _K,
              'chassis triggered total damping rate; 0 = use triggered_current, else 5-123 and it wins'),
    ParamSpec('stale_timeout', float, 0.3, 0.01, 10.0, 's',
              'an input the active style needs with no valid sample for this long -> fail-safe '
              '(default 3 GPS periods)'),
    ParamSpec('control_rate', float, 50.0, 1.0, 1000.0, 'Hz',
              'control tick rate: one damper command per tick', read_only=True),
    ParamSpec('filter', str, 'ma5', choices=FILTERS, read_only=True,
              description="signal filter: 'ma5' (the study's 5-sample moving averages) or "
              "'lowlag' (3-sample, for a 100 Hz IMU)"),
    ParamSpec('lag_match', bool, False, unit='',
              description='delay the boom roll signals so that they refer to the same instant as '
              'the (slower, more filtered) chassis signals before they are combined'),
    ParamSpec('chassis_latency', float, 0.0, 0.0, 1.0, 's',
              'sensor latency inside the chassis values (GPS: about 0.1 s), added to the chassis '
              'filter lag for lag_match'),
    ParamSpec('severity_gate', float, 0.0, 0.0, 1.0, 'rad/s',
              'chassis triggers enabled only while terrain severity exceeds this; 0 = always'),
    ParamSpec('severity_window', float, 10.0, 0.5, 120.0, 's',
              'window of the rolling StDev of the filtered chassis roll rate (terrain severity)',
              read_only=True),
)


class _Tables(NamedTuple):
    groups: dict[str, tuple[ParamSpec, ...]]
    parameters: tuple[ParamSpec, ...]
    group_of: dict[str, str]
    specs: dict[str, ParamSpec]


def _groups() -> dict[str, tuple[ParamSpec, ...]]:
    groups = {'common': COMMON_PARAMETERS}
    for cls in (*law_classes(), *_laws.OVERLAYS):
        for name, specs in cls.parameter_groups:
            if name in groups and groups[name] != specs:
                raise ParameterError(f'parameter group {name!r} declared twice, differently')
            groups[name] = specs
    return groups


_built: list[Any] = [None, None]  # [the registry it was built from, _Tables]


def _tables() -> _Tables:
    """The parameter tables of the law registry as it is now (rebuilt when it changed)."""
    key = (tuple(LAWS.items()), tuple(_laws.OVERLAYS))
    if _built[0] != key:
        groups = _groups()
        parameters = tuple(s for g in groups.values() for s in g)
        names = [s.name for s in parameters]
        if len(set(names)) != len(names):
            twice = sorted({n for n in names if names.count(n) > 1})
            raise ParameterError(f'parameter {", ".join(twice)} declared by two groups')
        _built[:] = [key, _Tables(groups, parameters, {s.name: g for g, specs in groups.items() for s in specs},
                                  {s.name: s for s in parameters})]
    tables: _Tables = _built[1]
    return tables


# group name -> its specs: common, trigger, skyhook, estimated, estimator (and a registered law's)
PARAMETER_GROUPS: Mapping[str, tuple[ParamSpec, ...]] = LiveMapping(lambda: _tables().groups)
PARAMETERS: Sequence[ParamSpec] = LiveSequence(lambda: _tables().parameters)
GROUP_OF: Mapping[str, str] = LiveMapping(lambda: _tables().group_of)
SPECS: Mapping[str, ParamSpec] = LiveMapping(lambda: _tables().specs)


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

    # common
    style: str = _d('style')
    default_current: float = _d('default_current')
    triggered_current: float = _d('triggered_current')
    default_rate_kNs_m: float = _d('default_rate_kNs_m')
    triggered_rate_kNs_m: float = _d('triggered_rate_kNs_m')
    stale_timeout: float = _d('stale_timeout')
    control_rate: float = _d('control_rate')
    filter: str = _d('filter')
    lag_match: bool = _d('lag_match')
    chassis_latency: float = _d('chassis_latency')
    severity_gate: float = _d('severity_gate')
    severity_window: float = _d('severity_window')
    # trigger
    hold_time: float = _d('hold_time')
    ramp_time: float = _d('ramp_time')
    chassis_rate_deadband: float = _d('chassis_rate_deadband')
    wing_trigger: bool = _d('wing_trigger')
    wing_triggered_current: float = _d('wing_triggered_current')
    wing_triggered_rate_kNs_m: float = _d('wing_triggered_rate_kNs_m')
    wing_hold_time: float = _d('wing_hold_time')
    wing_ramp_time: float = _d('wing_ramp_time')
    wing_rate_threshold: float = _d('wing_rate_threshold')
    left_sensor: str = _d('left_sensor')
    right_sensor: str = _d('right_sensor')
    # skyhook
    skyhook_mode: str = _d('skyhook_mode')
    skyhook_gain: float = _d('skyhook_gain')
    # estimated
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
    estimated_mode_cutoff_ratio: float = _d('estimated_mode_cutoff_ratio')
    estimated_mode_damping_ratio: float = _d('estimated_mode_damping_ratio')
    estimated_lock_rate: float = _d('estimated_lock_rate')
    estimated_lock_ratio: float = _d('estimated_lock_ratio')
    estimated_lock_window: float = _d('estimated_lock_window')
    estimated_lock_current: float = _d('estimated_lock_current')
    # estimator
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
    # (name, value) of every parameter of a group without fields here (a registered law's own),
    # in table order, defaults filled in; read with value()
    law_values: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        for name in _FIELDS:
            object.__setattr__(self, name, check_value(name, getattr(self, name)))
        object.__setattr__(self, 'law_values', _law_values(dict(self.law_values)))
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

    def value(self, name: str) -> Any:
        """The value of parameter `name`: a field, or a registered law's own parameter."""
        if name in _FIELDS:
            return getattr(self, name)
        for key, value in self.law_values:
            if key == name:
                return value
        raise ParameterError(f'unknown parameter {name!r}; known: {", ".join(SPECS)}')

    def replace(self, **changes: Any) -> ControllerParams:
        """A copy with `changes` applied, validated."""
        values = {name: getattr(self, name) for name in _FIELDS}
        return _build({**values, **dict(self.law_values), **changes})


_FIELDS = tuple(f.name for f in fields(ControllerParams) if f.name != 'law_values')


def _law_values(given: dict[str, Any]) -> tuple[tuple[str, Any], ...]:
    own = [s for s in PARAMETERS if s.name not in _FIELDS]
    unknown = sorted(set(given) - {s.name for s in own})
    if unknown:
        raise ParameterError(f'unknown parameter {unknown[0]!r}; known: {", ".join(SPECS)}')
    return tuple((s.name, check_value(s.name, given.get(s.name, s.default))) for s in own)


def _build(values: Mapping[str, Any]) -> ControllerParams:
    """ControllerParams from name -> value, a law's own parameters into law_values."""
    unknown = [name for name in values if name not in SPECS]
    if unknown:
        raise ParameterError(f'unknown parameter {unknown[0]!r}; known: {", ".join(SPECS)}')
    fielded = {name: v for name, v in values.items() if name in _FIELDS}
    return ControllerParams(**fielded, law_values=tuple((n, v) for n, v in values.items() if n not in _FIELDS))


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
        return _build(checked)
    except ParameterError as e:
        raise ParameterError(f'{source}: {e}' if source else str(e)) from None


def _node_matches(key: Any, node_name: str) -> bool:
    if not isinstance(key, str):
        return False
    return key == '/**' or key.lstrip('/').split('/')[-1] == node_name


def _read_params_doc(path: Path) -> dict[Any, Any]:
    try:
        return read_params_doc(path)
    except ParamSpecError as e:
        raise ParameterError(str(e)) from None


def entries_for_node(path: str | Path, fqn: str) -> tuple[list[str], list[str]]:
    """(the keys of a ROS params file that apply to node `fqn` (see key_matches_node), all its
    keys), in file order. Raises ParameterError naming the file when it cannot be read."""
    try:
        return common_entries_for_node(path, fqn)
    except ParamSpecError as e:
        raise ParameterError(str(e)) from None


def load_params_file(path: str | Path, overrides: Mapping[str, Any] | None = None,
                     node_name: str = 'controller') -> ControllerParams:
    """ControllerParams from a ROS params YAML file (`/**/controller:`, `controller:`,
    `/<ns>/controller:` or `/**:` then `ros__parameters:`), with `overrides` applied on top.
    Wildcard `/**` entries apply first; the namespace of a key is not checked here.

    Raises ParameterError naming the file and the parameter.
    """
    path = Path(path)
    doc = _read_params_doc(path)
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


def group_values(params: ControllerParams, group: str) -> dict[str, Any]:
    """The values of one parameter group (PARAMETER_GROUPS), by ROS name."""
    try:
        specs = PARAMETER_GROUPS[group]
    except KeyError:
        raise ParameterError(f'unknown parameter group {group!r}; known: '
                             f'{", ".join(PARAMETER_GROUPS)}') from None
    return {s.name: params.value(s.name) for s in specs}


def params_yaml(params: ControllerParams, node_key: str = '/**/controller',
                only_changed: bool = True, always: Sequence[str] = ('style',)) -> str:
    """A ROS params file of `params` (every value, or only those that differ from the
    defaults and those named in `always`), one comment line per parameter group;
    load_params_file reads it back equal."""
    lines = [f'{node_key}:', '  ros__parameters:']
    keep = {'style', *always}
    for group, specs in PARAMETER_GROUPS.items():
        rows = [(s.name, params.value(s.name)) for s in specs
                if not only_changed or s.name in keep or params.value(s.name) != s.default]
        if rows:
            lines.append(f'    # {group}')
            lines += [f'    {name}: {yaml.safe_dump(value, default_flow_style=True).splitlines()[0]}'
                      for name, value in rows]
    return '\n'.join(lines) + '\n'
